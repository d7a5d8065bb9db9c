"""Evaluation of OBJ free-form curves and surfaces (course notes: Bézier-Kurven und B-Splines),
evaluated natively (ops._freeform) at many parameter values at once: for every parameter, each
direction's first control point and the values and first derivatives of its degree + 1 nonzero
basis functions, then the weighted sum of the homogeneous control points.

    Direction(kind, degree, parm, count, matrix=None, step=1, weighted=True)
        kind    'bspline': Cox-de Boor over the knot vector parm (any multiplicity; clamped or
                not: the domain is knots[p]..knots[count], so a closed curve given with wrapped
                control points and uniform knots is evaluated as it is);
                'bezier': piecewise Bezier, segment i on parm[i]..parm[i+1] using controls
                i*p .. i*p + p, its Bernstein values by the de Casteljau triangle;
                'matrix': Cardinal (Catmull-Rom), Taylor and bmatrix segments through a basis matrix
                B ((p+1) x (p+1), N_r(s) = sum_j B[r, j] s^j) advancing `step` controls a segment
        weighted  the control points' last column is a weight to divide by (rational forms, bases
                that sum to 1, callers that evaluate plain coordinates); False: a non-rational
                form whose basis does not sum to 1 (Taylor, Hermite), sum N_i P_i with weight 1
        .breaks(lo, hi) -> the segment / knot-span boundaries in [lo, hi], lo and hi included
        .domain -> (lo, hi)
    direction_of(attributes, d, parm, count) -> Direction   from an element's attributes
    curve_points(direction, control_h, t) -> (H (A, k), dH (A, k))   homogeneous
    surface_points(du, dv, control_h, u, v) -> (H, Hu, Hv) (A, k); control_h (Kv, Ku, k), row v
    surface_map(surface) -> at(uv (A, 2)) -> points (A, 3): a surface as a function of (u, v)
    grid_points(du, dv, control_h, us, vs) -> (H, Hu, Hv) (len(vs), len(us), k)
    project(H, dH...) -> points and derivatives of the rational form (divide by the last column)

Homogeneous control points are (w x, w y, w z, w) (rational forms: NURBS by homogeneous
coordinates); the non-rational forms use w = 1 and evaluate with weight 1 (weighted=False).
"""

from __future__ import annotations

import numpy as np

from ...core.native import load, thread_count

# Catmull-Rom (Cardinal, tension 1/2): C(s) = sum_r c_r sum_j CARDINAL[r, j] s^j; with the OBJ
# specification's conversion to Bezier b1 = c1 + (c2 - c0) / 6, b2 = c2 - (c3 - c1) / 6
CARDINAL = np.array([[0.0, -0.5, 1.0, -0.5],
                     [1.0, 0.0, -2.5, 1.5],
                     [0.0, 0.5, 2.0, -1.5],
                     [0.0, 0.0, -0.5, 0.5]])


class Direction:
    """One parametric direction of a curve or surface (see the module docstring)."""

    def __init__(self, kind: str, degree: int, parm, count: int, matrix=None, step: int = 1,
                 weighted: bool = True):
        self.kind, self.degree, self.count = kind, int(degree), int(count)
        self.weighted = bool(weighted)
        self.parm = np.ascontiguousarray(parm, dtype=np.float64)
        self.matrix = np.zeros(0) if matrix is None else np.ascontiguousarray(
            matrix, dtype=np.float64).ravel()
        self.step = int(degree if kind == "bezier" else step)
        p = self.degree
        if kind == "bspline":
            self.domain = (float(self.parm[p]), float(self.parm[self.count]))
        else:
            self.domain = (float(self.parm[0]), float(self.parm[-1]))

    def breaks(self, lo: float, hi: float) -> np.ndarray:
        inner = self.parm[(self.parm > lo) & (self.parm < hi)]
        return np.unique(np.concatenate([[lo], inner, [hi]]))

    def kernel_args(self) -> tuple:
        """The arguments ops/_freeform.pyx takes for this direction (kind code, degree, knots, ...)."""
        code = {"bspline": 0, "bezier": 1, "matrix": 2}[self.kind]
        return code, self.degree, self.parm, self.count, self.step, self.matrix, int(self.weighted)


def _sums_to_one(matrix: np.ndarray) -> bool:
    """Whether a basis matrix's functions sum to 1 for every s (column sums 1, 0, 0, ...)."""
    unit = np.zeros(len(matrix))
    unit[0] = 1.0
    return bool(np.allclose(matrix.sum(axis=0), unit, rtol=0, atol=1e-12))


