"""OBJ free-form geometry as a typed part of the Mesh (mesh.freeform): curves and surfaces with the
attributes, bodies and connections an OBJ file gives them (OBJ 3.0 "free-form geometry").

    Freeform
      parameters       float64 (P, 3)   'vp u [v [w]]' (a missing v is 0, a missing w 1)
      parameter_width  int8    (P,)     how many numbers each 'vp' had (1, 2 or 3)
      elements         list[Element]    curv / curv2 / surf (and the superseded bzp bsp cdc cdp)
                                        in file order
      connections      list[Connection] 'con' statements, each after `after` elements

    Element
      kind             'curv' | 'curv2' | 'surf' | 'bzp' | 'bsp' | 'cdc' | 'cdp'
      attributes       Attributes       the state in effect (cstype rat, deg, bmat, step, ctech,
                                        stech, res)
      range            tuple[float,...] curv (u0, u1), surf (s0, s1, t0, t1), others ()
      control          int64 (K,)       0-based index into positions (curv2: into parameters);
                                        a surface's points row by row, u fastest
      control_texcoord int64 (K,)       surf only: index into texcoords, -1 none
      control_normal   int64 (K,)       surf only: index into normals, -1 none
      parm_u, parm_v   float64 (n,)|None 'parm u|v': global parameters, or a B-spline's knots
      loops            list[Loop]       'trim' / 'hole' / 'scrv' in order
      special          int64 (S,)       'sp': indices into parameters
      object, group, material, smoothing   int  the o/g/usemtl/s state (index into the Mesh's name
                                        tables, -1 none; smoothing 0 off)
      at               int              where it stands among the polygonal elements, in the order
                                        the writer writes them (faces, then lines, then points):
                                        before element `at` (the element count: after them all)
      line             int              the line it was read from (0: not read); not compared
      .is_surface, .has_vt  a surf or old patch; every control point has a vt

    Loop: kind 'trim' | 'hole' | 'scrv', curves: tuple of (u0, u1, curv2) with curv2 the 0-based
    number of a curv2 element (among the curv2 elements only)
    Connection: (surf_1, q0_1, q1_1, curv2_1, surf_2, q0_2, q1_2, curv2_2) with 0-based surf and curv2
    numbers, after: the number of elements before it

The weights of the control points are Mesh.position_w (and column w of parameters for curv2).
Equality (==) compares everything but `line`; a Freeform is not changed in place (ops build a new
one, so Mesh.replace may share it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

CSTYPES = ("bmatrix", "bezier", "bspline", "cardinal", "taylor")
SUPERSEDED = ("bzp", "bsp", "cdc", "cdp")
KINDS = ("curv", "curv2", "surf", *SUPERSEDED)


@dataclass(frozen=True)
class Attributes:
    """The free-form state an element is read under (each None where the file never set it).

        cstype    one of CSTYPES          rational  'cstype rat ...'
        degree    (du,) or (du, dv)       bmat      ((n+1)^2 floats for u, for v) as listed
        step      (su,) or (su, sv)       ctech     ('cparm', res) | ('cspace', len) | ('curv', d, a)
        stech     ('cparma', u, v) | ('cparmb', uv) | ('cspace', len) | ('curv', d, a)
        res       (useg, vseg) for the superseded patches"""

    cstype: str | None = None
    rational: bool = False
    degree: tuple[int, ...] | None = None
    bmat_u: tuple[float, ...] | None = None
    bmat_v: tuple[float, ...] | None = None
    step: tuple[int, ...] | None = None
    ctech: tuple | None = None
    stech: tuple | None = None
    res: tuple[int, int] | None = None


def _i64(values=()) -> np.ndarray:
    return np.asarray(values, dtype=np.int64).reshape(-1)


@dataclass(frozen=True)
class Loop:
    kind: str                                       # 'trim' | 'hole' | 'scrv'
    curves: tuple[tuple[float, float, int], ...]    # (u0, u1, curv2 number)


@dataclass(frozen=True)
class Connection:
    surf_1: int
    q0_1: float
    q1_1: float
    curv2_1: int
    surf_2: int
    q0_2: float
    q1_2: float
    curv2_2: int
    after: int = 0


@dataclass(eq=False)
class Element:
    kind: str
    attributes: Attributes
    control: np.ndarray = field(default_factory=_i64)
    control_texcoord: np.ndarray | None = None
    control_normal: np.ndarray | None = None
    range: tuple[float, ...] = ()
    parm_u: np.ndarray | None = None
    parm_v: np.ndarray | None = None
    loops: tuple[Loop, ...] = ()
    special: np.ndarray = field(default_factory=_i64)
    object: int = -1
    group: int = -1
    material: int = -1
    smoothing: int = 0
    at: int = 0
    line: int = 0

    @property
    def is_surface(self) -> bool:
        return self.kind in ("surf", "bzp", "bsp", "cdp")

    @property
    def has_vt(self) -> bool:
        """Whether every control point has a texture vertex (the texture's own control points;
        else a surface's texture coordinates are its parameters)."""
        return self.control_texcoord is not None and bool((self.control_texcoord >= 0).all())

    def __eq__(self, other) -> bool:
        if not isinstance(other, Element):
            return NotImplemented
        for f in dataclasses.fields(self):
            if f.name == "line":
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if a is None or b is None or a.shape != b.shape or not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None


@dataclass(eq=False)
class Freeform:
    parameters: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    parameter_width: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    elements: list[Element] = field(default_factory=list)
    connections: list[Connection] = field(default_factory=list)

    def __eq__(self, other) -> bool:
        if not isinstance(other, Freeform):
            return NotImplemented
        return (self.parameters.shape == other.parameters.shape
                and np.array_equal(self.parameters, other.parameters)
                and np.array_equal(self.parameter_width, other.parameter_width)
                and self.elements == other.elements and self.connections == other.connections)

    __hash__ = None

    def copy(self) -> Freeform:
        return Freeform(self.parameters.copy(), self.parameter_width.copy(),
                        [dataclasses.replace(e) for e in self.elements], list(self.connections))

    def remapped(self, position=None, texcoord=None, normal=None) -> Freeform:
        """A copy with control indices sent through the mappings (int64 arrays old -> new; None:
        unchanged; a texcoord/normal -1 stays -1)."""
        def through(mapping, index):
            if mapping is None or index is None:
                return index
            return np.where(index >= 0, mapping[np.maximum(index, 0)], -1).astype(np.int64)

        elements = []
        for e in self.elements:
            changes = {"control_texcoord": through(texcoord, e.control_texcoord),
                       "control_normal": through(normal, e.control_normal)}
            if e.kind != "curv2" and position is not None:
                changes["control"] = position[e.control].astype(np.int64)
            elements.append(dataclasses.replace(e, **changes))
        return Freeform(self.parameters, self.parameter_width, elements, list(self.connections))

    def control_references(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """int64 (R,) x 3: the (position, texcoord, normal) of every control point of the curv,
        surf and superseded elements, element by element (control_positions' order); -1 where a
        control point has no texcoord / normal."""
        parts = [(e.control, *(np.full(len(e.control), -1, np.int64) if x is None else x
                               for x in (e.control_texcoord, e.control_normal)))
                 for e in self.elements if e.kind != "curv2"]
        if not parts:
            return _i64(), _i64(), _i64()
        return tuple(np.concatenate(column) for column in zip(*parts, strict=True))

    def with_references(self, position, texcoord, normal) -> Freeform:
        """A copy whose control points are (position, texcoord, normal) (R,) each, in
        control_references' order (a surface's texcoord / normal where it had one, -1 elsewhere;
        the other elements take position alone)."""
        elements, at = [], 0
        for e in self.elements:
            if e.kind == "curv2":
                elements.append(dataclasses.replace(e))
                continue
            k = slice(at, at + len(e.control))
            at += len(e.control)
            changes = {"control": np.asarray(position[k], np.int64)}
            for name, new in (("control_texcoord", texcoord), ("control_normal", normal)):
                if getattr(e, name) is not None:
                    changes[name] = np.where(getattr(e, name) >= 0, new[k], -1).astype(np.int64)
            elements.append(dataclasses.replace(e, **changes))
        return Freeform(self.parameters, self.parameter_width, elements, list(self.connections))

    def anchored(self, counts) -> Freeform:
        """A copy for a mesh whose polygonal element k (faces, lines, points in writing order)
        became counts[k] elements (a face cut into triangles: their number; a dropped one: 0), so
        each element still stands where it stood among them (Element.at)."""
        counts = np.asarray(counts, np.int64)
        before = np.concatenate([[0], np.cumsum(counts)])
        elements = [dataclasses.replace(e, at=int(before[min(e.at, len(counts))])
                                        + max(e.at - len(counts), 0)) for e in self.elements]
        return Freeform(self.parameters, self.parameter_width, elements, list(self.connections))

    def used(self, what: str, n: int) -> np.ndarray:
        """bool (n,): the texcoords ('texcoord') or normals ('normal') a surface's controls use."""
        out = np.zeros(n, dtype=bool)
        for e in self.elements:
            index = getattr(e, "control_" + what)
            if index is not None:
                out[index[index >= 0]] = True
        return out

    def of_kind(self, *kinds: str) -> list[Element]:
        return [e for e in self.elements if e.kind in kinds]

    def control_positions(self) -> np.ndarray:
        """int64 the position indices every curv/surf/superseded element uses (with repeats)."""
        parts = [e.control for e in self.elements if e.kind != "curv2"]
        return np.concatenate(parts) if parts else _i64()

    def validate(self, n_positions: int, n_texcoords: int, n_normals: int,
                 tables: dict[str, int]) -> None:
        """Raise ValueError naming the first index out of range."""
        if self.parameters.dtype != np.float64 or self.parameters.ndim != 2 \
                or self.parameters.shape[1] != 3:
            raise ValueError("freeform.parameters must be float64 (P, 3)")
        if len(self.parameter_width) != len(self.parameters):
            raise ValueError("freeform.parameter_width must have one entry per parameter vertex")
        n_curv2 = sum(e.kind == "curv2" for e in self.elements)
        n_surf = sum(e.kind == "surf" for e in self.elements)
        for k, e in enumerate(self.elements):
            if e.kind not in KINDS:
                raise ValueError(f"freeform element {k}: unknown kind {e.kind!r}")
            limit = len(self.parameters) if e.kind == "curv2" else n_positions
            checks = [("control", e.control, limit, 0), ("special", e.special,
                                                           len(self.parameters), 0)]
            if e.control_texcoord is not None:
                checks.append(("control_texcoord", e.control_texcoord, n_texcoords, -1))
            if e.control_normal is not None:
                checks.append(("control_normal", e.control_normal, n_normals, -1))
            for name, arr, n, lo in checks:
                if arr.dtype != np.int64 or (len(arr) and (arr.min() < lo or arr.max() >= n)):
                    raise ValueError(f"freeform element {k}: {name} out of range ({n})")
            for loop in e.loops:
                if any(not 0 <= c < n_curv2 for _, _, c in loop.curves):
                    raise ValueError(f"freeform element {k}: {loop.kind} names a missing curv2")
            for what, n in tables.items():
                if not -1 <= getattr(e, what) < n:
                    raise ValueError(f"freeform element {k}: {what} out of range ({n} names)")
        for c in self.connections:
            if not (0 <= c.surf_1 < n_surf and 0 <= c.surf_2 < n_surf
                    and 0 <= c.curv2_1 < n_curv2 and 0 <= c.curv2_2 < n_curv2):
                raise ValueError("freeform connection names a missing surf or curv2")

    def summary(self) -> dict[str, int]:
        """Counts by 'kind type degree', e.g. {'surf bezier 3x3': 32, 'curv rat bspline 2': 1}."""
        out: dict[str, int] = {}
        for e in self.elements:
            a = e.attributes
            kind = {"bzp": "bezier", "bsp": "bspline", "cdc": "cardinal", "cdp": "cardinal"}
            if e.kind in kind:
                key = f"{e.kind} {kind[e.kind]} 3" + ("x3" if e.is_surface else "")
            else:
                degree = (3, 3) if a.cstype == "cardinal" else (a.degree or ())
                deg = "x".join(str(d) for d in degree[: 2 if e.is_surface else 1])
                key = f"{e.kind} {'rat ' if a.rational else ''}{a.cstype} {deg}"
            out[key] = out.get(key, 0) + 1
        return dict(sorted(out.items()))
