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
import contextvars
import json
import re
import sys
import time

import click

from ..errors import LossError  # noqa: F401 (common.LossError)
from .input_options import allow_outside, allow_outside_option, unknown_format  # noqa: F401 (common.*)
from .outputs import InputArgument, OutputOption, add_references, check_extra_output, checked, write_guard

__all__ = ["check_extra_output"]   # re-exported: it lives with the rest of the output rule (outputs.py)


def global_options():
    """-q/--quiet and --debug, accepted after the subcommand name as well as before it."""

    def set_flag(ctx, param, value):
        if value:
            root = ctx.find_root()
            root.obj = root.obj or {}
            root.obj[param.name] = True
        return value

    def decorate(f):
        f = checked(f)   # every command's body runs after its outputs passed meshtool.output_plan
        f = click.option("--debug", is_flag=True, expose_value=False, callback=set_flag,
                         help="Show a Python traceback for errors.")(f)
        f = click.option("-q", "--quiet", is_flag=True, expose_value=False, callback=set_flag,
                         help="Print nothing but errors.")(f)
        f = summary_json_option()(f)
        return f

    return decorate


def summary_json_option():
    """--summary-json FILE (every command has it, through global_options): when the command ends,
    write the summary it recorded with record_summary() (what --json prints, or the dict behind
    its summary line) to FILE as JSON. `meshtool batch` puts it in each item's "report"."""

    def callback(ctx, param, value):
        if value is not None:
            if value in ("", "-"):
                raise click.BadParameter("give a file name", ctx=ctx, param=param)
            ctx.call_on_close(lambda: _write_summary(ctx, value))
        return value

    def _write_summary(ctx, path):
        state = ctx.find_root().obj or {}
        if "summary" in state:
            text = json.dumps(state["summary"], indent=2, default=_json_default) + "\n"
            with write_guard():
                write_bytes(text.encode(), path)

    return click.option("--summary-json", type=click.Path(dir_okay=False), default=None, cls=OutputOption,
                        content="json", metavar="FILE", expose_value=False, callback=callback,
                        help="Write the command's summary as JSON to FILE (the --json report, or "
                             "the data of the summary line).")


# Where `meshtool batch`'s worker takes each command's summary in-process (a dict it sets for the
# run; the summary lands under "summary"), instead of a --summary-json file written and read back.
SUMMARY_SINK: contextvars.ContextVar[dict | None] = contextvars.ContextVar("meshtool_summary_sink",
                                                                           default=None)


def record_summary(summary) -> None:
    """Remember `summary` (a JSON-able dict or list) as the command's summary for --summary-json."""
    ctx = click.get_current_context(silent=True)
    if ctx is not None:
        root = ctx.find_root()
        root.obj = root.obj or {}
        root.obj["summary"] = summary
        sink = SUMMARY_SINK.get()
        if sink is not None:
            sink["summary"] = summary


def input_argument(multiple: bool = False):
    """INPUT (or INPUT... with multiple=True); '-' or nothing means standard input.

    click checks nothing about the path (its checks exit 2): a missing file or a directory is
    bad input, exit 3, said by read_input_bytes."""
    path = click.Path(allow_dash=True)
    if multiple:
        argument = click.argument("inputs", nargs=-1, type=path, metavar="[INPUT]...", cls=InputArgument)
    else:
        argument = click.argument("input", type=path, default="-", required=False, cls=InputArgument)

    def decorate(f):
        return argument(input_options()(f))

    return decorate


def input_options():
    """--from FORMAT and --weld, which read_mesh applies to every input of the command (for a
    command whose inputs are not input_argument's, such as diff's A B and csg's A B [C]...)."""

    def decorate(f):
        # a command with its own --weld (convert: the same op, with tolerances; csg: of the result)
        # keeps it
        if not any("--weld" in p.opts for p in getattr(f, "__click_params__", [])):
            f = click.option("--weld", is_flag=True, expose_value=False, callback=_set_meta,
                             help="Merge exactly equal positions after reading (an STL's triangle "
                                  "soup).")(f)
        f = allow_outside_option()(f)
        return click.option("--from", "from_format", type=click.Choice(read_formats()), default=None,
                            expose_value=False, callback=_set_meta,
                            help="Input format (default: by extension; OBJ otherwise and on stdin).")(f)

    return decorate


def read_formats() -> tuple[str, ...]:
    """The --from choices: the registry's read formats (meshtool.formats.registry)."""
    from ..formats.registry import read_names

    return read_names()


def write_formats() -> tuple[str, ...]:
    """The --to choices: the registry's write formats."""
    return tuple(e.name for e in _write_entries())


def _write_entries():
    from ..formats.registry import formats

    return [entry for entry in formats().values() if entry.writes]


def _set_meta(ctx, param, value):
    """Format options reach read_mesh/write_mesh through the context (no command passes them)."""
    ctx.meta[f"meshtool.{param.name}"] = value
    return value


def _meta(name: str, default=None):
    ctx = click.get_current_context(silent=True)
    return ctx.meta.get(f"meshtool.{name}", default) if ctx is not None else default


