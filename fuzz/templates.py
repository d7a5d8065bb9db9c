"""Fuzz target `templates`: batch's command-line templates (meshtool.batch.items, meshtool.batch.plan).

One input is a batch: the first byte picks the command, the rest is split at NUL bytes into the
--out template (empty: none), the command's ARGS (split at 0x01) and the item paths (bytes, as
os.fsdecode gives a file name: what is not UTF-8 is surrogate-escaped). Nothing is run and nothing
is written; paths are only looked up (realpath, stat) in the current directory.

What is checked:
- check_command_line returns or raises click's UsageError (exit 2), nothing else;
- every item's command line is what the templates say (rendered here independently, in one pass:
  a path holding `{name}` is not expanded again; the input appended when ARGS have no placeholder);
- when the batch is accepted: no placeholder batch does not know is left, and parsing every item's
  own command line with click (the truth, item by item) finds no two items writing one file and no
  item writing a file any item reads.
"""

from __future__ import annotations

import os
import re

COMMANDS = ("convert", "normals", "triangulate", "render", "info", "lint", "diff", "uv-check", "transform",
            "package", "csg", "nosuchcmd")
KNOWN = ("{path}", "{name}", "{stem}", "{dir}", "{relpath}")
MODULES = ["meshtool.batch.items", "meshtool.batch.plan", "meshtool.output_plan", "meshtool.cli.outputs"]
MAX_ITEMS = 6


class Finding(Exception):
    pass


def decode(data: bytes):
    """(command, out or None, [item paths]) of one input."""
    if not data:
        return None
    name = COMMANDS[data[0] % len(COMMANDS)]
    parts = data[1:].split(b"\0")
    out = os.fsdecode(parts[0]) if parts and parts[0] else None
    args = [os.fsdecode(a) for a in parts[1].split(b"\1")] if len(parts) > 1 and parts[1] else []
    paths = [os.fsdecode(p) for p in parts[2:2 + MAX_ITEMS] if p and not p.startswith(b"-")]
    return [name, *args[:8]], out, paths


def _expected(template: list[str], item, out):
    """The item's arguments, rendered here apart from meshtool.batch.items (the spec)."""
    name = os.path.basename(item.path)
    parent = item.path[: len(item.path) - len(name)].rstrip("/") or "."
    values = {"{path}": item.path, "{name}": name, "{stem}": os.path.splitext(name)[0], "{dir}": parent,
              "{relpath}": item.relpath}
    pattern = re.compile("|".join(re.escape(k) for k in KNOWN))

    def render(text):
        return pattern.sub(lambda m: values[m.group(0)], text)

    args = [render(a) for a in template]
    if not any(k in a for a in template for k in KNOWN):
        args.append(item.path)
    if out:
        args += ["-o", render(out)]
    return args


def _key(path: str) -> str:
    if "://" in path and not path.startswith("file://"):
        return path
    return os.path.normcase(os.path.realpath(path.removeprefix("file://")))


def _roles(args):
    """(inputs, outputs) of one item's command line parsed by click, or None if it does not parse."""
    import click

    from meshtool.cli import main
    from meshtool.cli.state import State

    command = main.get_command(None, args[0])
    try:
        ctx = command.make_context(f"meshtool {args[0]}", args[1:])
    except click.ClickException:
        return None
    inputs, outputs = [], []
    for param, value in State.of(ctx).paths:
        values = value if isinstance(value, (tuple, list)) else (value,)
        for v in values:
            skip = getattr(param, "template", False) or getattr(param, "directory", False)
            if v in (None, "", "-") or skip:
                continue
            (outputs if param.role == "output" else inputs).append(v)
    return inputs, outputs


def templates(data: bytes) -> None:
    import click

    from meshtool.batch import items as I
    from meshtool.batch.plan import check_command_line

    decoded = decode(data)
    if decoded is None or not decoded[2]:
        return
    command, out, paths = decoded
    batch = [I.Item(p, os.path.basename(p) or p) for p in dict.fromkeys(paths)]
    for item in batch:
        got = I.command_args(list(command), item, out)[0]
        if got != _expected(command, item, out):
            raise Finding(f"templates: {command!r} --out {out!r} for {item.path!r} gives {got!r}, "
                          f"expected {_expected(command, item, out)!r}")
    try:
        check_command_line(command, batch, out)
    except click.UsageError:
        return
    for text in [*command, out or ""]:
        unknown = [p for p in re.findall(r"\{[A-Za-z_][A-Za-z0-9_]*\}", text) if p not in KNOWN]
        if unknown:
            raise Finding(f"templates: accepted the unknown placeholder {unknown[0]} in {text!r}")
    read, written = {}, {}
    parsed = []
    for item in batch:
        roles = _roles(I.command_args(list(command), item, out)[0])
        if roles is not None:
            parsed.append((item, roles))
            for path in roles[0]:
                read.setdefault(_key(path), item.path)
    for item, (_, outputs) in parsed:
        for path in outputs:
            key = _key(path)
            if key in written and written[key] != (item.path, path):
                raise Finding(f"templates: accepted {command!r} --out {out!r}: {written[key][0]!r} and "
                              f"{item.path!r} both write {path!r}")
            if key in read:
                raise Finding(f"templates: accepted {command!r} --out {out!r}: {item.path!r} writes "
                              f"{path!r}, which {read[key]!r} reads")
            written[key] = (item.path, path)


SEEDS = {
    "twins": bytes([0]) + b"out/{name}\0\0in/a/x.obj\0in/b/x.obj",
    "relpath": bytes([0]) + b"out/{relpath}\0--weld\0a.obj\0sub/b.obj",
    "foo": bytes([1]) + b"out/{foo}\0\0a.obj",
    "same": bytes([3]) + b"\0-o\1same.png\0a.obj\0b.obj",
    "render": bytes([3]) + b"\0{path}\1-o\1out/{stem}.png\1--size\0018,8\0a.obj\0b.obj",
    "info": bytes([4]) + b"o/{stem}.txt\0--json\0a.obj",
    "bogus": bytes([4]) + b"\0--bogus\0a.obj",
    "diff": bytes([6]) + b"\0{path}\1golden/{relpath}\1--heatmap\1h/{stem}.obj\0a.obj\0b.obj",
    "lint": bytes([5]) + b"\0--format\1json\1-o\1r/{stem}.json\1--summary-json\1s/{stem}.json\0a.obj",
    "braces": bytes([0]) + b"out/{path}\0\0a/{name}.obj\0a/x.obj",
    "self": bytes([0]) + b"{dir}/{name}\0\0a.obj",
    "cafe": bytes([0]) + b"out/{stem}.ply\0--to\1ply\0caf\xe9.obj\0caf\xe9.OBJ",
    "url": bytes([2]) + b"memory://out/{relpath}\0\0memory://in/a.obj\0file://a.obj",
}


def seeds() -> dict[str, bytes]:
    return dict(SEEDS)
