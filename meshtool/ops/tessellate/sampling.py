"""Where a curve or surface is evaluated: the parameter values of a polyline, the per-span grid
counts of a surface, from the element's ctech / stech, else a tolerance, else a step count.

    Resolution(tolerance=None, steps=None)   what the command asked (tolerance wins; neither: 8
                                              steps per span)
    curve_parameters(curve, technique, resolution) -> float64 (n,) increasing, lo and hi included
    surface_counts(surface, technique, resolution) -> (nu, nv) intervals per span
    grid_errors(surface, nu, nv) -> the deviations at u-edge, v-edge and diagonal midpoints
    grid_angles(surface, nu, nv) -> the largest normal turn (degrees) along u and v edges
    span_parameters(direction, lo, hi, n) -> the spans' boundaries with n intervals in each
    refine(a, b, error, limit) -> the interval ends after splitting every interval whose
                                  error(a, b) > limit in two (rounds until none is left)

The chordal deviation of a curve piece [a, b] inside one polynomial span is bounded by the convex
hull of its Bezier control points (course notes: Konvexe-Hülle-Eigenschaft): the piece is sampled
at degree + 1 points, the samples turned into Bezier control points (the inverse of the Bernstein
collocation matrix), and the bound is the farthest control point from the chord; pieces are
halved until the bound holds. A surface gets one count per direction (the same in every span:
a tensor grid, so no T-junctions): the deviation of its right triangles is measured where it is
largest to second order, at the edge and diagonal midpoints (grid_errors), and the counts grow
with the square root of the excess until it is within the tolerance (the diagonal's only beyond
what the edges' explain: a ruled surface keeps one interval a span along its straight lines).
stech curv maxdist maxangle asks both: that distance, and at most maxangle degrees between the
normals at a grid cell's corners (OBJ 3.0); stech cparmb is cut in the parameter domain instead
(trim.py, the tessellate package).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from .basis import Direction, curve_points, grid_points, project

DEFAULT_STEPS = 8
MAX_INTERVALS = 1 << 18    # a polyline's (or a trimming loop piece's) intervals
MAX_CELLS = 1 << 22        # a surface grid's cells (two triangles each)


class TooFine(InputError):
    """A resolution that needs more samples than the limits above allow (the caller says which
    element)."""


class NotFinite(InputError):
    """An element whose points are not finite numbers (its weights or basis sum to zero, or its
    coordinates overflow); the caller says which."""


def _finite_growth(*growth) -> None:
    if not all(math.isfinite(g) for g in growth):
        raise NotFinite("its points are not finite where the grid is measured (a weight or basis "
                        "sum of zero, or coordinates that overflow)")


@dataclass(frozen=True)
class Resolution:
    tolerance: float | None = None
    steps: int | None = None


def _collocation_inverse(p: int) -> np.ndarray:
    """M^-1 with M[i, r] = B_r,p(i / p): Bezier control points from p + 1 equally spaced samples."""
    s = np.linspace(0.0, 1.0, p + 1)
    m = np.array([[math.comb(p, r) * si ** r * (1 - si) ** (p - r) for r in range(p + 1)]
                  for si in s])
    return np.linalg.inv(m)


def span_parameters(d: Direction, lo: float, hi: float, n) -> np.ndarray:
    """lo..hi with each polynomial span cut into n (an int, or one per span) equal intervals."""
    b = d.breaks(lo, hi)
    n = np.broadcast_to(np.asarray(n, dtype=np.int64), (len(b) - 1,))
    parts = [np.linspace(b[i], b[i + 1], int(n[i]) + 1)[:-1] for i in range(len(b) - 1)]
    return np.concatenate([*parts, [hi]])


def refine(a: np.ndarray, b: np.ndarray, error, limit: float) -> np.ndarray:
    """Sorted interval ends: every interval split in halves until error(a, b) <= limit (or the
    interval cannot be halved any more, at the rounding of its parameters); TooFine if that takes
    more than MAX_INTERVALS."""
    kept, count = [], 0
    while len(a):
        mid = 0.5 * (a + b)
        bad = (error(a, b) > limit) & (mid > a) & (mid < b)
        if count + len(a) + int(bad.sum()) > MAX_INTERVALS:
            raise TooFine(f"needs more than {MAX_INTERVALS:,} intervals to stay within {limit!r}")
        kept += [a[~bad], b[~bad]]
        count += int((~bad).sum())
        a, b = np.concatenate([a[bad], mid[bad]]), np.concatenate([mid[bad], b[bad]])
    return np.unique(np.concatenate(kept))


def _distance_to_segment(x, a, b):
    """|x - closest point of segment a-b| for x (n, m, k), a, b (n, k)."""
    ab = b - a
    den = np.einsum("nk,nk->n", ab, ab)
    t = np.einsum("nmk,nk->nm", x - a[:, None], ab) / np.where(den > 0, den, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(x - (a[:, None] + t[..., None] * ab[:, None]), axis=-1)


def curve_error(curve, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The convex-hull bound of |C(t) - chord| on each [a, b] (each inside one span)."""
    p = curve.direction.degree
    s = np.linspace(0.0, 1.0, p + 1)
    t = (a[:, None] + (b - a)[:, None] * s).ravel()
    h, _ = curve_points(curve.direction, curve.control_h, t, derivative=False)
    h = h.reshape(len(a), p + 1, -1)
    control = np.einsum("rs,nsk->nrk", _collocation_inverse(p), h)
    pts = control[..., :-1] / control[..., -1:]
    ends = h[:, [0, -1], :-1] / h[:, [0, -1], -1:]
    return _distance_to_segment(pts, ends[:, 0], ends[:, 1]).max(axis=1)


