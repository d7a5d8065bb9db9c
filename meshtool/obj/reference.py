"""A slow, plain pure-Python OBJ reader and writer: the executable specification of the format.

The native reader (meshtool.obj.reader) and writer must agree with these on every input; the tests
compare them on generated files. Nobody should use these for real work: they run at a few MB/s.

    parse_obj_reference(data: bytes, source) -> Mesh      raises InputError(source, line)
    format_obj_reference(mesh) -> bytes                   shortest round-trip floats (repr)
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from ..errors import InputError, warn
from ..mesh import Mesh

_NAME_STATEMENTS = {"o": "object", "g": "group", "usemtl": "material"}


def _logical_lines(data: bytes, source):
    """(line_number, text) pairs with '\\' continuations joined; line_number is the first line's."""
    if b"\0" in data:
        line = data[: data.index(b"\0")].count(b"\n") + 1
        raise InputError("file contains a NUL byte: not a text file", source, line)
    lines = data.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    i = 0
    while i < len(lines):
        start = i
        text = lines[i].rstrip(b"\r")
        while text.endswith(b"\\"):
            i += 1
            if i >= len(lines):
                raise InputError("line continuation '\\' at the end of the file", source, start + 1)
            text = text[:-1] + b" " + lines[i].rstrip(b"\r")
        yield start + 1, text
        i += 1


def _float(token: bytes, source, line, what):
    try:
        text = token.decode("ascii")
    except UnicodeDecodeError:
        raise InputError(f"{what}: number expected, found {token!r}", source, line) from None
    lowered = text.lower()
    if any(s in lowered for s in ("nan", "inf", "#")):
        raise InputError(f"{what}: non-finite coordinate '{text}'", source, line)
    if not _is_decimal(text):
        raise InputError(f"{what}: number expected, found '{text}'", source, line)
    value = float(text)
    if not math.isfinite(value):
        raise InputError(f"{what}: non-finite coordinate '{text}'", source, line)
    return value


def _is_decimal(text: str) -> bool:
    """[+-]digits[.digits][(e|E)[+-]digits] with at least one mantissa digit."""
    i, n = 0, len(text)
    if i < n and text[i] in "+-":
        i += 1
    digits = 0
    while i < n and text[i].isdigit():
        i, digits = i + 1, digits + 1
    if i < n and text[i] == ".":
        i += 1
        while i < n and text[i].isdigit():
            i, digits = i + 1, digits + 1
    if digits == 0:
        return False
    if i < n and text[i] in "eE":
        i += 1
        if i < n and text[i] in "+-":
            i += 1
        exp_digits = 0
        while i < n and text[i].isdigit():
            i, exp_digits = i + 1, exp_digits + 1
        if exp_digits == 0:
            return False
    return i == n


def _index(token: bytes, count: int, total: int, what: str, source, line) -> int:
    """Resolve a 1-based or negative (relative) OBJ index to 0-based."""
    text = token.decode("ascii", "replace")
    if not (text.lstrip("-").isdigit() and text.count("-") <= 1 and not text.startswith("+")):
        raise InputError(f"index expected, found '{text}'", source, line)
    value = int(text)
    if value == 0:
        raise InputError(f"{what} index 0 is not valid (OBJ indices start at 1)", source, line)
    if value < 0:
        resolved = count + value
        if resolved < 0:
            raise InputError(f"relative {what} index {value} points before the first {what} "
                             f"({count} defined so far)", source, line)
        return resolved
    if value > total:
        raise InputError(f"{what} index {value} out of range (file has {total} {what}s)", source, line)
    return value - 1


