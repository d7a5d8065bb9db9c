"""Surfaces cut in their parameter domain: the trim / hole loops of a surface (or its parameter
rectangle) as polygons in parameter space, the domain cut into triangles by meshtool's own ear
cutter (ops._earcut.earcut_batch, each hole bridged into its outer loop first); clip.py keeps
the grid's cells inside, refine.py refines the rest.

    Plan(limit, count=None, edge=None, forced={}, sides=(), per_degree=None, grid=None)   how one
        surface is cut:
        limit    the largest distance of the surface from the chords of its boundary and from its
                 triangles (adaptive sampling and refinement)
        count    boundary pieces sampled with `count` equal intervals per polynomial span instead
                 (a step count)
        per_degree  (stech cparmb uvres) each boundary piece with uvres x its degree intervals
                 per span (a trimming curve's own degree, a side's the surface's in that direction)
        edge     (hu, hv): refine until every parameter-space edge is within hu in u and hv in v
                 (stech cparmb), instead of by the distance
        forced   {curv2 number: [(t_lo, t_hi, uv (n, 2))]}: where a loop's curve runs over
                 t_lo..t_hi, these points are its samples (a 'con' join: both surfaces get the same)
        sides    [uv (n, 2)]: polylines on the sides of the parameter rectangle that are its samples
        grid     (us, vs): the parameters of the grid an untrimmed surface is cut on (a 'con' join
                 along its side samples at least there, pieces.grid_piece stitches the rest)
        cells    (us, vs): the grid whose cells inside the domain a surface cut in its domain keeps
                 (clip.py; None: the domain ear-cut whole and refined)
    loop_polygon(mesh, loop, surface_map, plan) -> (polygon (n, 2), fixed) the loop's closed polygon
                 (no repeated last point); fixed: the edges (uv bytes pairs) between forced samples
    regions(surface, loops, surface_map, plan) -> (list of (outer, [hole, ...]), fixed): each trim
                 with the holes after it (holes before any trim, or no trim at all: the parameter
                 rectangle, its sides sampled like a loop's pieces)
    triangulate_region(outer, holes) -> (points (n, 2), triangles (t, 3))
    boundary_edges(polygon) -> the edges of a closed polygon (uv bytes pairs)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.native import load
from ...errors import InputError
from .elements import curve_of
from .sampling import refine, span_parameters


def area2(poly: np.ndarray) -> float:
    """Twice the signed area of a closed polygon (n, 2) (shoelace)."""
    x, y = poly[:, 0], poly[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass
class Plan:
    limit: float
    count: int | None = None
    edge: tuple[float, float] | None = None
    forced: dict = field(default_factory=dict)
    sides: tuple = ()
    per_degree: float | None = None
    grid: tuple | None = None
    cells: tuple | None = None

    def intervals(self, direction) -> int | None:
        """Equal intervals per span of a boundary piece (None: adaptive)."""
        if self.per_degree is not None:
            return max(1, round(self.per_degree * direction.degree))
        return self.count


def chord_error(at, surface_map):
    """error(a, b): the distance of the surface image of at(t) from its chords on [a, b]."""
    def error(a, b):
        pa, pb = surface_map(at(a)), surface_map(at(b))
        worst = np.zeros(len(a))
        for f in (0.25, 0.5, 0.75):
            pm = surface_map(at(a + f * (b - a)))
            worst = np.maximum(worst, np.linalg.norm(pm - (pa + f * (pb - pa)), axis=1))
        return worst
    return error


def _samples(direction, at, lo, hi, surface_map, plan):
    """The parameters of one boundary piece lo..hi (lo < hi): equal per span, or adaptive."""
    n = plan.intervals(direction)
    if n is not None:
        t = span_parameters(direction, lo, hi, n)
        if plan.edge is not None:   # cparmb: more per span where the edges are longer than that
            d = np.abs(np.diff(at(t), axis=0)) / np.asarray(plan.edge)
            spans = d.max(axis=1).reshape(-1, n).max(axis=1)
            t = span_parameters(direction, lo, hi, n * np.maximum(1, np.ceil(spans - 1e-9)))
        return t
    start = np.linspace(lo, hi, 5 * direction.degree + 1)
    return refine(start[:-1], start[1:], chord_error(at, surface_map), plan.limit)


def _fixed_edges(uv: np.ndarray) -> set:
    return {(a.tobytes(), b.tobytes()) for a, b in zip(uv[:-1], uv[1:], strict=True)}


def loop_polygon(mesh, loop, surface_map, plan: Plan):
    from .basis import curve_points, project
    curv2 = mesh.freeform.of_kind("curv2")
    pieces, fixed = [], set()
    for u0, u1, c in loop.curves:
        curve = curve_of(mesh, curv2[c])
        lo, hi = sorted((u0, u1))
        lo, hi = max(lo, curve.lo), min(hi, curve.hi)

        def at(t, curve=curve):
            h, _ = curve_points(curve.direction, curve.control_h, t, derivative=False)
            return project(h)[0]

        parts, start = [], lo
        for t_lo, t_hi, uv in sorted(plan.forced.get(c, []), key=lambda x: x[0]):
            if t_lo < start or t_hi > hi:
                continue   # outside this piece (or overlapping one forced already)
            if t_lo > start:
                parts.append(at(_samples(curve.direction, at, start, t_lo, surface_map, plan)))
            parts.append(uv)
            fixed |= _fixed_edges(uv)
            start = t_hi
        if start < hi or not parts:
            parts.append(at(_samples(curve.direction, at, start, hi, surface_map, plan)))
        pts = np.concatenate(parts)
        pieces.append(pts if u0 <= u1 else pts[::-1])
    return _closed(np.concatenate(pieces)), fixed


def _closed(poly):
    """poly without consecutive repeats and without a last point equal to the first."""
    keep = np.ones(len(poly), dtype=bool)
    keep[1:] = (np.abs(np.diff(poly, axis=0)) > 0).any(axis=1)
    poly = poly[keep]
    if len(poly) > 1 and (poly[0] == poly[-1]).all():
        poly = poly[:-1]
    return poly


def perimeter(surface, uv: np.ndarray):
    """Where points on the parameter rectangle's boundary are along it (0..4: bottom, right, top,
    left, counter-clockwise from (s0, t0)), taking the side all of them lie on; None if none."""
    s0, s1, t0, t1 = surface.range
    u, v = uv[:, 0], uv[:, 1]
    fu, fv = (u - s0) / (s1 - s0), (v - t0) / (t1 - t0)
    for k, (on, along) in enumerate(((v == t0, fu), (u == s1, fv), (v == t1, 1 - fu),
                                     (u == s0, 1 - fv))):
        if on.all():
            return k + along
    return None


def onto_side(surface, uv: np.ndarray) -> np.ndarray:
    """uv with coordinates within 1e-12 (of the range) of a side of the parameter rectangle put
    on it exactly (a curv2 evaluated along a side can miss it in the last bits)."""
    s0, s1, t0, t1 = surface.range
    out = uv.copy()
    for axis, ends in ((0, (s0, s1)), (1, (t0, t1))):
        for end in ends:
            near = np.abs(out[:, axis] - end) <= 1e-12 * (ends[1] - ends[0])
            out[near, axis] = end
    return out


def _side_parameters(d, lo, hi, plan: Plan, axis: int):
    if plan.cells is not None and plan.edge is None:   # the grid's own points (clip.py)
        return plan.cells[axis]
    if plan.intervals(d) is None:
        return d.breaks(lo, hi)

    def at(t):
        uv = np.zeros((len(t), 2))
        uv[:, axis] = t
        return uv
    return _samples(d, at, lo, hi, None, plan)


def _rectangle(surface, plan: Plan):
    """The parameter rectangle's boundary polygon (counter-clockwise from (s0, t0)): its span
    boundaries (with plan.count: that many intervals per span), and plan.sides spliced in where
    they lie (in place of the rectangle's own points there)."""
    s0, s1, t0, t1 = surface.range
    us = _side_parameters(surface.du, s0, s1, plan, 0)
    vs = _side_parameters(surface.dv, t0, t1, plan, 1)
    fu, fv = (us - s0) / (s1 - s0), (vs - t0) / (t1 - t0)
    own = np.concatenate([np.column_stack([us, np.full(len(us), t0)])[:-1],
                          np.column_stack([np.full(len(vs), s1), vs])[:-1],
                          np.column_stack([us[::-1], np.full(len(us), t1)])[:-1],
                          np.column_stack([np.full(len(vs), s0), vs[::-1]])[:-1]])
    where = np.concatenate([fu[:-1], 1 + fv[:-1], 3 - fu[::-1][:-1], 4 - fv[::-1][:-1]])
    keep = np.ones(len(own), dtype=bool)
    coords, points, fixed = [], [], set()
    for uv in plan.sides:
        w = perimeter(surface, uv)
        keep &= ~((where >= w.min()) & (where <= w.max()))
        coords.append(w)
        points.append(uv)
        fixed |= _fixed_edges(uv)
    coords = np.concatenate([where[keep], *coords])
    points = np.concatenate([own[keep], *points])
    return _closed(points[np.argsort(coords, kind="stable")]), fixed


def _check_inside(surface, poly, what):
    """InputError unless the loop stays in the parameter rectangle (to rounding): outside it the
    surface is not defined (a polynomial span extrapolated)."""
    s0, s1, t0, t1 = surface.range
    slack = 1e-9 * max(s1 - s0, t1 - t0)
    out = (poly[:, 0] < s0 - slack) | (poly[:, 0] > s1 + slack) | (poly[:, 1] < t0 - slack) \
        | (poly[:, 1] > t1 + slack)
    if out.any():
        u, v = (float(x) for x in poly[int(np.argmax(out))])
        raise InputError(f"{what} leaves the parameter range {s0!r}..{s1!r} x {t0!r}..{t1!r} "
                         f"(at u {u!r}, v {v!r})")


def regions(surface, element, mesh, surface_map, plan: Plan):
    """The (outer, holes) regions of a surface's body, and the fixed edges of their polygons."""
    out, fixed = [], set()
    for loop in element.loops:
        if loop.kind not in ("trim", "hole"):
            continue
        poly, f = loop_polygon(mesh, loop, surface_map, plan)
        fixed |= f
        where = f" (line {element.line})" if element.line else ""
        if len(poly) < 3 or abs(area2(poly)) == 0:
            raise InputError(f"'surf'{where}: its '{loop.kind}' loop encloses no area ({len(poly)} "
                             "distinct points)")
        _check_inside(surface, poly, f"'surf'{where}: its '{loop.kind}' loop")
        if loop.kind == "trim":
            out.append((poly, []))
        else:
            if not out:
                rect, f = _rectangle(surface, plan)
                fixed |= f
                out.append((rect, []))
            out[-1][1].append(poly)
    if not out:
        rect, f = _rectangle(surface, plan)
        out, fixed = [(rect, [])], fixed | f
    return out, fixed


def _bridge(outer: np.ndarray, hole: np.ndarray) -> np.ndarray:
    """outer (counter-clockwise) with hole (clockwise) spliced in along a segment from the hole's
    rightmost point to the nearest outer point it sees (no edge of either crosses it)."""
    m = int(np.argmax(hole[:, 0]))
    pm = hole[m]
    order = np.argsort(np.linalg.norm(outer - pm, axis=1))
    edges = [np.stack([ring, np.roll(ring, -1, axis=0)], axis=1) for ring in (outer, hole)]
    segs = np.concatenate(edges)
    for k in order:
        q = outer[k]
        if not _crosses(pm, q, segs):
            return np.concatenate([outer[:k + 1], np.roll(hole, -m, axis=0), hole[m:m + 1],
                                   outer[k:]])
    k = int(order[0])
    return np.concatenate([outer[:k + 1], np.roll(hole, -m, axis=0), hole[m:m + 1], outer[k:]])


def _crosses(a, b, segs) -> bool:
    """Whether segment a-b properly crosses any of segs (n, 2, 2) (shared end points do not)."""
    c, d = segs[:, 0], segs[:, 1]

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - \
            (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    touching = ((c == a).all(1) | (c == b).all(1) | (d == a).all(1) | (d == b).all(1))
    return bool((((o1 > 0) != (o2 > 0)) & ((o3 > 0) != (o4 > 0)) & (o1 != 0) & (o2 != 0)
                 & (o3 != 0) & (o4 != 0) & ~touching).any())


def triangulate_region(outer: np.ndarray, holes) -> tuple[np.ndarray, np.ndarray]:
    if area2(outer) < 0:
        outer = outer[::-1]
    poly = outer
    for hole in sorted(holes, key=lambda h: -float(h[:, 0].max())):
        if area2(hole) > 0:
            hole = hole[::-1]
        poly = _bridge(poly, hole)
    earcut = load("meshtool.ops._earcut").earcut_batch
    points, site = np.unique(poly, axis=0, return_inverse=True)
    first = np.full(len(points), -1, dtype=np.int64)
    rows = np.arange(len(poly), dtype=np.int64)
    first[site[::-1]] = rows[::-1]
    tri, _ = earcut(np.ascontiguousarray(poly), np.array([0, len(poly)], np.int64),
                    site=first[site])
    return points, site.ravel()[tri]


def boundary_edges(polygon) -> set:
    """The edges (uv bytes pairs) of a closed polygon, the last point back to the first included."""
    return _fixed_edges(np.concatenate([polygon, polygon[:1]]))
