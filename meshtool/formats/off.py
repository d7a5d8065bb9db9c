"""OFF (Object File Format, ASCII): positions and polygons.

    read(data, source, path=None) -> Mesh   '[ST][C][N][n]OFF' (MeshLab writes NOFF for a mesh with
                                            normals; COFF vertex colours r g b [a], 0-255 or 0-1;
                                            ST texcoords; nOFF a dimension, 3), counts 'V F E', V
                                            vertex lines (x y z [normal] [colour] [s t]), F 'k i0 ..
                                            ik-1' lines (a face colour after the indices is not
                                            read: said in a warning); '#' comments and blank lines
                                            anywhere, before the keyword too; 4OFF (4-D) refused
    write(mesh, binary=False) -> bytes      'OFF', counts, positions (shortest float64 digits), faces
    write_into(mesh, sink)                  the same bytes to a sink (meshtool.formats.blocks)
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError, warn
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
    lines = list(_lines(_text(bytes(data)), source))
    if not lines:
        raise InputError("OFF: the file does not start with 'OFF'", source, 1)
    header, words = _keyword(lines[0][1], source, lines[0][0])
    rest = lines[1:]
    if header.dimension_given:   # nOFF: the dimension comes next
        if not words and rest:
            (_, words), rest = rest[0], rest[1:]
        if not words or words[0] != "3":
            raise InputError(f"OFF: a {words[0] if words else '?'}-dimensional nOFF file (meshtool reads "
                             "3-D vertices only)", source, lines[0][0])
        words = words[1:]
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
    table = _numbers(rest[:nv], source, header.width, float)
    bad = ~np.isfinite(table).all(axis=1)   # coordinates, normals, colours, texcoords
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        what = "coordinate" if not np.isfinite(table[k, :3]).all() else "value"
        raise InputError(f"OFF: vertex {k}: non-finite {what} ({' '.join(rest[k][1])})", source, rest[k][0])
    face_rows = rest[nv:nv + nf]
    counts, corners, face_colours = _faces(face_rows, nv, source)
    start = np.zeros(nf + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    mesh = Mesh.from_polygons(table[:, :3], [])
    mesh.face_start, mesh.corner_position = start, corners
    none = np.full(len(corners), -1, np.int64)
    mesh.corner_texcoord = mesh.corner_normal = none
    # one array for the three (meshtool never changes a Mesh's arrays in place)
    mesh.face_object = mesh.face_group = mesh.face_material = np.full(nf, -1, np.int32)
    mesh.face_smoothing = np.zeros(nf, np.int32)
    _vertex_attributes(mesh, header, table, source)
    if face_colours:
        warn(f"OFF: {face_colours} face colour{'s' if face_colours > 1 else ''} not read (meshtool keeps "
             "vertex colours only)")
    return mesh


class _Header:
    """What an OFF keyword says ([ST][C][N][4][n]OFF, the prefixes in any order: MeshLab writes
    NCOFF): each vertex line holds x y z, then nx ny nz (N), then a colour (C: r g b [a], 0-255
    or 0-1), then s t (ST)."""

    def __init__(self, keyword: str):
        found = [m.group(0) for m in re.finditer(r"ST|C|N|4|n|.", keyword[:-3])]
        self.valid = set(found) <= {"ST", "C", "N", "4", "n"} and len(found) == len(set(found))
        self.texcoords, self.colours, self.normals = "ST" in found, "C" in found, "N" in found
        self.four, self.dimension_given = "4" in found, "n" in found
        self.width = 3 + 3 * self.normals + 3 * self.colours + 2 * self.texcoords


def _keyword(words, source: str, line: int):
    """(_Header, the words after the keyword) of the first line: an OFF keyword, or an InputError."""
    keyword = words[0]
    header = _Header(keyword) if keyword.endswith("OFF") else None
    if header is None or not header.valid:
        raise InputError(f"OFF: the file does not start with 'OFF' (it starts with {keyword[:20]!r})", source,
                         line)
    if header.four:
        raise InputError(f"OFF: {keyword} is a 4-D OFF file (meshtool reads 3-D vertices only)", source, line)
    return header, words[1:]


def _vertex_attributes(mesh, header, table, source) -> None:
    """The normals, colours and texcoords the header says each vertex line holds, single-indexed
    (a corner's attribute is its vertex's), as a PLY's are read."""
    column = 3
    if header.normals:
        mesh.normals = np.ascontiguousarray(table[:, column:column + 3])
        mesh.corner_normal = mesh.corner_position
        column += 3
    if header.colours:
        if table.shape[1] < column + 3:
            raise InputError("OFF: a colour needs r g b", source)
        c = table[:, column:column + 3]
        mesh.colors = np.ascontiguousarray(c / 255.0 if c.max(initial=0) > 1 else c)
        column += 3
        if table.shape[1] > column + (2 if header.texcoords else 0):   # r g b a: the alpha
            column += 1
    if header.texcoords:
        mesh.texcoords = np.ascontiguousarray(table[:, column:column + 2])
        mesh.corner_texcoord = mesh.corner_position


def _text(data: bytes) -> bytes:
    """The bytes without a UTF-8 byte-order mark."""
    return data[3:] if data.startswith(b"\xef\xbb\xbf") else data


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
    """(corner counts, corners, how many faces have a colour after their indices)."""
    counts = np.zeros(len(rows), np.int64)
    corners = []
    coloured = 0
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
        coloured += len(w) > 1 + k
    return counts, np.asarray(corners, np.int64), coloured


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