def direction_of(attributes, d: int, parm, count: int) -> Direction:
    """The Direction of an element's attributes in direction d (0 u, 1 v). A non-rational form
    whose basis sums to 1 is still divided by that sum (so equal control coordinates give exactly
    that coordinate); one whose basis does not (Taylor, Hermite) is not weighted at all."""
    cstype, rational = attributes.cstype, bool(attributes.rational)
    if cstype == "cardinal":
        return Direction("matrix", 3, parm, count, CARDINAL, 1)
    degree = attributes.degree[min(d, len(attributes.degree) - 1)]
    if cstype in ("bspline", "bezier"):
        return Direction(cstype, degree, parm, count)
    if cstype == "taylor":
        matrix, step = np.eye(degree + 1), degree + 1
    else:
        values = attributes.bmat_u if d == 0 else attributes.bmat_v
        matrix = np.asarray(values, dtype=np.float64).reshape(degree + 1, degree + 1)
        step = attributes.step[min(d, len(attributes.step) - 1)]
    return Direction("matrix", degree, parm, count, matrix, step,
                     weighted=rational or _sums_to_one(matrix))


def _kernel():
    return load("meshtool.ops._freeform")


_THREADS: list[int] = []


def _threads() -> int:
    if not _THREADS:
        _THREADS.append(thread_count())
    return _THREADS[0]


def _on_threads(n: int, run) -> None:
    """run(a0, a1) over [0, n) in one slice per thread (the kernel releases the GIL)."""
    threads = min(_threads(), max(1, n // 20000))
    if threads <= 1:
        run(0, n)
        return
    from concurrent.futures import ThreadPoolExecutor
    cuts = np.linspace(0, n, threads + 1).astype(int)
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(lambda k: run(cuts[k], cuts[k + 1]), range(threads)))


def curve_points(direction: Direction, control_h: np.ndarray, t, derivative: bool = True):
    """(H, dH) (A, k) of the curve with homogeneous control points control_h (K, k) at t (A,);
    derivative False: dH is None."""
    t = np.ascontiguousarray(t, dtype=np.float64)
    control_h = np.ascontiguousarray(control_h, dtype=np.float64)
    h = np.zeros((len(t), control_h.shape[1]))
    dh = np.zeros_like(h) if derivative else np.zeros((0, control_h.shape[1]))
    kernel, args = _kernel(), direction.kernel_args()
    _on_threads(len(t), lambda a, b: kernel.curve(*args, control_h, t[a:b], h[a:b],
                                                  dh[a:b] if derivative else dh))
    return h, (dh if derivative else None)


def surface_points(du: Direction, dv: Direction, control_h: np.ndarray, u, v,
                   derivatives: bool = True):
    """(H, Hu, Hv) (A, k) at the points (u[a], v[a]); control_h (Kv, Ku, k), u fastest;
    derivatives False: Hu, Hv are None."""
    u = np.ascontiguousarray(u, dtype=np.float64)
    v = np.ascontiguousarray(v, dtype=np.float64)
    control = np.ascontiguousarray(control_h, dtype=np.float64).reshape(-1, control_h.shape[-1])
    k = control.shape[1]
    h = np.zeros((len(u), k))
    hu = np.zeros_like(h) if derivatives else np.zeros((0, k))
    hv = np.zeros_like(hu)
    kernel, au, av = _kernel(), du.kernel_args(), dv.kernel_args()

    def run(a, b):
        kernel.surface(*au, *av, control, u[a:b], v[a:b], h[a:b],
                       hu[a:b] if derivatives else hu, hv[a:b] if derivatives else hv)

    _on_threads(len(u), run)
    return (h, hu, hv) if derivatives else (h, None, None)


def surface_map(surface):
    """at(uv (A, 2)) -> the points (A, 3) of `surface` (elements' surface: du, dv, control_h)."""
    def at(uv):
        h, _, _ = surface_points(surface.du, surface.dv, surface.control_h, uv[:, 0], uv[:, 1],
                                 derivatives=False)
        return project(h)[0]
    return at


def grid_points(du: Direction, dv: Direction, control_h: np.ndarray, us, vs,
                derivatives: bool = True):
    """(H, Hu, Hv) (len(vs), len(us), k) on the grid of us x vs (Hu, Hv None without
    derivatives)."""
    uu, vv = np.meshgrid(np.asarray(us, np.float64), np.asarray(vs, np.float64))
    shape = (*uu.shape, control_h.shape[-1])
    return tuple(None if x is None else x.reshape(shape)
                 for x in surface_points(du, dv, control_h, uu.ravel(), vv.ravel(), derivatives))


def project(h: np.ndarray, *derivatives: np.ndarray):
    """Points (A, k-1) of homogeneous h (A, k), and the derivatives of the projected form:
    (dH[:, :-1] - dH[:, -1] C) / w (quotient rule)."""
    w = h[..., -1:]
    with np.errstate(divide="ignore", invalid="ignore"):   # w = 0: not finite (the caller says)
        c = h[..., :-1] / w
        return (c, *((d[..., :-1] - d[..., -1:] * c) / w for d in derivatives))