def _split_at_breaks(d: Direction, lo, hi, n=1):
    t = span_parameters(d, lo, hi, n)
    return t[:-1], t[1:]


def curve_parameters(curve, technique, resolution: Resolution) -> np.ndarray:
    d = curve.direction
    lo, hi = curve.lo, curve.hi
    if technique is not None:
        name, *values = technique
        if name == "cparm":
            return span_parameters(d, lo, hi, _intervals(d, lo, hi, values[0] * d.degree))
        a, b = _split_at_breaks(d, lo, hi)
        if name == "cspace":
            return refine(a, b, lambda a, b: _chord(curve, a, b), values[0])
        return refine(a, b, lambda a, b: np.maximum(
            curve_error(curve, a, b) / max(values[0], 1e-300),
            _turn(curve, a, b) / max(values[1], 1e-300)), 1.0)
    if resolution.tolerance is not None:
        a, b = _split_at_breaks(d, lo, hi)
        return refine(a, b, lambda a, b: curve_error(curve, a, b), resolution.tolerance)
    return span_parameters(d, lo, hi, _intervals(d, lo, hi, resolution.steps or DEFAULT_STEPS))


def _intervals(d: Direction, lo, hi, n: float) -> int:
    """n intervals a span (at least 1); TooFine if all spans together would pass MAX_INTERVALS."""
    spans = len(d.breaks(lo, hi)) - 1
    if n * spans > MAX_INTERVALS:
        raise TooFine(f"needs {math.ceil(n):,} intervals in each of its {spans:,} spans, more "
                      f"than {MAX_INTERVALS:,}")
    return max(1, round(n))


def _points(curve, t):
    h, dh = curve_points(curve.direction, curve.control_h, t)
    return project(h, dh)


def _chord(curve, a, b):
    pa, _ = _points(curve, a)
    pb, _ = _points(curve, b)
    return np.linalg.norm(pb - pa, axis=1)


def _turn(curve, a, b):
    """Degrees between the tangents at a and b."""
    _, ta = _points(curve, a)
    _, tb = _points(curve, b)
    cos = np.einsum("nk,nk->n", ta, tb) / np.maximum(
        np.linalg.norm(ta, axis=1) * np.linalg.norm(tb, axis=1), 1e-300)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


# ---------------------------------------------------------------------------------- surfaces
def grid_errors(surface, nu: int, nv: int) -> tuple[float, float, float]:
    """The largest distance of the surface from the grid's triangles at the midpoints of the
    u edges, the v edges and the diagonals (where the deviation of a linear interpolant on a
    right triangle is largest, to second order)."""
    s0, s1, t0, t1 = surface.range
    us = span_parameters(surface.du, s0, s1, nu)
    vs = span_parameters(surface.dv, t0, t1, nv)
    um, vm = 0.5 * (us[:-1] + us[1:]), 0.5 * (vs[:-1] + vs[1:])

    def at(a, b):
        return project(grid_points(surface.du, surface.dv, surface.control_h, a, b,
                                   derivatives=False)[0])[0]

    p = at(us, vs)
    eu = np.linalg.norm(at(um, vs) - 0.5 * (p[:, :-1] + p[:, 1:]), axis=-1).max()
    ev = np.linalg.norm(at(us, vm) - 0.5 * (p[:-1] + p[1:]), axis=-1).max()
    ed = np.linalg.norm(at(um, vm) - 0.5 * (p[:-1, :-1] + p[1:, 1:]), axis=-1).max()
    return float(eu), float(ev), float(ed)