def parse_obj_reference(data: bytes, source: str | None = None) -> Mesh:
    lines = list(_logical_lines(data, source))
    totals = Counter()
    for _, text in lines:
        parts = text.split()
        if parts:
            totals[parts[0]] += 1
    n_total = {"position": totals[b"v"], "texcoord": totals[b"vt"], "normal": totals[b"vn"]}

    pos, pos_w, colors, tex, nrm = [], [], [], [], []
    has_w = has_color = False
    tex_width = 0
    elements = {"f": ([], [], [], []), "l": ([], [], [], []), "p": ([], [], [], [])}
    state = {"object": -1, "group": -1, "material": -1, "smoothing": 0}
    tables = {"object": {}, "group": {}, "material": {}}
    mtllibs: list[str] = []
    unknown = Counter()

    for line, text in lines:
        parts = text.split()
        if not parts or parts[0].startswith(b"#"):
            continue
        key, args = parts[0], parts[1:]
        if key == b"v":
            if len(args) not in (3, 4, 6):
                raise InputError(f"'v' needs 3 coordinates (optionally w, or r g b), has {len(args)} "
                                 "numbers", source, line)
            vals = [_float(a, source, line, "v") for a in args]
            pos.append(vals[:3])
            if len(vals) == 4:
                has_w = True
                pos_w.append(vals[3])
                colors.append(None)
            elif len(vals) == 6:
                has_color = True
                pos_w.append(1.0)
                colors.append(vals[3:6])
            else:
                pos_w.append(1.0)
                colors.append(None)
        elif key == b"vt":
            if not 1 <= len(args) <= 3:
                raise InputError(f"'vt' needs 1 to 3 numbers, has {len(args)}", source, line)
            vals = [_float(a, source, line, "vt") for a in args]
            tex_width = max(tex_width, len(vals))
            tex.append(vals)
        elif key == b"vn":
            if len(args) != 3:
                raise InputError(f"'vn' needs 3 numbers, has {len(args)}", source, line)
            nrm.append([_float(a, source, line, "vn") for a in args])
        elif key in (b"f", b"l", b"p"):
            kind = key.decode()
            minimum = {"f": 3, "l": 2, "p": 1}[kind]
            if len(args) < minimum:
                raise InputError(f"'{kind}' needs at least {minimum} corners, has {len(args)}", source, line)
            corners_p, corners_t, corners_n = [], [], []
            for a in args:
                fields = a.split(b"/")
                if len(fields) > 3 or (kind != "f" and len(fields) > 2) or fields[0] == b"":
                    raise InputError(f"bad corner '{a.decode('ascii', 'replace')}'", source, line)
                corners_p.append(_index(fields[0], len(pos), n_total["position"], "position", source, line))
                t = -1
                if len(fields) > 1 and fields[1] != b"":
                    t = _index(fields[1], len(tex), n_total["texcoord"], "texcoord", source, line)
                n = -1
                if len(fields) > 2:
                    if fields[2] == b"":
                        raise InputError(f"bad corner '{a.decode('ascii', 'replace')}'", source, line)
                    n = _index(fields[2], len(nrm), n_total["normal"], "normal", source, line)
                corners_t.append(t)
                corners_n.append(n)
            el = elements[kind]
            el[0].append(corners_p)
            el[1].append(corners_t)
            el[2].append(corners_n)
            el[3].append((state["object"], state["group"], state["material"], state["smoothing"]))
        elif key.decode("latin-1") in _NAME_STATEMENTS:
            what = _NAME_STATEMENTS[key.decode()]
            name = _decode_name(text[len(key):].strip(), source, line)
            if name == "":
                state[what] = -1
            else:
                state[what] = tables[what].setdefault(name, len(tables[what]))
        elif key == b"s":
            if len(args) != 1:
                raise InputError("'s' needs one value (a number, 'off' or 'on')", source, line)
            value = args[0].lower()
            if value == b"off":
                state["smoothing"] = 0
            elif value == b"on":
                state["smoothing"] = 1
            elif value.isdigit():
                state["smoothing"] = int(value)
            else:
                raise InputError(f"'s' needs a number, 'off' or 'on', found '{value.decode()}'",
                                 source, line)
        elif key == b"mtllib":
            name = _decode_name(text[len(key):].strip(), source, line)
            if name:
                mtllibs.append(name)
        else:
            unknown[key.decode("utf-8", "replace")] += 1
    if unknown:
        listing = ", ".join(f"{k} x{v}" for k, v in sorted(unknown.items()))
        warn(f"{source or '<input>'}: ignored statements it does not model: {listing}")

    def csr(lists):
        start = np.zeros(len(lists) + 1, dtype=np.int64)
        np.cumsum([len(x) for x in lists], out=start[1:])
        flat = [i for x in lists for i in x]
        return start, np.array(flat, dtype=np.int64)

    def attrs(rows, k):
        return np.array([r[k] for r in rows], dtype=np.int32).reshape(-1)

    fp, ft, fn, fa = elements["f"]
    lp, lt, _, la = elements["l"]
    pp, _, _, pa = elements["p"]
    face_start, cp = csr(fp)
    line_start, lpos = csr(lp)
    point_start, ppos = csr(pp)
    width = max(tex_width, 2) if tex else 2
    tex_arr = np.zeros((len(tex), width))
    for i, t in enumerate(tex):
        tex_arr[i, : len(t)] = t
    mesh = Mesh(
        positions=np.array(pos, dtype=np.float64).reshape(-1, 3),
        texcoords=tex_arr,
        normals=np.array(nrm, dtype=np.float64).reshape(-1, 3),
        face_start=face_start, corner_position=cp, corner_texcoord=csr(ft)[1], corner_normal=csr(fn)[1],
        face_object=attrs(fa, 0), face_group=attrs(fa, 1), face_material=attrs(fa, 2),
        face_smoothing=attrs(fa, 3),
        line_start=line_start, line_position=lpos, line_texcoord=csr(lt)[1],
        line_object=attrs(la, 0), line_group=attrs(la, 1), line_material=attrs(la, 2),
        point_start=point_start, point_position=ppos,
        point_object=attrs(pa, 0), point_group=attrs(pa, 1), point_material=attrs(pa, 2),
        position_w=np.array(pos_w, dtype=np.float64) if has_w else None,
        colors=(np.array([c if c is not None else [1.0, 1.0, 1.0] for c in colors], dtype=np.float64)
                if has_color else None),
        object_names=list(tables["object"]), group_names=list(tables["group"]),
        material_names=list(tables["material"]), mtllibs=mtllibs,
    )
    return mesh


