"""The worker process: imports meshtool once, then runs one command line after another in-process.

Protocol (one JSON object per line): the worker writes {"ready": pid} once, then reads a job
{"id", "args", "path", "output", "limit"} from its stdin and answers {"id", "exit", "seconds",
"output", "stderr", "report"} on the file descriptor that was its stdout; the commands' own
stdout and stderr are captured per job (at the C level fd 1 goes to stderr, so nothing a library
prints can corrupt the protocol). Standard input of a command is empty. "report" is the summary
the command recorded (what its --summary-json would write), taken in-process: no file per item.
The parent may send the next job before this one is answered; they are run in the order sent.
"""

from __future__ import annotations

import io
import json
import os
import sys
import time

OUTPUT_LIMIT = 64 * 1024   # bytes of a command's stdout kept in the report
ENDED_BY_SIGNAL = (128 + 1, 128 + 15)   # a command that SIGHUP or SIGTERM ended (meshtool.cli)


def execute(args: list[str], limit: int = OUTPUT_LIMIT) -> dict:
    """Run `meshtool ARGS` in this process as the command line would; its exit code (click's
    Exit, SystemExit, usage errors as 2), captured stdout/stderr and its summary (what
    --summary-json would write, taken in-process: no file per item)."""
    from ..cli import main
    from ..cli.state import State

    out, err, state = io.BytesIO(), io.BytesIO(), State()
    saved = sys.stdin, sys.stdout, sys.stderr
    sys.stdin = io.TextIOWrapper(io.BytesIO(), encoding="utf-8")
    # surrogateescape, as Python's own standard streams: a file name that is not UTF-8 (caf\xe9.obj)
    # is printed as its bytes, as the command run alone prints it
    sys.stdout = io.TextIOWrapper(out, encoding="utf-8", errors="surrogateescape", write_through=True)
    sys.stderr = io.TextIOWrapper(err, encoding="utf-8", errors="surrogateescape", write_through=True)
    start = time.perf_counter()
    try:
        code = run_main(main, args, state)   # the command's summary lands in state.summary
    finally:
        seconds = time.perf_counter() - start
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
            stream.detach()   # so that dropping the wrapper does not close the BytesIO
        sys.stdin, sys.stdout, sys.stderr = saved
    data = out.getvalue()
    output = data.decode("utf-8", "replace") if len(data) <= limit else \
        f"<{len(data)} bytes of standard output, not kept (more than {limit})>"
    return {"exit": code, "seconds": seconds, "output": output, "truncated": len(data) > limit,
            "stderr": err.getvalue().decode("utf-8", "replace"), "report": state.summary}


def encode(result: dict) -> str:
    """The protocol line of a result (numpy values in a summary as --summary-json writes them); a
    summary that is not JSON is the internal error it would be when written alone (exit 4)."""
    from ..cli.report import json_default

    try:
        return json.dumps(result, default=json_default) + "\n"
    except (TypeError, ValueError) as exc:
        message = f"meshtool: error: internal error: the summary is not JSON: {exc}\n"
        result = {**result, "report": None, "exit": 4, "stderr": (result.get("stderr") or "") + message}
        return json.dumps(result) + "\n"


def run_main(main, args, state=None) -> int:
    """Run the click group `main` on the command line `args` in this process (with `state`, the
    cli.state.State the run fills in: its summary): its exit code (a click usage error, Exit,
    Abort or SystemExit mapped as the console script would; 4 and the traceback on stderr for an
    exception the CLI let through, a bug)."""
    import click

    try:
        code = main.main(args, prog_name="meshtool", standalone_mode=False, obj=state)
        return code if isinstance(code, int) else 0
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.Abort:
        sys.stderr.write("Aborted!\n")
        return 1
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except Exception as exc:   # the CLI turns every error into an exit code: this is a bug
        import traceback

        traceback.print_exc()
        sys.stderr.write(f"meshtool: error: internal error: {type(exc).__name__}: {exc}\n")
        return 4


def run_job(job: dict) -> dict:
    """One job, with its inputs and outputs staged when they are URLs (see remote.py)."""
    from .remote import staged

    with staged(job) as args:
        result = execute(args, job.get("limit", OUTPUT_LIMIT))
    result["id"] = job.get("id")
    return result


def tie_to_parent() -> None:
    """When MESHTOOL_BATCH_PARENT names this process's parent: have the kernel kill this process
    when that parent dies (prctl PR_SET_PDEATHSIG, Linux), so that a batch killed with SIGKILL
    leaves no worker behind, not even one blocked in a stalled read (an idle worker ends anyway
    when its standard input closes). PR_SET_PDEATHSIG fires when the thread that started this
    process ends, so only the local pool, which starts its workers from the thread that waits
    for them, asks for it. A parent already gone when the tie is made: end now."""
    parent = os.environ.get("MESHTOOL_BATCH_PARENT")
    if not parent or not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)   # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        return   # no prctl: an idle worker still ends when its standard input closes
    if os.getppid() != int(parent):
        os._exit(1)


def serve() -> None:
    import signal

    tie_to_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle
    protocol = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    requests = sys.stdin.buffer
    import meshtool.cli  # noqa: F401  (once per worker, not per file)

    protocol.write(json.dumps({"ready": os.getpid()}) + "\n")
    protocol.flush()
    for line in requests:
        job = json.loads(line)
        try:
            result = run_job(job)
        except Exception as exc:   # staging failed (an unreachable URL...): the item's error, not ours
            result = {"id": job.get("id"), "exit": 3, "seconds": 0.0, "output": "", "report": None,
                      "stderr": f"meshtool: error: {type(exc).__name__}: {exc}\n"}
        protocol.write(encode(result))
        protocol.flush()
        if result.get("exit") in ENDED_BY_SIGNAL:
            break   # the parent asked this worker to end (SIGTERM) or the terminal hung up


if __name__ == "__main__":
    serve()
