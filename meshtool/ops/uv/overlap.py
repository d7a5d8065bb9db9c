"""Exact 2D geometry for uv-check: which UV triangles overlap, by how much, and how far apart
islands are. Vectorized numpy over whole arrays; no raster anywhere.

    tri_uv      float64 (K, 3, 2)  UV triangles
    tri_face    int64   (K,)       the original face each triangle belongs to
    segments    float64 (M, 2, 2)  UV segments (island boundary edges)

Candidate pairs come from a uniform grid over the triangles' bounding boxes (each triangle is
entered in every cell its box touches; a pair is kept only in the cell holding the lower-left
corner of the two boxes' intersection, so every pair is seen once). Survivors are tested with
exact orientation predicates (separating axis on the six edge lines): a shared vertex or edge
has orientation exactly 0.0 in floating point (the same coordinates are subtracted), so
neighbouring triangles never count as overlapping. Pairs that pass are clipped (Sutherland-Hodgman,
convex against convex) and their intersection area is measured.
"""

from __future__ import annotations

import numpy as np

from ...core.native import backend_module
from ...mesh import gather_ranges

# at most this many candidate pairs in memory at once
_PAIR_CHUNK = 2_000_000
# an entry's box may span at most this many cells; larger triangles are tested against all others
_MAX_CELLS_PER_BOX = 64


