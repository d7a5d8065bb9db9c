"""Whose files: the one rule for the files an asset refers to (security model, docs/conventions.md).

An asset's references (an OBJ's `mtllib`, an MTL's `map_*`, a glTF's buffer and image URIs)
resolve only inside the asset's own directory tree: the directory of the file given on the
command line (the current directory for standard input), after symlinks. Anything else is an
InputError (exit 3) naming the reference and the file that holds it, unless the user widened the
tree on purpose (`--allow-outside PATH`, lint's `allow-outside` key): allowed() holds those paths.

    asset_root(path) -> str                         the real directory tree of the asset at `path`
    check_inside(target, root, name, referrer, line=None) -> str
                                                    target (a path), or InputError when it is outside
    is_inside(target, root) -> bool                 the same test, no error
    resolve_uri(uri, base_dir, root, referrer, what) -> str
                                                    a glTF URI (not data:) as a contained path
    allow_outside(paths)                            a context manager: widen the tree by `paths`
    allowed() -> tuple[str, ...]                    the real paths allowed now

The decision is made by name, never by whether the file exists, so an error says nothing about
the files outside (and a missing file outside is refused as an existing one).
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import re

from ..errors import InputError

_ALLOWED: contextvars.ContextVar[tuple[str, ...]] = contextvars.ContextVar("meshtool_allow_outside",
                                                                          default=())
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]*):")


def allowed() -> tuple[str, ...]:
    """The real paths (directories or files) the user allowed outside every asset's tree."""
    return _ALLOWED.get()


@contextlib.contextmanager
def allow_outside(paths):
    """Within the block, references inside any of `paths` (besides the asset's tree) are allowed."""
    token = set_allowed(paths)
    try:
        yield
    finally:
        _ALLOWED.reset(token)


def set_allowed(paths) -> contextvars.Token:
    """allow_outside without a block: the token to reset (the CLI resets it when the command ends)."""
    return _ALLOWED.set(tuple(os.path.realpath(os.fspath(p)) for p in paths))


def asset_root(path) -> str:
    """The real directory tree of the asset at `path` (its directory, as given: a symlinked input
    is contained by the directory it was named in); the current directory for standard input."""
    if path in (None, "-", "<stdin>"):
        return os.path.realpath(os.curdir)
    return os.path.realpath(os.path.dirname(os.fspath(path)) or os.curdir)


def is_inside(target, root) -> bool:
    """True if `target` (after symlinks) is `root` (a real path, or several: a command of several
    inputs) or below it, or below a path allowed()."""
    real = os.path.realpath(os.fspath(target))
    roots = (root,) if isinstance(root, str) else tuple(root)
    return any(_below(real, r) for r in (*roots, *allowed()))


def _describe(root) -> str:
    return root if isinstance(root, str) else " or ".join(root)


def _below(real: str, root: str) -> bool:
    try:
        return os.path.commonpath([real, root]) == root
    except ValueError:   # another drive
        return False


def check_inside(target, root, name: str, referrer: str | None, line: int | None = None) -> str:
    """`target` (the path reference `name` of `referrer` resolves to) when it is inside `root` or
    an allowed path; else InputError `referrer:line: 'name' is outside the asset's directory ...`."""
    if not is_inside(target, root):
        raise InputError(f"{name!r} refers to {os.path.realpath(os.fspath(target))}, outside the asset's "
                         f"directory {_describe(root)} (--allow-outside PATH to allow it)", referrer, line)
    return os.fspath(target)


def resolve_uri(uri: str, base_dir: str, root, referrer: str | None, what: str) -> str:
    """The contained path of a glTF URI that is not a data: URI: percent-decoded, relative to
    base_dir (the glTF's directory); a `file:` URI is its path; any other scheme (`http:`) or a
    network path (`//host/x`) is an InputError, and so is a path outside (check_inside)."""
    from urllib.parse import unquote, urlsplit

    scheme = _SCHEME.match(uri)
    if scheme and scheme.group(1).lower() == "file":
        parts = urlsplit(uri)
        if parts.netloc not in ("", "localhost"):
            raise InputError(f"{what}: uri {uri!r} names another machine ({parts.netloc})", referrer)
        path = unquote(parts.path)
    elif scheme and len(scheme.group(1)) > 1 or uri.startswith("//"):
        raise InputError(f"{what}: uri {uri!r} cannot be read (only files inside the asset's "
                         "directory)", referrer)
    else:
        path = unquote(uri)
    full = os.path.join(base_dir, path)
    if not is_inside(full, root):
        raise InputError(f"{what}: uri {uri!r} refers to {os.path.realpath(full)}, outside the asset's "
                         f"directory {_describe(root)} (--allow-outside PATH to allow it)", referrer)
    return full