def _decode_name(raw: bytes, source, line) -> str:
    try:
        return " ".join(raw.decode("utf-8").split())
    except UnicodeDecodeError:
        raise InputError("name is not valid UTF-8 text", source, line) from None


def _num(x: float) -> str:
    r = repr(float(x))
    if r.endswith(".0"):
        r = r[:-2]
    if r == "-0":
        return "-0"
    return r


def format_obj_reference(mesh: Mesh) -> bytes:
    out: list[str] = []
    for lib in mesh.mtllibs:
        out.append(f"mtllib {lib}")
    w = mesh.position_w
    c = mesh.colors
    for i, p in enumerate(mesh.positions):
        parts = [_num(v) for v in p]
        if c is not None:
            parts += [_num(v) for v in c[i]]
        elif w is not None:
            parts.append(_num(w[i]))
        out.append("v " + " ".join(parts))
    for t in mesh.texcoords:
        out.append("vt " + " ".join(_num(v) for v in t))
    for n in mesh.normals:
        out.append("vn " + " ".join(_num(v) for v in n))

    names = {"object": mesh.object_names, "group": mesh.group_names, "material": mesh.material_names}
    keyword = {"object": "o", "group": "g", "material": "usemtl"}
    state = {"object": -1, "group": -1, "material": -1, "smoothing": 0}

    def switch(obj, grp, mat, smooth):
        for what, value in (("object", obj), ("group", grp), ("material", mat)):
            if value != state[what]:
                out.append(keyword[what] + ("" if value < 0 else " " + names[what][value]))
                state[what] = value
        if smooth is not None and smooth != state["smoothing"]:
            out.append("s " + ("off" if smooth == 0 else str(smooth)))
            state["smoothing"] = smooth

    for f in range(mesh.n_faces):
        switch(mesh.face_object[f], mesh.face_group[f], mesh.face_material[f], mesh.face_smoothing[f])
        s, e = mesh.face_start[f], mesh.face_start[f + 1]
        out.append("f " + " ".join(_corner(mesh.corner_position[k], mesh.corner_texcoord[k],
                                           mesh.corner_normal[k]) for k in range(s, e)))
    for i in range(mesh.n_lines):
        switch(mesh.line_object[i], mesh.line_group[i], mesh.line_material[i], None)
        s, e = mesh.line_start[i], mesh.line_start[i + 1]
        out.append("l " + " ".join(_corner(mesh.line_position[k], mesh.line_texcoord[k], -1)
                                   for k in range(s, e)))
    for i in range(mesh.n_points):
        switch(mesh.point_object[i], mesh.point_group[i], mesh.point_material[i], None)
        s, e = mesh.point_start[i], mesh.point_start[i + 1]
        out.append("p " + " ".join(str(mesh.point_position[k] + 1) for k in range(s, e)))
    return ("\n".join(out) + "\n").encode("utf-8") if out else b""


def _corner(p, t, n) -> str:
    if n >= 0:
        return f"{p + 1}/{'' if t < 0 else t + 1}/{n + 1}"
    if t >= 0:
        return f"{p + 1}/{t + 1}"
    return f"{p + 1}"
