"""What every subcommand shares: input/output options, reading and atomic writing, reports.

A subcommand module looks like:

    @click.command("normals")
    @common.input_argument()
    @common.output_options()
    @click.option(...)
    @common.global_options()
    def command(input, output, precision, ...):
        mesh = common.read_mesh(input)
        result = ops.normals.normals(mesh, ...)
        common.write_mesh(result, output, precision)
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import sys
import time

import click

from ..errors import InputError


def global_options():
    """-q/--quiet and --debug, accepted after the subcommand name as well as before it."""

    def set_flag(ctx, param, value):
        if value:
            root = ctx.find_root()
            root.obj = root.obj or {}
            root.obj[param.name] = True
        return value

    def decorate(f):
        f = click.option("--debug", is_flag=True, expose_value=False, callback=set_flag,
                         help="Show a Python traceback for errors.")(f)
        f = click.option("-q", "--quiet", is_flag=True, expose_value=False, callback=set_flag,
                         help="Print nothing but errors.")(f)
        return f

    return decorate


def input_argument(multiple: bool = False):
    """INPUT (or INPUT... with multiple=True); '-' or nothing means standard input.

    click checks nothing about the path (its checks exit 2): a missing file or a directory is
    bad input, exit 3, said by read_input_bytes."""
    path = click.Path(allow_dash=True)
    if multiple:
        return click.argument("inputs", nargs=-1, type=path, metavar="[INPUT]...")
    return click.argument("input", type=path, default="-", required=False)


def output_options(precision: bool = True):
    """-o/--output (default standard output) and --precision N."""

    def decorate(f):
        if precision:
            f = click.option("--precision", type=click.IntRange(0, 17), default=None, metavar="N",
                             help="Write at most N digits after the decimal point (default: the "
                                  "shortest digits that read back as the same float64).")(f)
        f = output_option()(f)
        return f

    return decorate


def output_option(*names: str, help: str = "Output file (default: standard output).", default="-"):
    """An output path option (-o/--output unless `names`): '' is a usage error, anything else
    is checked when written (meshtool.output), so a directory or a read-only file exits 3."""
    return click.option(*(names or ("-o", "--output")), type=click.Path(allow_dash=True),
                        default=default, callback=_nonempty_path, help=help)


def _nonempty_path(ctx, param, value):
    if value is not None and value == "":
        raise click.BadParameter("an empty file name (use '-' for standard output)", ctx=ctx, param=param)
    return value


def parse_numbers(text: str, counts, what: str, ctx=None, param=None) -> list[float]:
    """'1,2,3' (or '1 2 3') -> [1.0, 2.0, 3.0]; a usage error naming `what` unless there are
    len in `counts` numbers."""
    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param) from None
    if len(values) not in counts:
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param)
    return values


def numbers_callback(counts, what: str):
    """A click option callback parsing a comma list with parse_numbers (None stays None)."""

    def callback(ctx, param, value):
        return None if value is None else parse_numbers(value, counts, what, ctx, param)

    return callback


def quiet() -> bool:
    ctx = click.get_current_context(silent=True)
    return bool(ctx and (ctx.find_root().obj or {}).get("quiet"))


def source_name(path: str) -> str:
    return "<stdin>" if path in (None, "-") else path


def read_input_bytes(path: str) -> bytes:
    """The whole input, from a file or standard input. A terminal on stdin is a usage error."""
    if path in (None, "-"):
        if sys.stdin is None or sys.stdin.isatty():
            raise click.UsageError("no input: give a file name, or pipe an OBJ into standard input")
        return sys.stdin.buffer.read()
    check_input_path(path)
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise _input_os_error(path, exc) from None


def check_input_path(path: str) -> None:
    """InputError (exit 3) unless `path` names something that exists and is not a directory."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise _input_os_error(path, exc) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("is a directory", path)


def _input_os_error(path: str, exc: OSError) -> InputError:
    if isinstance(exc, FileNotFoundError):
        return InputError("no such file", path)
    if isinstance(exc, IsADirectoryError):
        return InputError("is a directory", path)
    if isinstance(exc, PermissionError):
        return InputError("permission denied", path)
    return InputError(exc.strerror or str(exc), path)


def read_mesh(path: str, lines: bool = False):
    """Read and parse one OBJ input; errors name the file and line. lines=True: with
    mesh.source_lines (the line of every element's statement)."""
    from ..obj import parse_obj

    with stage(f"reading {source_name(path)}"):
        return parse_obj(read_input_bytes(path), source=source_name(path), lines=lines)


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


def write_bytes(data, output: str) -> None:
    """Write `data` whole to OUTPUT ('-': stdout) by meshtool.output's rules: a file atomically
    (temporary file beside it, renamed into place), a device or FIFO in place, never harm."""
    from ..output import write_bytes as _write

    _write(data, output)


def check_extra_output(path: str, option: str, extension: str, inputs=(), output: str | None = None):
    """A usage error (exit 2) unless the extra output `path` of `option` (--plot, --heatmap...)
    ends in `extension` and is neither one of `inputs` nor the -o `output` (same file by
    os.path.samefile, or by real path for one that does not exist yet)."""
    from ..output import same_path

    hint = f"'{option}'"
    if not path:
        raise click.BadParameter("an empty file name", param_hint=hint)
    if path == "-":
        raise click.BadParameter("cannot be standard output ('-'); give a file name", param_hint=hint)
    for source in inputs:
        if same_path(path, source):
            raise click.BadParameter(f"{path} is the input {source}: it would be overwritten",
                                     param_hint=hint)
    if output is not None and same_path(path, output):
        raise click.BadParameter(f"{path} is the output file (-o {output})", param_hint=hint)
    if not path.lower().endswith(extension.lower()):
        raise click.BadParameter(f"{path}: must end in {extension} (the file written is "
                                 f"{extension[1:].upper()})", param_hint=hint)


def write_mesh(mesh, output: str, precision: int | None = None) -> None:
    """Stream the mesh's OBJ text to OUTPUT by write_bytes' rules: format_obj hands it over in
    chunks of at most 1 MiB, written in order into the temporary file (or the device), so the
    text is never held whole. format_obj checks the mesh and its names before the first chunk,
    so a mesh it refuses writes nothing (and a failed write leaves no partial file)."""
    from ..obj import format_obj
    from ..output import open_output

    with stage(f"writing {source_name(output)}"), open_output(output) as fh:
        format_obj(mesh, precision=precision, write=fh.write)


def report(message: str) -> None:
    """A progress/summary line on stderr (silenced by -q)."""
    if not quiet():
        click.echo(message, err=True)


def emit_json(obj) -> None:
    """A machine-readable report on stdout."""
    echo(json.dumps(obj, indent=2, default=_json_default))


def echo(text: str) -> None:
    """A line of text on stdout; a closed or unwritable stdout is an error naming '<stdout>'."""
    stream = sys.stdout
    encoding = getattr(stream, "encoding", None) or "utf-8"
    errors = getattr(stream, "errors", None) or "strict"
    write_bytes((text + "\n").encode(encoding, errors), "-")


def _json_default(value):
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