def _edge_lengths(surface, nu, nv):
    s0, s1, t0, t1 = surface.range
    us = span_parameters(surface.du, s0, s1, nu)
    vs = span_parameters(surface.dv, t0, t1, nv)
    h, _, _ = grid_points(surface.du, surface.dv, surface.control_h, us, vs, derivatives=False)
    pts = h[..., :3] / h[..., 3:]
    lu = np.linalg.norm(np.diff(pts, axis=1), axis=-1).max(initial=0.0)
    lv = np.linalg.norm(np.diff(pts, axis=0), axis=-1).max(initial=0.0)
    return lu, lv


def surface_counts(surface, technique, resolution: Resolution) -> tuple[int, int]:
    """(nu, nv); TooFine if the grid would have more than MAX_CELLS cells."""
    nu, nv = _counts(surface, technique, resolution)
    _check_cells(surface, nu, nv)
    return nu, nv


def _spans(surface) -> int:
    s0, s1, t0, t1 = surface.range
    return (len(surface.du.breaks(s0, s1)) - 1) * (len(surface.dv.breaks(t0, t1)) - 1)


def _check_cells(surface, nu: float, nv: float) -> None:
    """TooFine if an nu x nv grid a span has more than MAX_CELLS cells."""
    spans = _spans(surface)
    if nu * nv * spans > MAX_CELLS:
        raise TooFine(f"{math.ceil(nu):,} x {math.ceil(nv):,} intervals in each of its "
                      f"{spans:,} spans are more than {MAX_CELLS:,} grid cells")


def _capped(surface, nu, nv, new_u, new_v, excess) -> tuple[int, int]:
    """(new_u, new_v), scaled down to MAX_CELLS cells if they are more; TooFine if that is no
    finer than (nu, nv), which still deviate `excess` times what is asked."""
    spans = _spans(surface)
    cells = new_u * new_v * spans
    if cells > MAX_CELLS:
        f = math.sqrt(MAX_CELLS / cells)
        new_u, new_v = max(nu, math.floor(new_u * f)), max(nv, math.floor(new_v * f))
        if new_u * new_v * spans > MAX_CELLS or (new_u, new_v) == (nu, nv):
            raise TooFine(f"its grid needs more than {MAX_CELLS:,} cells ({nu:,} x {nv:,} "
                          f"intervals in each of its {spans:,} spans still deviate up to "
                          f"{excess:.3g} times what is asked)")
    return new_u, new_v


def _counts(surface, technique, resolution: Resolution) -> tuple[int, int]:
    p, q = surface.du.degree, surface.dv.degree
    if technique is not None:
        name, *values = technique
        if name in ("cparma", "cparmb"):
            ru, rv = (values * 2)[:2]
            _check_cells(surface, ru * p, rv * q)
            return max(1, round(ru * p)), max(1, round(rv * q))
        if name == "cspace":
            return _grow(surface, lambda nu, nv: tuple(x / values[0]
                                                       for x in _edge_lengths(surface, nu, nv)))
        return _fit(surface, values[0], values[1])
    if resolution.tolerance is not None:
        return _fit(surface, resolution.tolerance)
    n = resolution.steps or DEFAULT_STEPS
    _check_cells(surface, n, n)
    return n, n


def _grow(surface, ratios) -> tuple[int, int]:
    """Counts where ratios(nu, nv) (u, v) are both <= 1, growing each by its own ratio."""
    nu = nv = 1
    while True:
        ru, rv = ratios(nu, nv)
        _finite_growth(ru, rv)
        if ru <= 1 and rv <= 1:
            return nu, nv
        nu, nv = _capped(surface, nu, nv, max(nu + 1, math.ceil(nu * ru)) if ru > 1 else nu,
                         max(nv + 1, math.ceil(nv * rv)) if rv > 1 else nv, max(ru, rv))


def grid_angles(surface, nu: int, nv: int) -> tuple[float, float]:
    """The largest angle in degrees between the surface normals (Su x Sv) at the two ends of a u
    edge and of a v edge of the grid, the diagonals counted for both (where a normal vanishes, at
    a pole, its neighbours' angle is not counted)."""
    s0, s1, t0, t1 = surface.range
    us = span_parameters(surface.du, s0, s1, nu)
    vs = span_parameters(surface.dv, t0, t1, nv)
    h, hu, hv = grid_points(surface.du, surface.dv, surface.control_h, us, vs)
    _, pu, pv = project(h, hu, hv)
    n = np.cross(pu, pv)
    length = np.linalg.norm(n, axis=-1)
    weak = length <= 1e-12 * max(float(length.max(initial=0.0)), 1e-300)
    n = n / np.where(weak, 1.0, length)[..., None]

    def angle(a, b, wa, wb):
        cos = np.clip(np.einsum("...k,...k->...", a, b), -1.0, 1.0)
        return float(np.where(wa | wb, 0.0, np.degrees(np.arccos(cos))).max(initial=0.0))

    au = angle(n[:, :-1], n[:, 1:], weak[:, :-1], weak[:, 1:])
    av = angle(n[:-1], n[1:], weak[:-1], weak[1:])
    ad = max(angle(n[:-1, :-1], n[1:, 1:], weak[:-1, :-1], weak[1:, 1:]),
             angle(n[:-1, 1:], n[1:, :-1], weak[:-1, 1:], weak[1:, :-1]))
    return max(au, ad), max(av, ad)


