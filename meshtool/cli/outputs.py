"""The command line's side of meshtool.output_plan: every path parameter says whether it is read
or written, and every command's body runs only after its outputs were checked.

    cls=OutputOption (content=..., strict=...)    an option naming a file the command writes
    cls=InputArgument / cls=InputOption           a parameter naming a file the command reads
    checked(f)                                    common.global_options wraps every command's
                                                  body: plan built and checked (exit 2), then run
                                                  under its guard (open_output refuses any path
                                                  not declared: a bug, exit 4)
    declare(path, option, content)                an output the body learns later (package's
                                                  files; per_input_outputs: uv-check's plots)
    add_references(mesh, path)                    an input's MTL files and textures, once read
    plan_for(ctx) -> OutputPlan                   the plan of a parsed command line (batch's check)

A test (tests/test_outputs.py) walks every command's parameters: a path-like one that is neither
an OutputOption nor an input parameter fails it, so a new output cannot bypass the plan.
"""

from __future__ import annotations

import functools
import os

import click

from ..output_plan import OutputConflict, OutputPlan, guarded
from .state import State


class _Role:
    role = "input"

    def process_value(self, ctx, value):
        value = super().process_value(ctx, value)
        State.of(ctx).paths.append((self, value))
        return value


class InputArgument(_Role, click.Argument):
    """An argument naming input files (never written)."""


class InputOption(_Role, click.Option):
    """An option naming an input file (--config, --compare, --baseline): never written."""


class OutputOption(_Role, click.Option):
    """An option naming a file the command writes. content: what it holds (a key of
    output_plan.CONTENT or a mesh format family, or a function of the click context returning
    one); strict: the name must end in that content's extension; template: a batch template (batch checks it);
    directory: the directory the command writes its files into (they are declared by the body)."""

    role = "output"

    def __init__(self, *args, content=None, strict=False, template=False, directory=False, **kwargs):
        super().__init__(*args, **kwargs)
        self.content, self.strict = content, strict
        self.template, self.directory = template, directory


def option_name(param) -> str:
    return param.opts[0] if getattr(param, "opts", None) else param.name


def plan_for(ctx) -> OutputPlan:
    """The OutputPlan of a parsed command (its role parameters' values), checked: a conflict is
    a click.BadParameter (exit 2) naming the option."""
    plan = OutputPlan()
    plan.params = {}
    for param, value in State.of(ctx).paths:
        values = value if isinstance(value, (tuple, list)) else (value,)
        for v in values:
            if v is None or v == "":
                continue
            if param.role == "input":
                plan.add_input(v)
            elif param.directory:
                plan.directories.append(v)
            elif not param.template:
                content = param.content(ctx) if callable(param.content) else param.content
                plan.add_output(option_name(param), v, content, param.strict)
                plan.params[option_name(param)] = param
    _check(plan, ctx)
    return plan


def _check(plan: OutputPlan, ctx) -> None:
    try:
        plan.check()
    except OutputConflict as exc:
        param = plan.params.get(exc.option)
        raise click.BadParameter(exc.message, ctx=ctx, param=param,
                                 param_hint=None if param else f"'{exc.option}'") from None


def checked(f):
    """Run the command body `f` after its outputs passed the plan, under the plan's guard."""

    @functools.wraps(f)
    def run(*args, **kwargs):
        ctx = click.get_current_context()
        plan = State.of(ctx).plan = plan_for(ctx)
        with guarded(plan):
            return f(*args, **kwargs)

    return run


def current_plan():
    return State.of().plan


def declare(path, option: str, content: str | None = None, strict: bool = False) -> None:
    """Add an output of `option` the body found out (checked at once: exit 2 on a conflict)."""
    plan = current_plan()
    if plan is None:
        return
    ctx = click.get_current_context()
    plan.add_output(option, path, content, strict)
    plan.params.setdefault(option, next((p for p in ctx.command.params if option in getattr(p, "opts", ())),
                                        None))
    _check(plan, ctx)


def write_guard():
    """The plan's guard again, for what is written after the body returned (--summary-json)."""
    plan = current_plan()
    return guarded(plan) if plan is not None else _nothing()


class _nothing:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def add_references(mesh, path) -> None:
    """Declare the files input `path` (read as `mesh`) refers to: its MTL files and their
    textures, which no output of the command may be. Only when the command writes files."""
    plan = current_plan()
    if plan is None or not plan.has_files:
        return
    import warnings

    from ..files.mtl import load_libraries, texture_entries

    source = "<stdin>" if path in (None, "-") else path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        libraries = load_libraries(mesh, path)
        textures = texture_entries(libraries)
    for f in libraries:
        if f.path is not None and not f.embedded:
            plan.add_reference(f.path, f"the MTL file of {source} (mtllib {f.name})")
    for t in textures:
        if t.get("resolved"):
            where = f"{t['map']} {t['path']} in {t['mtllib']}"
            plan.add_reference(t["resolved"], f"a texture of {source} ({where})")
    _check(plan, click.get_current_context())


def declare_files(out_dir: str, names, option: str = "-o") -> None:
    """Declare the files a command writes into the directory out_dir (package's -o)."""
    for name in names:
        declare(os.path.join(out_dir, name), option)


def per_input_outputs(path, inputs, option: str, extension: str):
    """The files an extra output such as uv-check's --plot OUT.png names, one per input: `path`
    itself for one input, else OUT-NAME.png (NAME the input's stem, numbered where one repeats;
    'stdin' for standard input), declared in the plan; each checked by check_extra_output.
    None when `path` is None."""
    if path is None:
        return None
    check_extra_output(path, option, extension, inputs)
    if len(inputs) == 1:
        return [path]
    root, ext = os.path.splitext(path)
    out, seen = [], set()
    for i, source in enumerate(inputs):
        stem = "stdin" if source in (None, "-") else os.path.splitext(os.path.basename(source))[0]
        if stem in seen:
            stem = f"{stem}-{i + 1}"
        seen.add(stem)
        out.append(f"{root}-{stem}{ext}")
        declare(out[-1], option, extension[1:], strict=True)
    for each in out:
        check_extra_output(each, option, extension, inputs)
    return out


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
