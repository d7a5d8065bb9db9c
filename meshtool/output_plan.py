"""Which paths one command may write: declared before it writes any, checked against each other.

meshtool.output says how a path is written; this module says whether it may be. A command (the
CLI does it for every one: meshtool.cli.outputs) declares what it reads and what it will write,
and the plan refuses, before any work starts:

- an output that is an input (the same file by inode, or by real path for one that does not
  exist yet: symlinks, `./` and `..` spellings, hard links),
- an output that is a file an input refers to (its MTL files, their textures),
- an output that is another output of the same command,
- an output whose extension says other content than what is written (`render -o x.jpg`).

    plan = OutputPlan()
    plan.add_input(path, what="the input")          never written
    plan.add_reference(path, what)                  a file an input refers to: never written
    plan.add_output(option, path, content, strict)  written by `option` (its name in messages)
    plan.check()                                    OutputConflict (exit 2) for the first problem
    plan.claim(path)                                meshtool.output asks: was `path` declared?

    with guarded(plan): ...                         open_output refuses undeclared paths in here

`content` is what is written: a key of CONTENT ('mesh', 'png', 'picture', 'json', ...), or None
(anything). strict: the name must end in one of the content's extensions (--plot x must be
.png); otherwise only a name whose extension is known to mean something else is refused, so
`-o out`, `-o /dev/stdout` and `-o some.fifo` stay possible. '-' (standard output) is never
compared with anything.
"""

from __future__ import annotations

import contextlib
import os
import stat

from .errors import UsageError
from .output import WRITE_GUARD, display_name

# content -> (the extensions that hold it, how a message names it); "mesh" and each mesh format's
# family ("ply") come from the format registry (meshtool.formats.registry: content())
CONTENT = {
    "mtl": ((".mtl",), "MTL"),
    "png": ((".png",), "PNG"),
    "gif": ((".gif",), "GIF"),
    "picture": ((".png", ".gif"), "a PNG (or, for .gif, a GIF) picture"),
    "json": ((".json",), "JSON"),
    "jsonl": ((".jsonl",), "JSON lines"),
    "xml": ((".xml",), "XML"),
    "junit": ((".xml",), "JUnit XML"),
    "sarif": ((".sarif", ".json"), "SARIF (JSON)"),
    "csv": ((".csv",), "CSV"),
    "text": ((), "a text report"),
}
# extensions that say what a file holds: a name ending in one of these that the content does not
# list is refused (a name with another or no extension is not)
KNOWN_EXTENSIONS = frozenset({
    ".mtl", ".png", ".gif", ".jpg", ".jpeg", ".tga", ".tif", ".tiff", ".bmp",
    ".webp", ".exr", ".hdr", ".ktx", ".ktx2", ".dds", ".bin", ".json", ".jsonl", ".xml", ".sarif",
    ".csv", ".html", ".htm", ".svg", ".pdf", ".zip", ".gz", ".npy", ".npz", ".toml", ".yaml", ".yml",
    ".py", ".vtk", ".vtp", ".fbx", ".dae", ".usd", ".usdz", ".3ds", ".blend",
})


class OutputConflict(UsageError):
    """An output the plan refuses (exit 2): `option` is the option's name ('-o', '--plot'),
    `message` says which path and why."""

    def __init__(self, option: str, message: str):
        super().__init__(f"{option}: {message}")
        self.option = option
        self.message = message


def path_keys(path) -> frozenset:
    """What identifies the file `path` names: its real path (symlinks resolved as far as they go,
    so a path not made yet has one too) and, when it exists, its device and inode (a hard link,
    a bind mount). Two paths that share a key are the same file. A URL is its own key. A device,
    FIFO or socket has none: it is written in place (meshtool.output), so `-o /dev/null
    --summary-json /dev/null` or `/dev/stdin` with `-o /dev/stdout` on one terminal harm nothing."""
    name = os.fspath(path)
    if "://" in name and not name.startswith("file://"):
        return frozenset({("url", name)})
    if name.startswith("file://"):
        name = name[len("file://"):]
    try:
        st = os.stat(name)
    except (OSError, ValueError):
        st = None
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        return frozenset()   # a device, FIFO or socket is written in place, never replaced: no conflict
    try:
        real = os.path.realpath(name)
    except ValueError:   # a NUL byte: no file has that name (the write says so)
        real = os.path.abspath(name)
    keys = {("path", os.path.normcase(real))}
    if st is not None:
        keys.add(("inode", st.st_dev, st.st_ino))
    return frozenset(keys)


def _real(path: str) -> str:
    try:
        return os.path.realpath(path)
    except ValueError:
        return os.path.abspath(path)


def _registry():
    from .formats import registry

    return registry