def _distance_growth(eu: float, ev: float, ed: float, target: float) -> tuple[float, float]:
    """How much to grow (nu, nv) so that each of grid_errors is within target: to second order
    the u and v edges' deviations fall as hu^2 and hv^2, and the diagonal's is theirs plus a twist
    part falling as hu hv (whatever the diagonal has beyond the edges' sum). The diagonal asks
    for growth only beyond what the edges do (a ruled surface's straight direction stays at
    its count), shared to keep nu nv smallest."""
    gu, gv = math.sqrt(eu / target), math.sqrt(ev / target)
    if ed <= target:
        return gu, gv
    twist = max(ed - eu - ev, 0.0)
    scale = ed / max(eu + ev + twist, 1e-300)   # the model meets the measurement at (1, 1)
    lo_u, lo_v = max(1.0, gu), max(1.0, gv)

    def diagonal(a, b):
        return scale * (eu / a ** 2 + ev / b ** 2 + twist / (a * b))

    if diagonal(lo_u, lo_v) <= target:
        return gu, gv
    both = math.sqrt(diagonal(lo_u, lo_v) / target)
    options = [(lo_u * both, lo_v * both)]
    room = target / scale

    def alone(first, second, lo_first, lo_second):
        """The growth of one direction alone: first / g^2 + twist / (g lo_second) <= room -
        second / lo_second^2 (None: the other direction's edges leave no room)."""
        left = room - second / lo_second ** 2
        if left <= 0:
            return None
        p = twist / lo_second
        if first <= 0:
            return lo_first if p <= 0 else max(lo_first, p / left)
        # 1 / x for the root x = (-p + sqrt(p^2 + 4 first left)) / (2 first), rationalised (no
        # cancellation when 4 first left is tiny beside p^2)
        return max(lo_first, (p + math.sqrt(p * p + 4 * first * left)) / (2 * left))

    if (g := alone(eu, ev, lo_u, lo_v)) is not None:
        options.append((g, lo_v))
    if (g := alone(ev, eu, lo_v, lo_u)) is not None:
        options.append((lo_u, g))
    # one direction alone only where clearly cheaper (so near ties, e.g. a patch and its
    # mirror image, decide alike)
    return min(options, key=lambda o: o[0] * o[1] * (1.0 if o is options[0] else 1.1))


def _fit(surface, tolerance: float, max_angle: float | None = None) -> tuple[int, int]:
    """The counts whose grid_errors are all within the tolerance (with a 5 % margin for the
    higher-order terms), and (stech curv) whose grid_angles are within max_angle degrees: the
    deviation falls as h^2 and the angle as h, so each count is scaled by what its distance
    excess asks (_distance_growth) or by its angle excess, whichever is larger, until none is
    left. A direction of degree 1 (straight in each span) starts at 1 interval a span, others
    at 2."""
    target = 0.95 * tolerance
    nu, nv = (1 if d.degree == 1 else 2 for d in (surface.du, surface.dv))
    turning = [max_angle is not None] * 2   # per direction: the angle still falls as h does
    last, counted = [math.inf, math.inf], [1, 1]
    while True:
        gu, gv = _distance_growth(*grid_errors(surface, nu, nv), target)
        if any(turning):
            angles = [a / max(max_angle, 1e-9) for a in grid_angles(surface, nu, nv)]
            for d, n in enumerate((nu, nv)):
                # on a smooth surface the angle falls as 1/n; a crease, a fold or a pole (normals
                # that jump) keeps its angle however fine the grid: the angle stops counting in a
                # direction where a finer grid did not bring it down about so
                if n != counted[d]:
                    turning[d] = turning[d] and angles[d] * n <= 1.5 * last[d] * counted[d]
                    last[d], counted[d] = angles[d], n
            gu = max(gu, angles[0]) if turning[0] else gu
            gv = max(gv, angles[1]) if turning[1] else gv
        _finite_growth(gu, gv)
        if gu <= 1 and gv <= 1:
            return nu, nv
        nu, nv = _capped(surface, nu, nv,
                         max(nu + 1, math.ceil(nu * gu * 1.01)) if gu > 1 else nu,
                         max(nv + 1, math.ceil(nv * gv * 1.01)) if gv > 1 else nv,
                         max(gu, gv) ** 2)
