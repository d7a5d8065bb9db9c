"""The items of a batch: INPUTS (files, directories, globs, fsspec URLs, a list file) expanded to
paths, and each item's command line rendered from the template.

Placeholders in the command's ARGS and in --out: {path} (the input as found), {name} (its file
name), {stem} (the name without its extension), {dir} (its directory) and {relpath} (the path
relative to the input root it was found under: the directory or the glob's fixed prefix; a file
given by name is its own root, so its relpath is its name). With no placeholder in ARGS, the input
path is appended as the last argument.
"""

from __future__ import annotations

import glob
import os
import posixpath
import re
from dataclasses import dataclass

PLACEHOLDERS = ("{path}", "{name}", "{stem}", "{dir}", "{relpath}")


@dataclass(frozen=True, slots=True)   # slots: a 10,000-item batch holds 10,000 of them
class Item:
    path: str      # local path or URL, as found
    relpath: str   # relative to its input root, '/'-separated

    def fields(self) -> dict[str, str]:
        name = posixpath.basename(self.path) if is_url(self.path) else os.path.basename(self.path)
        parent = self.path[: len(self.path) - len(name)].rstrip("/") or "."
        return {"{path}": self.path, "{name}": name, "{stem}": os.path.splitext(name)[0],
                "{dir}": parent, "{relpath}": self.relpath}


def is_url(path: str) -> bool:
    return "://" in path


_PLACEHOLDER = re.compile("|".join(re.escape(p) for p in PLACEHOLDERS))


def render(text: str, item: Item) -> str:
    """`text` with each placeholder replaced by the item's value, in one pass: a value that holds
    a placeholder itself (a file named `{name}.obj`) is not expanded again."""
    fields = item.fields()
    return _PLACEHOLDER.sub(lambda m: fields[m.group(0)], text)


def command_args(template: list[str], item: Item, out: str | None) -> tuple[list[str], str | None]:
    """(the item's meshtool arguments, its -o output or None)."""
    args = [render(a, item) for a in template]
    if not any(p in a for a in template for p in PLACEHOLDERS):
        args.append(item.path)
    output = render(out, item) if out else None
    if output is not None:
        args += ["-o", output]
    return args, output


def expand(inputs, pattern: str = "*.obj", from_list: str | None = None) -> tuple[list[Item], list[str]]:
    """(the items, in order and without repeats; messages for inputs that matched nothing)."""
    found, seen, empty = [], set(), []

    def add(path, relpath):
        if path not in seen:
            seen.add(path)
            found.append(Item(path, relpath))

    sources = list(inputs)
    if from_list:
        with open(from_list, encoding="utf-8") as fh:
            sources += [line.strip() for line in fh if line.strip() and not line.lstrip().startswith("#")]
    for source in sources:
        before = len(found)
        expand_one = _expand_url if is_url(source) else _expand_local
        for path, relpath in expand_one(source, pattern):
            add(path, relpath)
        if len(found) == before and source not in seen:
            empty.append(f"{source}: no file matches")
    return found, empty


def _expand_local(source: str, pattern: str):
    if os.path.isdir(source):
        for top, dirs, files in os.walk(source):
            dirs.sort()
            for name in sorted(files):
                if glob.fnmatch.fnmatch(name, pattern):
                    path = os.path.join(top, name)
                    yield path, os.path.relpath(path, source).replace(os.sep, "/")
    elif glob.has_magic(source):
        root = _fixed_prefix(source)
        for path in sorted(glob.glob(source, recursive=True)):
            if os.path.isfile(path):
                yield path, os.path.relpath(path, root or ".").replace(os.sep, "/")
    else:   # a file (or a missing one: its item fails as bad input, as the command alone would)
        yield source, os.path.basename(source)


def _fixed_prefix(pattern: str) -> str:
    parts = pattern.replace(os.sep, "/").split("/")
    fixed = []
    for part in parts[:-1]:
        if glob.has_magic(part):
            break
        fixed.append(part)
    return "/".join(fixed)


def _expand_url(source: str, pattern: str):
    import fnmatch

    import fsspec

    fs, root = fsspec.core.url_to_fs(source)
    url = fs.unstrip_protocol

    if fs.isdir(root):
        base = root.rstrip("/")
        for path in sorted(fs.find(root)):
            if fnmatch.fnmatch(posixpath.basename(path), pattern):
                yield url(path), posixpath.relpath(path, base)
    elif glob.has_magic(root):
        base = _fixed_prefix(root)
        for path in sorted(fs.glob(root)):
            yield url(path), posixpath.relpath(path, base or "/")
    else:
        yield source, posixpath.basename(root)
