"""The OBJ writer: Python plans the name/state lines, the native formatter writes the text.

    format_obj(mesh, precision=None, write=None) -> bytes (or, given write, the byte count)
    write_obj(mesh, target, precision=None)      target: a path (written atomically) or a binary file
    write_bytes_atomic(data, path)               temporary file beside `path`, then rename

Lossless: parse_obj(format_obj(m)) equals m (Mesh.differences empty) for every valid mesh whose
names are plain (no leading/trailing/double blanks, no control characters, no token starting with
'#'): the same arrays, every float64 bit-identical (the shortest digits that read back as the same
float64: `1`, `0.1`, `1e-7`; Grisu2, then shortened where it was not minimal), the same
name tables in the same order (a mesh whose tables are not in order of first use gets the names
listed once at the top so that reading them back interns them in order). `precision=N` writes at
most N digits after the decimal point instead (trailing zeros dropped), which is lossy by design.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from ..errors import warn
from ..mesh import Mesh

_KEYWORD = {"object": b"o", "group": b"g", "material": b"usemtl"}


def format_obj(mesh: Mesh, precision: int | None = None, write=None) -> bytes | int:
    """The OBJ text of `mesh`; precision None = shortest round-trip digits, else 0..17 decimals.

    write None: returns the text (bytes). write a callable (e.g. a binary file's write): it gets the
    same text as consecutive bytes chunks of at most 1 MiB (a longer row whole), so the text is never
    held whole; returns the number of bytes written."""
    from ..core.native import load

    _native = load("meshtool.obj._native")

    if precision is not None and not 0 <= int(precision) <= 17:
        raise ValueError(f"precision must be between 0 and 17, is {precision}")
    mesh.validate()
    header = []
    for lib in mesh.mtllibs:
        text = _name_bytes(lib, "mtllib")
        if text:
            header.append(b"mtllib " + text + b"\n")
    vertex_mode, w, colors = _vertex_mode(mesh)

    change_lines: list[tuple[np.ndarray, list[bytes], np.ndarray]] = []
    for what in ("object", "group", "material"):
        names = getattr(mesh, f"{what}_names")
        seq = np.concatenate([getattr(mesh, f"face_{what}"), getattr(mesh, f"line_{what}"),
                              getattr(mesh, f"point_{what}")])
        texts = [_KEYWORD[what] + b" " + _name_bytes(n, what) + b"\n" for n in names]
        initial = -1
        if not _in_order_of_first_use(seq, len(names)):
            # list every name once, in table order, so the reader interns them in that order
            header.extend(texts)
            initial = len(names) - 1
        at = _changes(seq, initial)
        change_lines.append((at, texts + [_KEYWORD[what] + b"\n"], seq[at]))
    smoothing = mesh.face_smoothing
    at = _changes(smoothing, 0)
    values = smoothing[at]
    unique = np.unique(values)
    texts = {int(v): (b"s off\n" if v == 0 else b"s %d\n" % v) for v in unique.tolist()}
    change_lines.append((at, None, values))

    change_at, chunks, offsets = _change_table(change_lines, texts)
    c = np.ascontiguousarray  # the formatter takes C-contiguous arrays (ops may hand it views)
    return _native.format_mesh(
        b"".join(header), c(mesh.positions), vertex_mode, w, colors,
        c(mesh.texcoords), c(mesh.normals),
        c(mesh.face_start), c(mesh.corner_position), c(mesh.corner_texcoord), c(mesh.corner_normal),
        c(mesh.line_start), c(mesh.line_position), c(mesh.line_texcoord),
        c(mesh.point_start), c(mesh.point_position),
        change_at, chunks, offsets, -1 if precision is None else int(precision), write)


def write_obj(mesh: Mesh, target, precision: int | None = None) -> None:
    """Write `mesh` to a path (atomically: nothing half-written on failure) or a binary file."""
    data = format_obj(mesh, precision)
    if isinstance(target, (str, os.PathLike)):
        write_bytes_atomic(data, os.fspath(target))
    else:
        target.write(data)


def write_bytes_atomic(data, path: str) -> None:
    """Write `data` to a temporary file beside `path`, then rename it into place.

    The file keeps the mode of the file it replaces (new files: 0666 minus the umask); on any
    failure the temporary file is removed and `path` is untouched."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".meshtool-", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        try:
            mode = os.stat(path).st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


# ---------------------------------------------------------------------------------- planning
def _name_bytes(name: str, what: str) -> bytes:
    """A name as the reader will read it back (blank runs collapsed); warns when that changes it."""
    tokens = "".join(ch if ch.isprintable() or ch.isspace() else " " for ch in name).split()
    text = " ".join(tokens)
    if text != name or any(t.startswith("#") for t in tokens):
        warn(f"{what} name {name!r} cannot be written exactly; written as {text!r}")
    return text.encode("utf-8")


def _in_order_of_first_use(seq: np.ndarray, n_names: int) -> bool:
    """True when the names used by `seq` (-1 = none), in order of first use, are 0..n_names-1."""
    used = seq[seq >= 0]
    values, first = np.unique(used, return_index=True)
    order = values[np.argsort(first, kind="stable")]
    return len(order) == n_names and bool((order == np.arange(n_names)).all())


def _changes(seq: np.ndarray, initial: int) -> np.ndarray:
    """int64 indices i where seq[i] differs from the state before it (initial at the start)."""
    if len(seq) == 0:
        return np.zeros(0, dtype=np.int64)
    before = np.empty_like(seq)
    before[0] = initial
    before[1:] = seq[:-1]
    return np.flatnonzero(seq != before).astype(np.int64)


def _change_table(change_lines, smoothing_texts):
    """Merge the o/g/usemtl/s changes into (element numbers, one bytes blob, offsets)."""
    at_all = np.unique(np.concatenate([c[0] for c in change_lines]))
    if len(at_all) == 0:
        return np.zeros(0, np.int64), b"", np.zeros(1, np.int64)
    pieces: list[list[bytes]] = [[] for _ in range(len(at_all))]
    for at, texts, values in change_lines:
        slots = np.searchsorted(at_all, at).tolist()
        if texts is None:
            for slot, v in zip(slots, values.tolist(), strict=True):
                pieces[slot].append(smoothing_texts[v])
        else:
            for slot, v in zip(slots, values.tolist(), strict=True):
                pieces[slot].append(texts[v])
    chunks = [b"".join(p) for p in pieces]
    offsets = np.zeros(len(chunks) + 1, dtype=np.int64)
    np.cumsum([len(c) for c in chunks], out=offsets[1:])
    return at_all.astype(np.int64), b"".join(chunks), offsets


def _vertex_mode(mesh: Mesh):
    """(mode uint8 (V,) or None, w, colors): 0 'v x y z', 1 'v x y z w', 2 'v x y z r g b'.

    With both w and colors, a vertex gets the one that is not the default (1); at least one vertex
    of each kind is written so that both arrays come back."""
    w, colors, n = mesh.position_w, mesh.colors, len(mesh.positions)
    if w is None and colors is None:
        return None, None, None
    if colors is None:
        return np.ones(n, np.uint8), np.ascontiguousarray(w), None
    colors = np.ascontiguousarray(colors)
    if w is None:
        return np.full(n, 2, np.uint8), None, colors
    w = np.ascontiguousarray(w)
    need_w = w != 1.0
    need_color = (colors != 1.0).any(axis=1)
    if (need_w & need_color).any():
        bad = int(np.argmax(need_w & need_color))
        warn(f"vertex {bad + 1} has both a w and a colour; OBJ can hold one: its w is not written")
    mode = np.where(need_w & ~need_color, 1, 2).astype(np.uint8)
    if n and not (mode == 1).any():
        free = np.flatnonzero(~need_color)
        if len(free):
            mode[free[0]] = 1
    if n and not (mode == 2).any():
        free = np.flatnonzero(~need_w)
        if len(free):
            mode[free[0]] = 2
    return mode, w, colors
