"""The evaluable form of one free-form element of mesh.freeform: its directions (basis.Direction),
homogeneous control points, parameter range and texture control points.

    curve_of(mesh, element) -> Curve       curv (3D) and curv2 (in a surface's parameter space)
    surface_of(mesh, element) -> Surface   surf, and the superseded bzp / bsp / cdp patches
    curve_of also takes the superseded cdc (a Cardinal curve)

    Curve    direction, control_h (K, k+1) homogeneous, lo, hi
    Surface  du, dv, control_h (Kv, Ku, 4), texture (Kv, Ku, 2) | None, range (s0, s1, t0, t1),
             clamped (bool per side: bottom v=t0, right u=s1, top v=t1, left u=s0: the side is
             the curve of its boundary row of control points)

Non-rational forms weigh every control point 1 (a 'v' line's w then says nothing); rational ones
take Mesh.position_w (vp's third number for curv2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...freeform import Attributes
from .basis import CARDINAL, Direction, direction_of

# the superseded 2.11 patches as 3.0 surfaces: (cstype, parm, range); their 16 control points are
# listed top row first (the OBJ 3.0 specification's comparison of the two syntaxes)
_UNIFORM = np.arange(8.0)
_SUPERSEDED = {"bzp": ("bezier", np.array([0.0, 1.0]), (0.0, 1.0)),
               "bsp": ("bspline", _UNIFORM, (3.0, 4.0)),
               "cdp": ("cardinal", np.array([0.0, 1.0]), (0.0, 1.0))}


@dataclass
class Curve:
    direction: Direction
    control_h: np.ndarray
    lo: float
    hi: float


@dataclass
class Surface:
    du: Direction
    dv: Direction
    control_h: np.ndarray
    texture: np.ndarray | None
    range: tuple[float, float, float, float]
    clamped: tuple[bool, bool, bool, bool]


def _weights(mesh, e, rational: bool, w=None) -> np.ndarray:
    if w is None:
        w = mesh.position_w[e.control] if rational and mesh.position_w is not None else None
    if w is None or not rational:
        return np.ones(len(e.control))
    if not (w > 0).all():
        where = f" (line {e.line})" if e.line else ""
        raise InputError(f"'{e.kind}'{where}: a rational form needs positive weights, control "
                         f"point {int(np.argmax(~(w > 0))) + 1} has {float(w[~(w > 0)][0])!r}")
    return w


def _homogeneous(points: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.column_stack([points * w[:, None], w])


def curve_of(mesh, e) -> Curve:
    if e.kind == "cdc":
        n = len(e.control)
        d = Direction("matrix", 3, np.arange(n - 2.0), n, CARDINAL, 1)
        return Curve(d, _homogeneous(mesh.positions[e.control], np.ones(n)), 0.0, n - 3.0)
    a = e.attributes
    n = len(e.control)
    d = direction_of(a, 0, e.parm_u, n)
    if e.kind == "curv2":
        ff = mesh.freeform
        pts = ff.parameters[e.control]
        w = _weights(mesh, e, a.rational, pts[:, 2])
        return Curve(d, _homogeneous(pts[:, :2], w), *d.domain)
    w = _weights(mesh, e, a.rational)
    return Curve(d, _homogeneous(mesh.positions[e.control], w), *sorted(e.range))


def _counts(a: Attributes, e) -> tuple[int, int]:
    from ...obj.freeform_checks import controls_for, step_of
    degree = (3, 3) if a.cstype == "cardinal" else a.degree
    return tuple(controls_for(a.cstype, degree[d], step_of(a, d), len(parm))
                 for d, parm in enumerate((e.parm_u, e.parm_v)))


def _clamped(d: Direction, lo: float, hi: float) -> tuple[bool, bool]:
    """Whether the curve at lo / hi is the first / last control point (the surface's side there is
    the curve of its boundary row)."""
    if d.kind == "bezier":
        return lo == d.parm[0], hi == d.parm[-1]
    if d.kind == "bspline":
        p, k = d.degree, d.parm
        return (lo == k[p] and (k[:p + 1] == k[p]).all(),
                hi == k[d.count] and (k[d.count:] == k[d.count]).all())
    return False, False


def surface_of(mesh, e) -> Surface:
    if e.kind in _SUPERSEDED:
        cstype, parm, rng = _SUPERSEDED[e.kind]
        control = e.control.reshape(4, 4)[::-1].ravel()
        a = Attributes(cstype=cstype, degree=(3, 3))
        du = direction_of(a, 0, parm, 4)
        dv = direction_of(a, 1, parm, 4)
        h = _homogeneous(mesh.positions[control], np.ones(16)).reshape(4, 4, 4)
        s0, s1 = rng
        return Surface(du, dv, h, None, (s0, s1, s0, s1),
                       (*_clamped(dv, s0, s1)[:1], *_clamped(du, s0, s1)[1:],
                        *_clamped(dv, s0, s1)[1:], *_clamped(du, s0, s1)[:1]))
    a = e.attributes
    ku, kv = _counts(a, e)
    du = direction_of(a, 0, e.parm_u, ku)
    dv = direction_of(a, 1, e.parm_v, kv)
    w = _weights(mesh, e, a.rational)
    h = _homogeneous(mesh.positions[e.control], w).reshape(kv, ku, 4)
    texture = None
    if e.has_vt and len(mesh.texcoords):
        texture = mesh.texcoords[e.control_texcoord][:, :2].reshape(kv, ku, 2)
    s0, s1 = sorted(e.range[:2])
    t0, t1 = sorted(e.range[2:])
    cu, cv = _clamped(du, s0, s1), _clamped(dv, t0, t1)
    return Surface(du, dv, h, texture, (s0, s1, t0, t1), (cv[0], cu[1], cv[1], cu[0]))
