"""A batch's command line, checked once before any item runs: a usage error (exit 2), not one
`bad_input` per item.

    check_command_line(command, items, out, report, junit)
    check_items(outputs, inputs, items, own)   its step between items (the fuzz tests replace it)

- every placeholder in ARGS and --out is one batch knows ({path} {name} {stem} {dir} {relpath});
- COMMAND is a meshtool command, and its options parse (`-- info --bogus` is refused here);
- --out is given only to a command that writes its result with -o;
- the outputs of one item pass meshtool.output_plan (not an input, not another output of the
  item, an extension that fits: `-- render -o x.jpg`);
- no two items write one file (`--out 'out/{name}'` with in/a/x.obj and in/b/x.obj, or an output
  without a placeholder, `-- render -o same.png`, for more than one item), no item writes
  another's input, and none writes --report or --junit.

The command is parsed with its placeholders in place ({path} is the input), so what it writes
is known as templates, rendered per item (cheaply: no command line is parsed per item).
"""

from __future__ import annotations

import re
import shlex

import click

from ..output_plan import path_keys
from . import items as I

PLACEHOLDER = re.compile(r"\{[A-Za-z_][A-Za-z0-9_]*\}")
HELP_TOKENS = ("-h", "--help", "--version")


class _TemplateItem(I.Item):
    """An Item whose placeholders render as themselves: the command line as a template."""

    def fields(self) -> dict[str, str]:
        return {p: p for p in I.PLACEHOLDERS}


TEMPLATE = _TemplateItem("{path}", "{relpath}")


def unknown_placeholders(text: str) -> list[str]:
    return [p for p in PLACEHOLDER.findall(text) if p not in I.PLACEHOLDERS]


def check_command_line(command, items, out=None, report=None, junit=None) -> None:
    """click.UsageError (exit 2) for the first problem of the batch's command line (see above)."""
    known = ", ".join(I.PLACEHOLDERS)
    if out is not None and unknown_placeholders(out):
        raise click.BadParameter(f"'{out}': unknown placeholder {unknown_placeholders(out)[0]} "
                                 f"(known: {known})", param_hint="'--out'")
    for arg in command:
        if unknown_placeholders(arg):
            raise click.UsageError(f"the command's argument '{arg}': unknown placeholder "
                                   f"{unknown_placeholders(arg)[0]} (known: {known})")
    ctx, line = _parse(command, out)
    _check_rendering(command, items, out)
    outputs, inputs = _templates(ctx, line, out)
    check_items(outputs, inputs, items, {"--report": report, "--junit": junit})


def _parse(command, out):
    """(the parsed context of the command line as a template, that line for messages)."""
    from ..cli import main

    name = command[0]
    sub = main.get_command(None, name) if name != "batch" else None
    if sub is None:
        what = "batch cannot run batch" if name == "batch" else f"no such command '{name}'"
        names = ", ".join(c for c in main.list_commands(None) if c != "batch")
        raise click.UsageError(f"{what} (after `--`: one of {names})")
    args, _ = I.command_args(list(command), TEMPLATE, out)
    line = shlex.join(["meshtool", *args])
    if out is not None and not any("-o" in getattr(p, "opts", ()) for p in sub.params):
        raise click.BadParameter(f"`meshtool {name}` writes no file with -o (it prints its report: "
                                 "--report or --junit keep it)", param_hint="'--out'")
    if out is not None and any(a in ("-o", "--output") or a.startswith("--output=") for a in command[1:]):
        raise click.BadParameter("the command has its own -o: give the output once (--out, or -o in "
                                 "the command)", param_hint="'--out'")
    if any(a in HELP_TOKENS for a in args[1:]):
        raise click.UsageError(f"`{line}`: run `meshtool {name} --help` on its own")
    try:
        ctx = sub.make_context(f"meshtool {name}", args[1:])
    except click.ClickException as exc:
        raise click.UsageError(f"`{line}`: {exc.format_message()}") from None
    return ctx, line


