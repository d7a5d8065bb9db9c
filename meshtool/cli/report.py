"""What a command says: its summary (recorded for --summary-json and batch), summary lines on
stderr, text and JSON reports on stdout, and the --crosscheck comparisons with their ending.

    record_summary(summary)        the command's summary (State.summary)
    report(message, summary)       a summary line on stderr (silenced by -q)
    echo_report(text), echo(text)  a report on stdout (the first silenced by -q)
    emit_json(obj)                 --json: the report as JSON on stdout, and the summary
    emit_reports(reports, as_json, format_text)   the same for one report per input, or their text
    stage(label)                   a progress line on stderr while a long step runs
    print_crosscheck(results)      the comparisons on stderr; 1 if one failed
    crosscheck_end(check, *args)   run a reference check, print it and end the command
"""

from __future__ import annotations

import contextlib
import json
import sys
import time

import click

from .state import State, finish


def quiet() -> bool:
    """-q/--quiet was given."""
    return State.of().quiet


def record_summary(summary) -> None:
    """Remember `summary` (a JSON-able dict or list) as the command's summary for --summary-json
    (and batch's report of the item)."""
    State.of().summary = summary


def report(message: str, summary=None) -> None:
    """A progress/summary line on stderr (silenced by -q); `summary`: the data it was made from,
    recorded for --summary-json."""
    if summary is not None:
        record_summary(summary)
    if not quiet():
        click.echo(message, err=True)


def echo_report(text: str) -> None:
    """A text report on stdout (info, diff, lint, render --compare), silenced by -q: with -q the
    exit code is the verdict and only errors are printed; --json (asked for explicitly) still prints."""
    if not quiet():
        echo(text)


def emit_json(obj) -> None:
    """A machine-readable report on stdout (also the command's --summary-json summary)."""
    record_summary(obj)
    echo(json.dumps(obj, indent=2, default=json_default))


def emit_reports(reports: list, as_json: bool, format_text) -> None:
    """The report of a command over several inputs (info, uv-check): the one input's report, or
    the list of them, recorded as the summary and printed as JSON with --json, else the text
    (`format_text(report)`) of each readable input's, blank-line separated (silenced by -q)."""
    summary = reports[0] if len(reports) == 1 else reports
    record_summary(summary)
    if as_json:
        emit_json(summary)
    else:
        text = [format_text(r) for r in reports if "error" not in r]
        if text:
            echo_report("\n\n".join(text))


def echo(text: str) -> None:
    """A line of text on stdout; a closed or unwritable stdout is an error naming '<stdout>'."""
    from ..output import write_bytes

    stream = sys.stdout
    encoding = getattr(stream, "encoding", None) or "utf-8"
    errors = getattr(stream, "errors", None) or "strict"
    write_bytes((text + "\n").encode(encoding, errors), "-")


@contextlib.contextmanager
def stage(label: str):
    """Show `meshtool: LABEL ...` on stderr while a long step runs, when stderr is a terminal.

    The line appears only if the step takes longer than half a second and is erased afterwards,
    so pipelines and short runs see nothing.
    """
    if quiet() or not _stderr_is_tty():
        yield
        return
    import threading

    done = threading.Event()
    start = time.monotonic()

    def show():
        spinner = "|/-\\"
        i = 0
        while not done.wait(0.5 if i == 0 else 0.2):
            sys.stderr.write(f"\rmeshtool: {label} {spinner[i % 4]} {time.monotonic() - start:4.1f} s")
            sys.stderr.flush()
            i += 1
        if i:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()

    thread = threading.Thread(target=show, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def _stderr_is_tty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def json_default(value):
    """What --json and --summary-json (and batch) serialize numpy values with."""
    import numpy as np

    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serializable: {type(value).__name__}")


def print_crosscheck(results) -> int:
    """Print crosscheck comparisons on stderr; return 1 if any failed, else 0.

    results: iterable of dicts {"what": str, "reference": str, "deviation": float,
    "tolerance": float, "ok": bool, "note": optional str, "skipped": optional bool (the reference
    could not take the input: the note says why; it does not fail)}.
    """
    failed = 0
    for r in results:
        if r.get("skipped"):  # a reference that cannot take this input: said, not failed
            click.echo(f"crosscheck: {r['what']} vs {r['reference']}: {r['note']}", err=True)
            continue
        status = "ok" if r["ok"] else "FAIL"
        line = (f"crosscheck: {r['what']} vs {r['reference']}: deviation {r['deviation']:.3g} "
                f"(tolerance {r['tolerance']:.3g}) {status}")
        if r.get("note"):
            line += f" [{r['note']}]"
        click.echo(line, err=True)
        failed |= not r["ok"]
    return 1 if failed else 0


def crosscheck_end(check, *args, code: int = 0, **kwargs) -> None:
    """The --crosscheck ending of a command: run `check(*args, **kwargs)` (a refs.* function
    returning print_crosscheck's results) under a "crosschecking" progress line, print its
    comparisons and end the command: exit 1 if one failed, else `code`."""
    with stage("crosschecking"):
        results = check(*args, **kwargs)
    finish(code | print_crosscheck(results))
