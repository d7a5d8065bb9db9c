"""OFF (Object File Format, ASCII): positions and polygons.

    read(data, source, path=None) -> Mesh   'OFF' (or 'COFF': vertex colours r g b [a], 0-255 or
                                            0-1), counts 'V F E', V vertex lines, F 'k i0 .. ik-1'
                                            lines (a face colour after the indices is ignored);
                                            '#' comments and blank lines anywhere
    write(mesh, binary=False) -> bytes      'OFF', counts, positions (shortest float64 digits), faces
    write_into(mesh, sink)                  the same bytes to a sink (meshtool.formats.blocks)
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..mesh import Mesh
from .ply import face_lines
from .rows import number_strings


def _lines(data: bytes, source: str):
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError("OFF: bytes that are not ASCII text", source, line) from None
    for lineno, raw in enumerate(text.split("\n"), start=1):
        words = raw.split("#", 1)[0].split()
        if words:
            yield lineno, words


def read(data: bytes, source: str, path: str | None = None) -> Mesh:
    lines = list(_lines(bytes(data), source))
    if not lines or lines[0][1][0] not in ("OFF", "COFF"):
        raise InputError("OFF: the file does not start with 'OFF'", source, lines[0][0] if lines else 1)
    words = lines[0][1][1:]
    rest = lines[1:]
    if not words:
        if not rest:
            raise InputError("OFF: no 'V F E' counts line", source)
        (count_line, words), rest = rest[0], rest[1:]
    else:
        count_line = lines[0][0]
    try:
        nv, nf = int(words[0]), int(words[1])
    except (ValueError, IndexError):
        raise InputError("OFF: the counts line is not 'V F E'", source, count_line) from None
    if nv < 0 or nf < 0 or nv + nf > len(rest):
        raise InputError(f"OFF: {nv} vertices and {nf} faces but the file has {len(rest)} lines after the "
                         "counts", source, count_line)
    positions = _numbers(rest[:nv], source, 3, float)
    bad = ~np.isfinite(positions).all(axis=1)   # coordinates (and a COFF's colour)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"OFF: vertex {k}: non-finite coordinate ({' '.join(rest[k][1])})", source,
                         rest[k][0])
    face_rows = rest[nv:nv + nf]
    counts, corners = _faces(face_rows, nv, source)
    start = np.zeros(nf + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    mesh = Mesh.from_polygons(positions[:, :3], [])
    mesh.face_start, mesh.corner_position = start, corners
    mesh.corner_texcoord = mesh.corner_normal = np.full(len(corners), -1, np.int64)
    # one array for the three (meshtool never changes a Mesh's arrays in place)
    mesh.face_object = mesh.face_group = mesh.face_material = np.full(nf, -1, np.int32)
    mesh.face_smoothing = np.zeros(nf, np.int32)
    if lines[0][1][0] == "COFF" and positions.shape[1] >= 6:
        c = positions[:, 3:6]
        mesh.colors = c / 255.0 if c.max(initial=0) > 1 else c
    return mesh


def _numbers(rows, source: str, width: int, kind) -> np.ndarray:
    if not rows:   # 'OFF 0 0 0': an empty mesh, as meshtool writes one
        return np.zeros((0, width))
    lengths = {len(w) for _, w in rows}
    if len(lengths) > 1 or (rows and min(lengths) < width):
        bad = next(r for r in rows if len(r[1]) < width or len(r[1]) != len(rows[0][1]))
        raise InputError(f"OFF: a vertex line of {len(bad[1])} numbers", source, bad[0])
    try:
        return np.array([w for _, w in rows], dtype=np.float64).reshape(len(rows), -1)
    except ValueError:
        for lineno, w in rows:
            try:
                [float(x) for x in w]
            except ValueError:
                raise InputError("OFF: a vertex coordinate is not a number", source, lineno) from None
        raise


def _faces(rows, nv: int, source: str):
    counts = np.zeros(len(rows), np.int64)
    corners = []
    for i, (lineno, w) in enumerate(rows):
        try:
            k = int(w[0])
            idx = [int(x) for x in w[1:1 + k]]
        except ValueError:
            raise InputError("OFF: a face index is not an integer", source, lineno) from None
        if k < 3 or len(idx) != k:
            raise InputError(f"OFF: a face of {k} corners with {len(idx)} indices (needs >= 3)", source,
                             lineno)
        if min(idx) < 0 or max(idx) >= nv:
            bad = max(idx) if max(idx) >= nv else min(idx)
            raise InputError(f"OFF: vertex index {bad} out of range (file has {nv} vertices)", source, lineno)
        counts[i] = k
        corners.extend(idx)
    return counts, np.asarray(corners, np.int64)


def write(mesh, binary: bool = False) -> bytes:
    table = number_strings(mesh.positions)
    vertices = "".join(line + "\n" for line in map(" ".join, table.tolist()))
    head = f"OFF\n{len(mesh.positions)} {mesh.n_faces} 0\n"
    return (head + vertices + face_lines(mesh.face_start, mesh.corner_position)).encode("ascii")


def write_into(mesh, sink, binary: bool = False) -> None:
    """write()'s bytes to `sink` (meshtool.formats.blocks)."""
    sink.write(write(mesh, binary))


def _register():
    from .registry import Format, register_format

    register_format(Format("off", family="off", extensions=(".off",), module=__name__,
                           description="Object File Format (ASCII)", layout="multi",
                           keeps=frozenset({"polygons"}),
                           numbers="float64, the shortest digits"))


_register()