def _check_rendering(command, items, out) -> None:
    """Every item's command line has the shape of the template that was parsed: no placeholder
    is empty for an item (`-o{stem}` would become `-o` and take the next argument as its file),
    and no value makes an argument an option (a file named `-o.obj`, an input `-x.obj`)."""
    templates = [a for a in command[1:] if any(p in a for p in I.PLACEHOLDERS)]
    templates += [out] if out is not None else []
    appended = not any(p in a for a in command for p in I.PLACEHOLDERS)
    for item in items:
        if appended and item.path.startswith("-"):
            raise click.UsageError(f"the input {item.path} would be read as an option: give it as "
                                   f"./{item.path}")
        fields = item.fields()
        for template in templates:
            empty = [p for p in I.PLACEHOLDERS if p in template and not fields[p]]
            if empty:
                raise click.UsageError(f"'{template}': {empty[0]} is empty for {item.path}")
            rendered = I.render(template, item)
            if rendered.startswith("-") and not template.startswith("-"):
                raise click.UsageError(f"'{template}' is '{rendered}' for {item.path}: an option, not a "
                                       "file name")


def _templates(ctx, line, out):
    """([(option, template)] of the files an item writes, [template] of the files it reads)."""
    from ..cli.outputs import plan_for

    try:
        plan = plan_for(ctx)
    except click.ClickException as exc:
        raise click.UsageError(f"`{line}`: {exc.format_message()}") from None
    outputs = [("--out" if out is not None and e.path == out and e.option == "-o" else e.option, e.path)
               for e in plan.outputs]
    return outputs, [e.path for e in plan.inputs]


def _check_own(inputs, items, own) -> None:
    """--report and --junit are not a file an item reads (a --pattern '*' batch could hold them)."""
    mine = {key: (option, path) for option, path in own.items() if path is not None
            for key in path_keys(path)}
    if not mine:
        return
    for template in inputs:
        per_item = any(p in template for p in I.PLACEHOLDERS)
        for item in items if per_item else items[:1]:
            path = I.render(template, item)
            for key in path_keys(path):
                if key in mine:
                    option, own_path = mine[key]
                    raise click.BadParameter(f"{own_path} is the input {path}: it would be overwritten",
                                             param_hint=f"'{option}'")


def check_items(outputs, inputs, items, own) -> None:
    """The rules between items (the module docstring's last point): no two items write one file,
    none writes another's input or an `own` output ({option: path}: --report, --junit)."""
    _check_own(inputs, items, own)
    if not outputs:
        return
    readers = {}   # key -> the item (or option) reading that file
    for template in inputs:
        per_item = any(p in template for p in I.PLACEHOLDERS)
        for item in items if per_item else items[:1]:
            for key in path_keys(I.render(template, item)):
                readers.setdefault(key, f"the input {I.render(template, item)}")
    for option, path in own.items():
        if path is not None:
            for key in path_keys(path):
                readers.setdefault(key, f"the {option} file")
    written = {}   # key -> (option, item path, the file)
    for option, template in outputs:
        shown = f"{option} '{template}'"
        if not any(p in template for p in I.PLACEHOLDERS) and len(items) > 1:
            raise click.UsageError(f"{shown} has no placeholder: all {len(items)} items would write "
                                   f"{template} (use one, e.g. 'out/{{stem}}.png')")
        for item in items:
            target = I.render(template, item)
            keys = path_keys(target)
            for key in keys:
                if key in written:
                    first = written[key]
                    raise click.UsageError(f"{shown} maps {first[1]} and {item.path} to one file, "
                                           f"{target}" if first[0] == option else
                                           f"{target} ({shown} of {item.path}) is also {first[0]} "
                                           f"of {first[1]}")
                if key in readers:
                    raise click.UsageError(f"{target} ({shown} of {item.path}) is {readers[key]}: "
                                           "it would be overwritten")
            written.update(dict.fromkeys(keys, (option, item.path)))
