"""run_batch: expand the inputs, skip what --resume finds done, run every item on the local pool
or a dask cluster, classify each result, stream the reports, and return the batch's exit code."""

from __future__ import annotations

import shlex
import sys

import click

from . import items as I
from . import report as R

STATUSES = ("ok", "check_failed", "bad_input", "timeout", "crashed")
# the batch's exit code is its worst item's: 0 all ok, 1 a check failed, 3 bad input or timeout, 4 crash
EXIT = {"ok": 0, "check_failed": 1, "bad_input": 3, "timeout": 3, "crashed": 4}


def classify(code) -> str:
    """A command's exit code -> status: 0 ok, 1 check_failed, 2 (usage) and 3 bad_input, else crashed
    (4 internal error, 128+N a signal)."""
    return {0: "ok", 1: "check_failed", 2: "bad_input", 3: "bad_input"}.get(code, "crashed")


def _error_text(result: dict) -> str | None:
    if result.get("error"):
        return result["error"]
    if result.get("exit") == 0:
        return None
    lines = [ln for ln in (result.get("stderr") or "").splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith(("meshtool: error:", "Error:"))]
    return "\n".join(errors or lines[-20:]) or None


def _skip(item, args, output, done) -> bool:
    """--resume: the report has the item as ok, run by the same command line, and its output is
    newer than its input."""
    from .remote import mtime

    record = done.get(item.path)
    if record is None or record.get("status") != "ok" or record.get("command") != _line(args):
        return False
    source = mtime(item.path)
    target = mtime(output) if output else None
    return source is not None and target is not None and target > source


def _line(args) -> str:
    return shlex.join(["meshtool", *args])


def _resumed(command, item, out, report, done) -> bool:
    """--resume skips the item: what it compares the input's time with is the item's output,
    else the report."""
    args, output = I.command_args(list(command), item, out)
    return _skip(item, args, output or (report if not out else None), done)


def run_batch(inputs, command, *, pattern="*.obj", from_list=None, out=None, jobs=1, timeout=None,
              retries=0, fail_fast=False, report=None, junit=None, resume=False, progress="auto",
              scheduler=None, stream=None, show_summary=True) -> int:
    """Run `meshtool COMMAND...` on every input; the exit code of the worst item."""
    stream = stream or sys.stderr
    found, empty = I.expand(inputs, pattern, from_list)
    for message in empty:
        click.echo(f"meshtool: warning: {message}", err=True)
    if not found:
        raise click.UsageError("no input files (give files, directories, globs or --from-list)")
    from .plan import check_command_line

    check_command_line(command, found, out, report, junit)   # exit 2 before any item runs
    done = R.finished_items(report) if resume and report else {}
    if resume and not report:
        raise click.UsageError("--resume needs --report (the report says what finished)")
    work, skipped = found, 0   # Items only: each item's command line is made when it is sent
    if done:
        work = [item for item in found if not _resumed(command, item, out, report, done)]
        skipped = len(found) - len(work)
    del found
    summary, bar = R.Summary(), R.Progress(len(work), progress, stream)
    writers = [R.JsonlReport(report, append=resume)] if report else []
    writers += [R.JUnitReport(junit)] if junit else []
    failed, running = [], {}   # running: id -> (item, args) of the items sent and not finished
    passed = R.Passthrough()   # the items' standard output, in item order

    def job_list():
        for i, item in enumerate(work):
            args, output = I.command_args(list(command), item, out)
            running[i] = item, args
            yield {"id": i, "args": args, "path": item.path, "output": output}

    if scheduler:
        from .distributed import run_dask

        results = run_dask(scheduler, job_list(), jobs, timeout, retries, stop=lambda: bool(failed),
                           total=len(work), fail_fast=fail_fast)
    else:
        from .pool import LocalPool

        pool = LocalPool(jobs, timeout, retries, ahead=0 if fail_fast else 1)
        results = pool.run(job_list())
    worst = 0
    try:
        for result in results:
            item, args = running.pop(result["id"])
            status = result.get("status") or classify(result["exit"])
            record = {"path": item.path, "command": _line(args), "status": status,
                      "exit": result.get("exit"), "seconds": round(result.get("seconds") or 0.0, 6),
                      "output": result.get("output") or "", "report": result.get("report"),
                      "error": _error_text(result)}
            for writer in writers:
                writer.write(record)
            passed.add(result["id"], record, result.get("truncated"))
            summary.add(record)
            bar.update(status)
            worst = max(worst, EXIT[status])
            if fail_fast and status != "ok" and not failed:
                failed.append(item.path)
                if not scheduler:
                    pool.stop()
    finally:
        results.close()   # ends the workers now (an interrupted batch: their temporary files go too)
        bar.close()
        for writer in writers:
            writer.close()
    passed.close()
    not_run = len(work) - sum(summary.counts.values())
    for line in passed.notes():
        click.echo(line, err=True)
    if show_summary:
        click.echo(summary.table(STATUSES, skipped, not_run), err=True)
    return worst