def output_options(precision: bool = True):
    """-o/--output (default standard output) and --precision N."""

    def decorate(f):
        if precision:
            f = click.option("--precision", type=click.IntRange(0, 17), default=None, metavar="N",
                             help="Write at most N digits after the decimal point (default: the "
                                  "shortest digits that read back as the same float64).")(f)
        f = click.option("--fail-on-loss", is_flag=True, expose_value=False, callback=_set_meta,
                         help="Exit 1 (writing nothing) if the output format cannot hold all of the "
                              "mesh (instead of listing what is dropped on stderr).")(f)
        f = click.option("--embed", is_flag=True, expose_value=False, callback=_set_meta,
                         help="glTF: put the materials' texture images into the file.")(f)
        f = click.option("--to", "to_format", type=click.Choice(write_formats()), default=None,
                         expose_value=False, callback=_set_meta,
                         help="Output format (default: by extension; OBJ otherwise and on stdout): "
                              + "; ".join(f"{e.name} {e.description}" for e in _write_entries()) + ".")(f)
        f = output_option(content=mesh_content)(f)
        return f

    return decorate


def output_option(*names: str, help: str = "Output file (default: standard output).", default="-",
                  content=None):
    """An output path option (-o/--output unless `names`) holding `content` (meshtool.output_plan;
    a function of the context for content that depends on other options): '' is a usage error;
    an input, another output or a mismatched extension is refused before the command runs (exit
    2), anything else is checked when written (meshtool.output): a directory or a read-only file
    exits 3."""
    return click.option(*(names or ("-o", "--output")), type=click.Path(allow_dash=True), cls=OutputOption,
                        content=content, default=default, callback=_nonempty_path, help=help)


def mesh_content(ctx) -> str:
    """What a mesh output holds: the --to format's family, else any mesh format (by extension)."""
    to = ctx.meta.get("meshtool.to_format")
    if not to:
        return "mesh"
    from ..formats.registry import get

    return get(to).family


def _nonempty_path(ctx, param, value):
    if value is not None and value == "":
        raise click.BadParameter("an empty file name (use '-' for standard output)", ctx=ctx, param=param)
    return value


_ASCII_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|nan)", re.I)


class AsciiFloat(click.ParamType):
    """A float option that, unlike click's FLOAT, refuses '1_0' and non-ASCII digits."""

    name = "float"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        text = str(value).strip()
        if not _ASCII_NUMBER.fullmatch(text):
            self.fail(f"{value!r} is not a number (ASCII digits only)", param, ctx)
        return float(text)


FLOAT = AsciiFloat()


def parse_numbers(text: str, counts, what: str, ctx=None, param=None) -> list[float]:
    """'1,2,3' (or '1 2 3') -> [1.0, 2.0, 3.0]; a usage error naming `what` unless there are
    len in `counts` numbers."""
    parts = [p for p in text.replace(",", " ").split() if p]
    # float() also takes '1_0' and non-ASCII digits ('٣', '３'): only plain ASCII numbers are numbers
    if not all(_ASCII_NUMBER.fullmatch(p) for p in parts):
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param)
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


def output_name(path: str) -> str:
    """An output as messages and summaries name it: '<stdout>' for '-'."""
    return "<stdout>" if path in (None, "-") else path


def read_input_bytes(path: str) -> bytes:
    """The whole input, from a file or standard input. A terminal on stdin is a usage error."""
    from ..files import read_bytes

    if path in (None, "-"):
        _check_stdin()
        return sys.stdin.buffer.read()
    return read_bytes(path)   # a large file in pieces, by threads


def check_input_path(path: str) -> None:
    """InputError (exit 3) unless `path` names something that exists and is not a directory."""
    from ..files import check_input_path as check

    check(path)


def _check_stdin() -> None:
    if sys.stdin is None or sys.stdin.isatty():
        raise click.UsageError("no input: give a file name, or pipe an OBJ into standard input")


def read_mesh(path: str, lines: bool = False):
    """Read and parse one input (meshtool.files.read, with the command's --from, --weld and
    --allow-outside); errors name the file and line. lines=True: with mesh.source_lines (the line
    of every element's statement)."""
    return read_mesh_source(path, lines)[0]


def read_mesh_source(path: str, lines: bool = False):
    """(mesh, format name, data): read_mesh's mesh, the input's format (--from, the extension or
    stdin's magic bytes) and, when that is OBJ, the bytes read (None for other formats), for a
    command that points into the OBJ text (lint's line numbers and source checks)."""
    from ..files import UnclaimedInput, load

    if path in (None, "-"):
        _check_stdin()
    try:
        loaded = load(path if path is not None else "-", _meta("from_format"), weld=bool(_meta("weld")),
                      lines=lines, keep_text=True, progress=stage)
    except UnclaimedInput as exc:
        raise unknown_format(exc.plain) from None
    add_references(loaded.mesh, path)   # its MTL files and textures: no output may be one of them
    return loaded.mesh, loaded.format.name, loaded.data


def input_format(path: str) -> str:
    """--from, else the extension's format ('obj' for any other name and on standard input)."""
    from ..files.reading import choose

    return choose(None if path in (None, "-") else path, None, _meta("from_format")).name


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


def write_mesh(mesh, output: str, precision: int | None = None, source=None) -> None:
    """Write the mesh to OUTPUT in the format --to or the extension names (OBJ otherwise), by
    meshtool.files.write with the command's --embed and --fail-on-loss: atomically, block by
    block (OBJ text streamed in chunks of at most 1 MiB, never held whole), what the format cannot
    hold listed on stderr. source: the input path(s) the mesh was read from, so that its mtllibs
    are rewritten relative to the output's directory (and a glTF's materials found)."""
    from ..files import write

    write(mesh, output, _meta("to_format"), precision=precision, embed=bool(_meta("embed")),
          fail_on_loss=bool(_meta("fail_on_loss")), sources=source, progress=stage)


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


json_default = _json_default   # what --json and --summary-json serialize numpy values with (batch too)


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
