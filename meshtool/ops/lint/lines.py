"""Source lines of a mesh's statements: the one adapter every lint rule asks for a line number.

    line_of(mesh, kind, index, table) -> int | None      1-based line of the index-th `kind`
    LineTable.from_bytes(data)                            the table, scanned from the OBJ's bytes

kind: "position" (v), "texcoord" (vt), "normal" (vn), "face" (f), "line" (l), "point" (p),
"material" (the first `usemtl` naming material_names[index]), "mtllib" (the index-th non-empty
`mtllib` statement).

FALLBACK: the OBJ reader does not record lines yet. Until it does (`parse_obj(..., lines=True)`
giving the mesh a line table), LineTable.from_bytes scans the raw bytes itself, vectorized with
numpy, following the reader's grammar (meshtool/obj/reference.py): physical lines end at '\\n', a
line whose last byte before any '\\r' is '\\' continues on the next, a statement's line is its first
physical line, leading blanks are skipped, the keyword is the first token. When the reader's table
lands, `line_table` below should return it instead of scanning.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

_KEYWORDS = {"position": b"v", "texcoord": b"vt", "normal": b"vn", "face": b"f", "line": b"l",
             "point": b"p"}
_BLANKS = (32, 9, 13, 11, 12)


@dataclass
class LineTable:
    """1-based line numbers of every statement, by kind (int64 arrays), and the named statements."""

    lines: dict[str, np.ndarray] = field(default_factory=dict)
    usemtl: list[tuple[int, str]] = field(default_factory=list)   # (line, name) in file order
    mtllib: list[tuple[int, str]] = field(default_factory=list)   # (line, name), non-empty names

    @classmethod
    def from_reader(cls, source_lines, data) -> LineTable:
        """The reader's table (parse_obj(..., lines=True): mesh.source_lines) for the elements, and
        the usemtl/mtllib statements found in the bytes (few: one regular-expression pass)."""
        table = cls()
        for kind, name in (("position", "positions"), ("texcoord", "texcoords"), ("normal", "normals"),
                            ("face", "faces"), ("line", "lines"), ("point", "points")):
            table.lines[kind] = getattr(source_lines, name)
        if data is None:
            return table
        buf = bytes(data)
        found = []
        for keyword in (b"usemtl", b"mtllib"):  # bytes.find: C speed over a 100 MB file
            at = buf.find(keyword)
            while at >= 0:
                start = buf.rfind(b"\n", 0, at) + 1
                after = buf[at + 6:at + 7]
                if not buf[start:at].strip(b" \t\v\f") and after in (b"", b" ", b"\t", b"\r", b"\n",
                                                                      b"\\", b"#"):
                    found.append((at, keyword))
                at = buf.find(keyword, at + 6)
        found.sort()
        view = np.frombuffer(buf + b"\n", np.uint8)
        line, last = 1, 0
        for at, keyword in found:
            line += buf.count(b"\n", last, at)
            last = at
            name = _statement_name(view, at + 6, len(buf))
            if keyword == b"usemtl":
                table.usemtl.append((line, name))
            elif name:
                table.mtllib.append((line, name))
        return table

    @classmethod
    def from_bytes(cls, data) -> LineTable:
        """FALLBACK scan of the OBJ bytes (see the module docstring)."""
        buf = np.frombuffer(bytes(data) + b"\n" + bytes(16), dtype=np.uint8)
        n = len(buf) - 17  # the file's own bytes, then a newline and padding to read past its end
        ends = np.flatnonzero(buf[:n + 1] == 10)
        starts = np.concatenate([[0], ends[:-1] + 1])
        last = ends - 1
        for _ in range(2):  # CRLF: look past up to two '\r'
            cr = (last >= starts) & (buf[np.maximum(last, 0)] == 13)
            last = np.where(cr, last - 1, last)
        continued = (last >= starts) & (buf[np.maximum(last, 0)] == 92)
        first = np.ones(len(starts), bool)
        first[1:] = ~continued[:-1]
        line_no = np.flatnonzero(first) + 1
        s = starts[first]
        for _ in range(64):  # leading blanks (rare): step over them
            blank = _is_any(buf[s], _BLANKS)
            if not blank.any():
                break
            s = np.where(blank, s + 1, s)
        b0, b1, b2 = buf[s], buf[s + 1], buf[s + 2]
        end1 = _is_any(b1, (*_BLANKS, 10, 92, 35))
        end2 = _is_any(b2, (*_BLANKS, 10, 92, 35))
        table = cls()
        table.lines["position"] = line_no[(b0 == ord("v")) & end1]
        table.lines["texcoord"] = line_no[(b0 == ord("v")) & (b1 == ord("t")) & end2]
        table.lines["normal"] = line_no[(b0 == ord("v")) & (b1 == ord("n")) & end2]
        for kind in ("face", "line", "point"):
            table.lines[kind] = line_no[(b0 == _KEYWORDS[kind][0]) & end1]
        maybe = np.flatnonzero(((b0 == ord("u")) & (b1 == ord("s"))) | ((b0 == ord("m")) & (b1 == ord("t"))))
        for k in maybe:
            start = int(s[k])
            head = bytes(buf[start:start + 7])
            if head[:6] not in (b"usemtl", b"mtllib") or head[6:7] not in (b" ", b"\t", b"\\", b"\r",
                                                                           b"\n", b"#"):
                continue
            name = _statement_name(buf, start + 6, n)
            target = table.usemtl if head[:6] == b"usemtl" else table.mtllib
            if head[:6] == b"usemtl" or name:
                target.append((int(line_no[k]), name))
        return table

    def line(self, mesh, kind: str, index: int) -> int | None:
        if kind == "material":
            names = mesh.material_names
            if not 0 <= index < len(names):
                return None
            return next((line for line, name in self.usemtl if name == names[index]), None)
        if kind == "mtllib":
            return self.mtllib[index][0] if 0 <= index < len(self.mtllib) else None
        lines = self.lines.get(kind)
        if lines is None or len(lines) != _count(mesh, kind) or not 0 <= index < len(lines):
            return None  # the table does not describe this mesh (edited after reading)
        return int(lines[index])


def _is_any(values: np.ndarray, choices) -> np.ndarray:
    """bool: values (uint8) equal to one of the few byte values `choices` (a 256-entry lookup)."""
    lookup = np.zeros(256, bool)
    lookup[list(choices)] = True
    return lookup[values]


def _statement_name(buf: np.ndarray, at: int, n: int) -> str:
    """The name after a keyword: tokens up to a comment, across continuations, joined by spaces."""
    end = at
    while True:
        while end < n and buf[end] != 10:
            end += 1
        if end >= n or not _continues(buf, end):
            break
        end += 1
    raw = bytes(buf[at:end]).replace(b"\\\r\n", b" ").replace(b"\\\n", b" ")
    tokens = []
    for token in raw.split():
        if token.startswith(b"#"):
            break
        tokens.append(token.decode("utf-8", "replace"))
    return " ".join(tokens)


def _continues(buf, newline: int) -> bool:
    k = newline - 1
    while k >= 0 and buf[k] == 13:
        k -= 1
    return k >= 0 and buf[k] == 92


def _count(mesh, kind: str) -> int:
    return {"position": len(mesh.positions), "texcoord": len(mesh.texcoords), "normal": len(mesh.normals),
            "face": mesh.n_faces, "line": mesh.n_lines, "point": mesh.n_points}[kind]


def line_of(mesh, kind: str, index: int | None, table: LineTable | None) -> int | None:
    """1-based line of the index-th element of `kind` (see the module docstring); None when unknown."""
    if table is None or index is None:
        return None
    return table.line(mesh, kind, int(index))