def content_extensions(content: str) -> tuple[tuple[str, ...], str]:
    """(the extensions that hold `content`, how a message names it): CONTENT's, or for "mesh"
    and a mesh format's family the format registry's."""
    if content in CONTENT:
        return CONTENT[content]
    registry = _registry()
    if content == "mesh":
        labels = ", ".join(dict.fromkeys(e.label for e in registry.formats().values()))
        return registry.extensions(), f"a mesh ({labels}, by extension or --to)"
    family = registry.families()[content]
    return family, {"GLTF": "glTF"}.get(content.upper(), content.upper())


def content_problem(path: str, content: str | None, strict: bool = False) -> str | None:
    """Why `path` may not hold `content` (its extension says otherwise), or None."""
    if content is None or path in (None, "-"):
        return None
    extensions, label = content_extensions(content)
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext in extensions:
        return None
    if strict and extensions:
        wanted = " or ".join(extensions)
        return f"{path}: must end in {wanted} (the file written is {label})"
    if ext in KNOWN_EXTENSIONS or ext in _registry().extensions():
        wanted = " or ".join(extensions) if extensions else "another extension"
        return f"{path}: a {ext} name for {label}: give a name ending in {wanted}"
    return None


class _Entry:
    __slots__ = ("option", "path", "keys", "what", "content", "strict")

    def __init__(self, option, path, keys, what=None, content=None, strict=False):
        self.option, self.path, self.keys = option, path, keys
        self.what, self.content, self.strict = what, content, strict


class OutputPlan:
    """The inputs, referenced files and outputs of one command (see the module docstring)."""

    def __init__(self):
        self.inputs: list[_Entry] = []
        self.outputs: list[_Entry] = []
        self.directories: list[str] = []   # directories the command writes files into (package -o)
        self._checked = 0   # outputs[:_checked] passed check() against everything known then

    # ------------------------------------------------------------------ declaring
    def add_input(self, path, what: str = "the input") -> None:
        if path in (None, "-"):
            return
        self.inputs.append(_Entry(None, os.fspath(path), path_keys(path), what))
        self._checked = 0

    def add_reference(self, path, what: str) -> None:
        """A file an input refers to (`what`: 'the MTL file of a.obj')."""
        self.add_input(path, what)

    def add_output(self, option: str, path, content: str | None = None, strict: bool = False) -> None:
        if path in (None, "-"):
            return
        self.outputs.append(_Entry(option, os.fspath(path), path_keys(path), content=content, strict=strict))

    @property
    def has_files(self) -> bool:
        """Does the command write any file (not only standard output)?"""
        return bool(self.outputs or self.directories)

    # ------------------------------------------------------------------ checking
    def check(self) -> None:
        """OutputConflict for the first output that is an input, a referenced file, another output
        of this command, or named for other content than it gets."""
        by_key = {}
        for entry in self.inputs:
            for key in entry.keys:
                by_key.setdefault(key, entry)
        for entry in self.outputs:
            other = next((by_key[k] for k in entry.keys if k in by_key), None)
            if other is not None:
                raise OutputConflict(entry.option, self._why(entry, other))
            for key in entry.keys:
                by_key.setdefault(key, entry)
        for entry in self.outputs:   # after: "it is the input" says more than "not a .png"
            problem = content_problem(entry.path, entry.content, entry.strict)
            if problem:
                raise OutputConflict(entry.option, problem)
        self._checked = len(self.outputs)

    @staticmethod
    def _why(entry: _Entry, other: _Entry) -> str:
        if other.option is None:
            if other.what == "the input":
                return f"{entry.path} is the input {other.path}: it would be overwritten"
            return f"{entry.path} is {other.what}: it would be overwritten"
        if other.option == entry.option:
            return f"{entry.path} is written twice by {entry.option} (also as {other.path})"
        return f"{entry.path} is also the output of {other.option} ({other.path})"

    def claim(self, path) -> bool:
        """True when `path` is standard output or names a file declared as an output (and the
        plan was checked since)."""
        if path in (None, "-"):
            return True
        keys, real = path_keys(path), _real(os.fspath(path))
        return any(keys & entry.keys or _real(entry.path) == real
                   for entry in self.outputs[:self._checked])


@contextlib.contextmanager
def guarded(plan: OutputPlan):
    """While this runs, meshtool.output.open_output writes only paths `plan` declared: any other
    is a bug (a command that writes a file without declaring it), refused before anything is
    created (UndeclaredOutput, an internal error)."""

    def check(path):
        if not plan.claim(path):
            raise UndeclaredOutput(f"{display_name(path)}: written without being declared to "
                                   "meshtool.output_plan (a bug: every output must be declared)")

    token = WRITE_GUARD.set(check)
    try:
        yield plan
    finally:
        WRITE_GUARD.reset(token)


class UndeclaredOutput(RuntimeError):
    """A command wrote a path it did not declare (an internal error, exit 4)."""