def signed_areas(tri_uv: np.ndarray) -> np.ndarray:
    """float64 (K,) signed areas of UV triangles (positive = counter-clockwise)."""
    e1 = tri_uv[:, 1] - tri_uv[:, 0]
    e2 = tri_uv[:, 2] - tri_uv[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def column_bounds(x: np.ndarray, backend: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """(x.min(axis=0), x.max(axis=0)) of an (n, d) array of finite numbers (zeros when n = 0): one
    native pass over the rows when x is float64 and C-contiguous, else one pass per column and
    bound (numpy's strided reduction over a short last axis is several times slower). A zero bound
    of a column that holds -0.0 is taken from numpy, so that its sign is numpy's too. backend:
    "auto" | "native" | "numpy" (meshtool.core.native; the same bounds)."""
    if not len(x):
        return np.zeros(x.shape[1]), np.zeros(x.shape[1])
    kernel = measures_kernel(backend)
    if kernel is None or x.dtype != np.float64 or not x.flags.c_contiguous:
        return (np.array([x[:, j].min() for j in range(x.shape[1])]),
                np.array([x[:, j].max() for j in range(x.shape[1])]))
    lo, hi, negative_zero = kernel.column_bounds(x)
    for j in np.flatnonzero(negative_zero & (lo == 0)):
        lo[j] = x[:, j].min()
    for j in np.flatnonzero(negative_zero & (hi == 0)):
        hi[j] = x[:, j].max()
    return lo, hi


def column_min(x: np.ndarray) -> np.ndarray:
    """x.min(axis=0) of an (n, d) array of finite numbers (see column_bounds)."""
    return column_bounds(x)[0]


def column_max(x: np.ndarray) -> np.ndarray:
    """x.max(axis=0), as column_min."""
    return column_bounds(x)[1]


def measures_kernel(backend: str = "auto"):
    """meshtool.ops._uv_measures for backend "auto" | "native" | "numpy" (None: the numpy code,
    which gives the same values; meshtool.core.native.backend_module)."""
    return backend_module("meshtool.ops._uv_measures", backend)


def boxes(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo (K, d), hi (K, d)) bounding boxes of polygons (K, m, d), as elementwise minima."""
    lo, hi = tri[:, 0].copy(), tri[:, 0].copy()
    for j in range(1, tri.shape[1]):
        np.minimum(lo, tri[:, j], out=lo)
        np.maximum(hi, tri[:, j], out=hi)
    return lo, hi


def _orient(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(b - a) x (p - a): > 0 when p is left of a->b; exactly 0 when p equals a or b."""
    return ((b[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (p[..., 0] - a[..., 0]))


# ---------------------------------------------------------------------------------- grid pairs
def grid_layout(lo: np.ndarray, hi: np.ndarray, cell: float, extent: bool = False, backend: str = "auto"):
    """(cell, origin (2,), c0 (K, 2), c1 (K, 2), big (B,)): the cells each box spans; with `extent`,
    (cell, origin, nx, ny, big): the grid's size instead of the cells (natively without them;
    backend "auto" | "native" | "numpy", meshtool.core.native: the same grid).

    Boxes spanning more than _MAX_CELLS_PER_BOX cells are `big` (tested against all boxes instead
    of entered in the grid); the cell size is doubled until they are few.
    """
    k = len(lo)
    origin = (column_bounds(lo, backend)[0] if k else np.zeros(2)).astype(np.float64)
    if k:  # cell coordinates must stay far inside int64, whatever the spread of the boxes
        cell = max(cell, float((column_bounds(hi, backend)[1] - origin).max()) / 2.0 ** 40)
    kernel = measures_kernel(backend) if k else None
    lo, hi = np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64)
    while True:
        if kernel is not None and extent:  # one pass, no (K, 2) arrays at all
            mx, my, big = kernel.grid_extent(lo, hi, origin, cell, _MAX_CELLS_PER_BOX)
        elif kernel is not None:  # one pass, no (K, 2) temporaries
            c0, c1, big = kernel.grid_cells(lo, hi, origin, cell, _MAX_CELLS_PER_BOX)
        else:
            c0 = np.floor((lo - origin) / cell).astype(np.int64)
            c1 = np.floor((hi - origin) / cell).astype(np.int64)
            span = c1 - c0 + 1
            big = np.flatnonzero(span[:, 0] * span[:, 1] > _MAX_CELLS_PER_BOX)
        # each big box costs a pass over all boxes: keep them few, else coarsen the grid
        if len(big) <= max(16, k // 2000):
            if extent and kernel is None:
                mx, my = int(c1[:, 0].max()), int(c1[:, 1].max())
            return (cell, origin, mx + 1, my + 1, big) if extent else (cell, origin, c0, c1, big)
        cell *= 2.0


def grid_entries(lo: np.ndarray, hi: np.ndarray, cell: float):
    """The grid over boxes lo, hi (K, 2): one entry per (box, cell it touches), sorted by cell.

    Returns (cell, origin (2,), entry_box (E,), cell_start (G + 1,), cell_x (G,), cell_y (G,),
    big (B,)): boxes spanning more than _MAX_CELLS_PER_BOX cells are left out of the grid and listed
    in `big` (the cell size is doubled until they are few).
    """
    k = len(lo)
    cell, origin, c0, c1, big_index = grid_layout(lo, hi, cell)
    span = c1 - c0 + 1
    n_cells = span[:, 0] * span[:, 1]
    big = np.zeros(k, dtype=bool)
    big[big_index] = True
    small = np.flatnonzero(~big)
    counts = n_cells[small]
    entry_box = np.repeat(small, counts)
    first = np.cumsum(counts) - counts
    offset = np.arange(len(entry_box), dtype=np.int64) - np.repeat(first, counts)
    sy = span[entry_box, 1]
    cx = c0[entry_box, 0] + offset // sy
    cy = c0[entry_box, 1] + offset % sy
    ny = int(c1[:, 1].max()) + 2 if k else 1
    nx = int(c1[:, 0].max()) + 2 if k else 1
    if nx * ny < 2 ** 62:
        key = cx * ny + cy
        order = np.argsort(key, kind="stable")
        sk = key[order]
        new = np.ones(len(order), dtype=bool)
        new[1:] = sk[1:] != sk[:-1]
    else:  # a huge sparse grid (far outliers): sort by both coordinates
        order = np.lexsort((cy, cx))
        new = np.ones(len(order), dtype=bool)
        new[1:] = (cx[order][1:] != cx[order][:-1]) | (cy[order][1:] != cy[order][:-1])
    starts = np.flatnonzero(new)
    cell_start = np.append(starts, len(order)).astype(np.int64)
    return (cell, origin.astype(np.float64), entry_box[order], cell_start, cx[order][starts],
            cy[order][starts], np.flatnonzero(big))


def grid_pairs(lo: np.ndarray, hi: np.ndarray, cell: float, group: np.ndarray | None = None,
               strict: bool = True):
    """Yield (i, j) int64 chunks: every pair i < j of boxes that overlap, each pair exactly once.

    lo, hi   float64 (K, 2)  box corners
    cell     grid cell size (> 0)
    group    int64 (K,) optional: pairs within one group are skipped (e.g. the same face)
    strict   True: boxes must overlap with positive area; False: touching boxes count too
    """
    k = len(lo)
    if k < 2:
        return
    cell, origin, entry_box, cell_start, cell_x, cell_y, big = grid_entries(lo, hi, cell)

    def keep(i, j):
        if strict:
            ok = (lo[i, 0] < hi[j, 0]) & (lo[j, 0] < hi[i, 0])
            ok &= (lo[i, 1] < hi[j, 1]) & (lo[j, 1] < hi[i, 1])
        else:
            ok = (lo[i, 0] <= hi[j, 0]) & (lo[j, 0] <= hi[i, 0])
            ok &= (lo[i, 1] <= hi[j, 1]) & (lo[j, 1] <= hi[i, 1])
        if group is not None:
            ok &= group[i] != group[j]
        return ok

    # boxes too large for the grid: each against every other box (there are few of them)
    is_big = np.zeros(k, dtype=bool)
    is_big[big] = True
    all_boxes = np.arange(k, dtype=np.int64)
    for b in big:
        others = all_boxes[(~is_big) | (all_boxes > b)]  # a big-big pair once, from its smaller index
        others = others[others != b]
        ii = np.full(len(others), b, dtype=np.int64)
        m = keep(ii, others)
        if m.any():
            yield np.minimum(ii[m], others[m]), np.maximum(ii[m], others[m])

    n_entries = len(entry_box)
    if n_entries < 2:
        return
    group_len = np.diff(cell_start)
    entry_cell = np.repeat(np.arange(len(group_len)), group_len)
    end_of = cell_start[1:][entry_cell]  # one past the entry's cell
    position = np.arange(n_entries, dtype=np.int64)
    partners = end_of - position - 1
    # chunk the entries so that at most _PAIR_CHUNK pairs are expanded at once
    cum = np.cumsum(partners)
    begin = 0
    while begin < n_entries:
        base = cum[begin - 1] if begin else 0
        end = max(int(np.searchsorted(cum, base + _PAIR_CHUNK, side="right")), begin + 1)
        pos = position[begin:end]
        n = partners[begin:end]
        p = np.repeat(pos, n)
        q = gather_ranges(pos + 1, n)
        begin = end
        if not len(p):
            continue
        i, j = entry_box[p], entry_box[q]
        m = keep(i, j)
        p, i, j = p[m], i[m], j[m]
        # report the pair only in the cell holding the lower-left corner of the boxes' overlap
        rx = np.floor((np.maximum(lo[i, 0], lo[j, 0]) - origin[0]) / cell).astype(np.int64)
        ry = np.floor((np.maximum(lo[i, 1], lo[j, 1]) - origin[1]) / cell).astype(np.int64)
        m = (rx == cell_x[entry_cell[p]]) & (ry == cell_y[entry_cell[p]])
        i, j = i[m], j[m]
        if len(i):
            yield np.minimum(i, j), np.maximum(i, j)


def candidate_pairs(tri: np.ndarray, group: np.ndarray, area: np.ndarray, backend: str = "auto"):
    """(i, j) int64, i < j: triangles (K, 3, 2) of different groups, both with non-zero signed
    `area` (K,), whose boxes overlap and that no edge line separates -- every pair that may share
    interior, each once.

    backend "numpy" (or "auto" without the compiled _uv module) runs the same tests in numpy
    (slower, same result); "native" requires the module.
    """
    if len(tri) < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    kernel = backend_module("meshtool.ops._uv", backend)
    if kernel is None:
        live = np.flatnonzero(area != 0)
        ccw = tri[live]
        neg = area[live] < 0
        ccw[neg] = ccw[neg][:, [0, 2, 1]]
        lo, hi = boxes(ccw)
        out_i, out_j = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for i, j in grid_pairs(lo, hi, grid_cell_size(lo, hi), group=group[live]):
            m = triangles_overlap(ccw[i], ccw[j])
            out_i.append(live[i[m]])
            out_j.append(live[j[m]])
        return np.concatenate(out_i), np.concatenate(out_j)
    tri = np.ascontiguousarray(tri, dtype=np.float64)
    area = np.ascontiguousarray(area, dtype=np.float64)
    group = np.ascontiguousarray(group, dtype=np.int64)
    measures = measures_kernel(backend)
    if measures is not None:
        lo, hi, ext = measures.triangle_boxes(tri)
    else:
        (lo, hi), ext = boxes(tri), None
    cell, origin, nx, ny, big = grid_layout(lo, hi, grid_cell_size(lo, hi, ext), True, backend)
    del ext
    if nx * ny <= 4 * len(tri) + 4096:  # a dense grid, counting-sorted in the kernel
        skip = (area == 0).view(np.uint8)
        skip[big] = 1
        i1, j1 = kernel.dense_grid_candidates(tri, area, group, np.ascontiguousarray(lo),
                                              np.ascontiguousarray(hi), origin, cell, skip, nx, ny)
    else:  # sparse (outliers far away): entries sorted here
        cell, origin, entry_box, cell_start, cell_x, cell_y, big = grid_entries(lo, hi, cell)
        i1, j1 = kernel.grid_overlap_candidates(tri, area, group, entry_box, cell_start, cell_x, cell_y,
                                                origin, cell)
    i2, j2 = kernel.big_box_candidates(tri, area, group, big)
    return np.concatenate([i1, i2]), np.concatenate([j1, j2])


def grid_cell_size(lo: np.ndarray, hi: np.ndarray, ext: np.ndarray | None = None) -> float:
    """A cell size about the typical box extent (for similar boxes it minimizes the pairs per cell).

    ext  optional (K,) max(width, height, 0) of each box, if already known (reordered here)
    """
    if ext is None:
        ext = np.maximum(np.maximum(hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1]), 0)
    if not len(ext):
        return 1.0
    cell = float(np.percentile(ext, 50, overwrite_input=True))  # the typical extent
    if not cell > 0:
        full = float(np.max(column_max(hi) - column_min(lo)))
        cell = full / max(np.sqrt(len(lo)), 1.0)
    if not cell > 0:
        cell = 1.0
    return cell


# ---------------------------------------------------------------------------------- triangles
def triangles_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """bool (P,) whether counter-clockwise triangles a[i], b[i] (P, 3, 2) share interior points.

    Separating axis with exact orientation signs: a pair is separated when all three corners of
    one triangle lie on or right of one edge line of the other. Touching pairs are separated.
    """
    separated = np.zeros(len(a), dtype=bool)
    for s, t in ((a, b), (b, a)):
        for e in range(3):
            p0, p1 = s[:, e], s[:, (e + 1) % 3]
            separated |= ((_orient(p0, p1, t[:, 0]) <= 0) & (_orient(p0, p1, t[:, 1]) <= 0)
                          & (_orient(p0, p1, t[:, 2]) <= 0))
    return ~separated


def clip_halfplane(poly: np.ndarray, n: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Clip convex polygons to the left of lines a->b (Sutherland-Hodgman, one step, vectorized).

    poly  float64 (P, M, 2) vertices (slots >= n[i] unused)
    n     int64 (P,) vertex counts
    a, b  float64 (P, 2) the line of each row
    Returns (poly (P, M + 1, 2), n (P,)).
    """
    pcount, m = poly.shape[:2]
    slot = np.arange(m)
    valid = slot[None, :] < n[:, None]
    nxt = slot[None, :] + 1
    nxt = np.where(nxt >= n[:, None], 0, nxt)
    d = _orient(a[:, None, :], b[:, None, :], poly)
    dn = np.take_along_axis(d, nxt, axis=1)
    keep = valid & (d >= 0)
    cross = valid & (((d > 0) & (dn < 0)) | ((d < 0) & (dn > 0)))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(cross, d / (d - dn), 0.0)
    pn = np.take_along_axis(poly, nxt[:, :, None], axis=1)
    ip = poly + t[:, :, None] * (pn - poly)
    emit = keep.astype(np.int64) + cross
    at = np.cumsum(emit, axis=1) - emit
    out = np.zeros((pcount, m + 1, 2))
    rows = np.broadcast_to(np.arange(pcount)[:, None], (pcount, m))
    out[rows[keep], at[keep]] = poly[keep]
    ci = at + keep
    out[rows[cross], ci[cross]] = ip[cross]
    return out, emit.sum(axis=1)


def polygon_areas(poly: np.ndarray, n: np.ndarray) -> np.ndarray:
    """float64 (P,) signed shoelace areas of polygons (P, M, 2) with n (P,) vertices."""
    if not len(poly):
        return np.zeros(0)
    m = poly.shape[1]
    slot = np.arange(m)
    valid = slot[None, :] < n[:, None]
    rel = poly - poly[:, :1]
    nxt = slot[None, :] + 1
    nxt = np.where(nxt >= n[:, None], 0, nxt)
    rn = np.take_along_axis(rel, nxt[:, :, None], axis=1)
    cross = rel[..., 0] * rn[..., 1] - rel[..., 1] * rn[..., 0]
    return 0.5 * np.where(valid, cross, 0.0).sum(axis=1)


def intersect_triangles(a: np.ndarray, b: np.ndarray):
    """Intersection polygons of counter-clockwise triangles a[i] and b[i] (P, 3, 2).

    Returns (poly (P, 6, 2), n (P,)): b clipped by the three edge lines of a.
    """
    poly = b.copy()
    n = np.full(len(a), 3, dtype=np.int64)
    for e in range(3):
        poly, n = clip_halfplane(poly, n, a[:, e], a[:, (e + 1) % 3])
    return poly, n


def overlapping_triangles(tri_uv: np.ndarray, tri_face: np.ndarray, rel_tol: float = 1e-9,
                          backend: str = "auto", signed_area: np.ndarray | None = None,
                          candidates: tuple[np.ndarray, np.ndarray] | None = None):
    """Pairs of UV triangles of different faces whose interiors overlap with positive area.

    tri_uv    float64 (K, 3, 2)
    tri_face  int64 (K,) face of each triangle (pairs within one face are not compared)
    rel_tol   an overlap counts when its area > rel_tol * the smaller triangle's area
    signed_area  optional (K,) the triangles' signed areas, if already known
    candidates   optional (i, j) int64 the candidate_pairs of these triangles, if already known
                 (pairs within one face among them are dropped here)
    Returns (ti (P,), tj (P,) triangle indices ti < tj, area (P,), poly (P, 6, 2), n (P,)).
    """
    area = signed_areas(tri_uv) if signed_area is None else signed_area
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 6, 2)),
             np.zeros(0, np.int64))
    if candidates is None:
        i, j = candidate_pairs(tri_uv, tri_face, area, backend)
    else:
        i, j = candidates
        other = tri_face[i] != tri_face[j]
        if not other.all():
            i, j = i[other], j[other]
    if not len(i):
        return empty
    abs_area = np.abs(area)
    out = []
    for c in range(0, len(i), _PAIR_CHUNK // 4):
        ci, cj = i[c:c + _PAIR_CHUNK // 4], j[c:c + _PAIR_CHUNK // 4]
        a, b = _ccw(tri_uv[ci], area[ci]), _ccw(tri_uv[cj], area[cj])
        poly, n = intersect_triangles(a, b)
        inter = polygon_areas(poly, n)
        m = inter > rel_tol * np.minimum(abs_area[ci], abs_area[cj])
        if m.any():
            out.append((ci[m], cj[m], inter[m], poly[m], n[m]))
    if not out:
        return empty
    ti, tj, inter, poly, n = (np.concatenate(x) for x in zip(*out, strict=True))
    order = np.lexsort((tj, ti))
    return ti[order], tj[order], inter[order], poly[order], n[order]


def _ccw(tri: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Copies of triangles (P, 3, 2) wound counter-clockwise (by the sign of their areas)."""
    out = tri.copy()
    neg = area < 0
    out[neg] = out[neg][:, [0, 2, 1]]
    return out


def clip_to_boxes(tri_uv: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray) -> np.ndarray:
    """float64 (K,) area of each triangle (any winding) inside the axis-aligned box of its row."""
    k = len(tri_uv)
    area = signed_areas(tri_uv)
    ccw = tri_uv.copy()
    ccw[area < 0] = ccw[area < 0][:, [0, 2, 1]]
    poly = np.zeros((k, 7, 2))
    poly[:, :3] = ccw
    n = np.full(k, 3, dtype=np.int64)
    x0, y0 = box_lo[:, 0], box_lo[:, 1]
    x1, y1 = box_hi[:, 0], box_hi[:, 1]
    corners = [np.stack(c, axis=1) for c in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    for e in range(4):
        poly, n = clip_halfplane(poly, n, corners[e], corners[(e + 1) % 4])
        poly = poly[:, :7]
    return polygon_areas(poly, n)


def clip_polygons_to_boxes(poly: np.ndarray, n: np.ndarray, box_lo: np.ndarray,
                           box_hi: np.ndarray) -> np.ndarray:
    """float64 (P,) area of counter-clockwise convex polygons (P, M, 2) inside per-row boxes."""
    x0, y0 = box_lo[:, 0], box_lo[:, 1]
    x1, y1 = box_hi[:, 0], box_hi[:, 1]
    corners = [np.stack(c, axis=1) for c in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    for e in range(4):
        poly, n = clip_halfplane(poly, n, corners[e], corners[(e + 1) % 4])
    return polygon_areas(poly, n)


# ---------------------------------------------------------------------------------- segments
def _point_segment_distance(p, a, b):
    ab = b - a
    ap = p - a
    denom = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(denom > 0, np.einsum("ij,ij->i", ap, ab) / denom, 0.0)
    t = np.clip(t, 0.0, 1.0)
    d = ap - t[:, None] * ab
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def segment_distances(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """float64 (P,) distances between segments s[i] and t[i] (P, 2, 2); 0 where they touch/cross."""
    a, b, c, d = s[:, 0], s[:, 1], t[:, 0], t[:, 1]
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    crossing = ((((o1 > 0) & (o2 < 0)) | ((o1 < 0) & (o2 > 0)))
                & (((o3 > 0) & (o4 < 0)) | ((o3 < 0) & (o4 > 0))))
    dist = np.minimum(np.minimum(_point_segment_distance(c, a, b), _point_segment_distance(d, a, b)),
                      np.minimum(_point_segment_distance(a, c, d), _point_segment_distance(b, c, d)))
    return np.where(crossing, 0.0, dist)


def label_gaps(segments: np.ndarray, labels: np.ndarray, radius: float):
    """Closest approach between segments of different labels, for pairs closer than `radius`.

    segments  float64 (M, 2, 2)
    labels    int64 (M,)
    Returns (label_a (Q,), label_b (Q,), gap (Q,)): for each pair of labels a < b that come closer
    than radius, the smallest distance between their segments. Empty when none are that close.
    """
    lo, hi = boxes(segments)
    lo -= 0.5 * radius
    hi += 0.5 * radius
    la, lb, gap = [], [], []
    for i, j in grid_pairs(lo, hi, grid_cell_size(lo, hi), group=labels, strict=False):
        dist = segment_distances(segments[i], segments[j])
        m = dist < radius
        if m.any():
            a, b = labels[i[m]], labels[j[m]]
            la.append(np.minimum(a, b))
            lb.append(np.maximum(a, b))
            gap.append(dist[m])
    if not la:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    la, lb, gap = np.concatenate(la), np.concatenate(lb), np.concatenate(gap)
    # smallest gap per label pair
    order = np.lexsort((gap, lb, la))
    la, lb, gap = la[order], lb[order], gap[order]
    first = np.ones(len(la), dtype=bool)
    first[1:] = (la[1:] != la[:-1]) | (lb[1:] != lb[:-1])
    return la[first], lb[first], gap[first]
