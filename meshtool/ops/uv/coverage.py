"""Coverage for uv-check: the exact area of the union of the UV triangles inside their tiles.

    tri_uv      float64 (K, 3, 2)  UV triangles, either winding
    tri_signed  float64 (K,)       their signed areas (0: the triangle adds nothing)
    tri_tile    int64   (K,)       the tile each triangle is clipped to, index into tile_lo
    tile_lo     float64 (T, 2)     lower-left corner of each tile; a tile is [lo, lo + 1]^2
    pair_i, pair_j  int64 (P,)     every pair of triangles that may share interior (the candidates
                                   of overlap.candidate_pairs, with no pair skipped for being
                                   of one face)

union_areas(...) -> float64 (T,): per tile, the area of the union of its triangles inside it,
in [0, 1]. How:

1. A triangle in no pair overlaps nothing: it adds its own area clipped to its tile (exact
   polygon clipping, vectorized).
2. Exact copies (the same three corners in any order, in the same tile) count once: pairs are
   mapped to the first copy, and a first copy left in no pair is as in 1. A whole island stacked on
   a copy of itself costs no more than the island.
3. The triangles left (those that overlap others) get an exact union, per tile: a grid of cells
   about a triangle across, every triangle entered in each cell its box meets, and in each cell a
   vertical slab decomposition (meshtool.ops._uv_union). The cells partition the tile, so their
   areas add up. Without the compiled module: the same slabs in numpy, per connected cluster of
   overlapping triangles (slower on large clusters; same result).
"""

from __future__ import annotations

import numpy as np

from ...core.native import backend_module
from .overlap import _orient, boxes, clip_to_boxes, column_bounds, column_max, column_min, grid_cell_size

# cells this many typical triangles across (measured: fewer cells with more entries each win
# until about here, on copies of an island shifted onto itself)
_CELL_SCALE = 2.0
# a cell holds entries of about this many triangles; coarser grids until entries <= this x M
_ENTRIES_PER_TRIANGLE = 8
# cells per axis at most 2**this (so cell keys stay far inside int64)
_MAX_CELL_BITS = 20
# at most this many (slab, triangle) cross-sections at once in the numpy path
_SLAB_CHUNK = 1 << 21


def union_areas(tri_uv: np.ndarray, tri_signed: np.ndarray, tri_tile: np.ndarray, tile_lo: np.ndarray,
                pair_i: np.ndarray, pair_j: np.ndarray, backend: str = "auto") -> np.ndarray:
    """float64 (T,): the area of the union of each tile's triangles inside the tile (module doc);
    backend: the native union (meshtool.ops._uv_union) or numpy's slabs (meshtool.core.native)."""
    k, n_tiles = len(tri_uv), len(tile_lo)
    area = np.zeros(n_tiles)
    if not k or not n_tiles:
        return area
    counted = tri_signed != 0
    in_pair = np.zeros(k, dtype=bool)
    in_pair[pair_i] = True
    in_pair[pair_j] = True
    pi, pj = pair_i, pair_j
    if len(pi):
        members = np.flatnonzero(in_pair)
        first = members[_first_copy(tri_uv[members], tri_tile[members])]
        rep = np.arange(k)
        rep[members] = first
        counted[members] = False
        counted[first] = True
        pi, pj = rep[pi], rep[pj]
        differ = pi != pj
        pi, pj = pi[differ], pj[differ]
        in_pair[:] = False
        in_pair[pi] = True
        in_pair[pj] = True
    direct = counted & ~in_pair
    area += _clipped_areas(tri_uv, tri_signed, tri_tile, tile_lo, direct)
    if len(pi):
        kernel = backend_module("meshtool.ops._uv_union", backend)  # None: numpy slabs
        cluster = np.flatnonzero(in_pair)
        for t in np.unique(tri_tile[cluster]):
            sel = cluster[tri_tile[cluster] == t]
            box = np.concatenate([tile_lo[t], tile_lo[t] + 1.0]).astype(np.float64)
            if kernel is not None:
                area[t] += _grid_union(kernel, tri_uv[sel], box)
            else:
                both = (tri_tile[pi] == t) & (tri_tile[pj] == t)
                area[t] += _slab_union_numpy(tri_uv, sel, pi[both], pj[both], box)
    return np.clip(area, 0.0, 1.0)


def _first_copy(tri: np.ndarray, tile: np.ndarray) -> np.ndarray:
    """int64 (n,): for each triangle, the first triangle with the same corners (in any order) and
    the same tile."""
    order = np.lexsort((tri[:, :, 1], tri[:, :, 0]), axis=-1)
    corners = np.take_along_axis(tri, order[:, :, None], axis=1).reshape(len(tri), 6)
    rows = np.column_stack([corners, tile.astype(np.float64)])
    from ...core.rows import unique_rows

    inverse, first = unique_rows(rows)
    return first[inverse]


def _clipped_areas(tri_uv, tri_signed, tri_tile, tile_lo, use) -> np.ndarray:
    """float64 (T,): the summed area of the triangles `use` (bool (K,)) inside their tiles."""
    n_tiles = len(tile_lo)
    clipped = np.abs(tri_signed)
    flat = tri_uv.reshape(-1, 2)
    bounds = column_bounds(flat) if n_tiles == 1 else None
    if n_tiles == 1 and (bounds[0] >= tile_lo[0]).all() and (bounds[1] <= tile_lo[0] + 1.0).all():
        cut = np.zeros(0, np.int64)  # every corner in the one tile: nothing to clip
    else:
        lo = tile_lo[tri_tile]
        inside = ((tri_uv >= lo[:, None]) & (tri_uv <= lo[:, None] + 1.0)).all(axis=(1, 2))
        cut = np.flatnonzero(~inside & use)
    if len(cut):
        lo = tile_lo[tri_tile[cut]]
        clipped[cut] = clip_to_boxes(tri_uv[cut], lo, lo + 1.0)
    if n_tiles == 1:
        return np.array([float(clipped.sum() - clipped[~use].sum())])
    return np.bincount(tri_tile[use], weights=clipped[use], minlength=n_tiles)


def _grid_union(kernel, tri: np.ndarray, box: np.ndarray) -> float:
    """The area of the union of triangles tri (M, 3, 2) inside box (x0, y0, x1, y1), native."""
    lo, hi = boxes(tri)
    inside = (lo[:, 0] < box[2]) & (hi[:, 0] > box[0]) & (lo[:, 1] < box[3]) & (hi[:, 1] > box[1])
    if not inside.all():
        tri, lo, hi = tri[inside], lo[inside], hi[inside]
    m = len(tri)
    if not m:
        return 0.0
    origin = np.maximum(box[:2], column_min(lo))
    end = np.minimum(box[2:], column_max(hi))
    cell = max(_CELL_SCALE * grid_cell_size(lo, hi), float((end - origin).max()) / 2.0 ** _MAX_CELL_BITS)
    while True:
        c0, c1 = _cell_ranges(lo, hi, origin, end, cell)
        span = c1 - c0 + 1
        n_cells = span[:, 0] * span[:, 1]
        if n_cells.sum() <= _ENTRIES_PER_TRIANGLE * m + 1024:
            break
        cell *= 2.0
    entry_tri = np.repeat(np.arange(m), n_cells)
    first = np.cumsum(n_cells) - n_cells
    offset = np.arange(len(entry_tri), dtype=np.int64) - np.repeat(first, n_cells)
    sy = span[entry_tri, 1]
    cx = c0[entry_tri, 0] + offset // sy
    cy = c0[entry_tri, 1] + offset % sy
    ny = int(c1[:, 1].max()) + 1
    key = cx * ny + cy
    order = np.argsort(key, kind="stable")
    sk = key[order]
    new = np.ones(len(sk), dtype=bool)
    new[1:] = sk[1:] != sk[:-1]
    starts = np.flatnonzero(new)
    cell_start = np.append(starts, len(sk)).astype(np.int64)
    return float(kernel.cell_union_area(np.ascontiguousarray(tri, dtype=np.float64), entry_tri[order],
                                        cell_start, sk[starts] // ny, sk[starts] % ny,
                                        origin.astype(np.float64), float(cell), box))


def _cell_ranges(lo, hi, origin, end, cell):
    """(c0, c1) int64 (M, 2): the first and last cell each box meets, as the kernel places cells
    (cell c spans origin + c * cell .. origin + (c + 1) * cell), clamped to the cells over
    origin..end."""
    last = np.floor((end - origin) / cell).astype(np.int64) + 1  # the kernel clips cells to the box
    c0 = np.floor((lo - origin) / cell).astype(np.int64)
    c1 = np.floor((hi - origin) / cell).astype(np.int64)
    # rounding may put a box's end an ulp past the cell that floor() chose: take the neighbour too
    c0 = np.where(origin + c0 * cell > lo, c0 - 1, c0)
    c1 = np.where(origin + (c1 + 1) * cell < hi, c1 + 1, c1)
    return np.clip(c0, 0, last), np.clip(c1, 0, last)


def _slab_union_numpy(tri_uv, sel, pi, pj, box) -> float:
    """The area of the union of triangles sel (int64 (n,)) inside box, in numpy: per connected
    cluster of the pairs pi, pj (int64 (q,), triangle indices in sel), the slabs of the cluster."""
    from ...core.topology import connected_labels

    n = len(sel)
    local = np.full(len(tri_uv), -1, dtype=np.int64)
    local[sel] = np.arange(n)
    a, b = local[pi], local[pj]
    roots, label = np.unique(connected_labels(n, a, b), return_inverse=True)
    n_labels = len(roots)
    order = np.argsort(label, kind="stable")
    tri_split = np.split(sel[order], np.cumsum(np.bincount(label, minlength=n_labels))[:-1])
    pair_label = label[a]
    porder = np.argsort(pair_label, kind="stable")
    pair_split = np.cumsum(np.bincount(pair_label, minlength=n_labels))[:-1]
    pa_split = np.split(pi[porder], pair_split)
    pb_split = np.split(pj[porder], pair_split)
    total = 0.0
    for members, pa, pb in zip(tri_split, pa_split, pb_split, strict=True):
        events = _cluster_events(tri_uv[members], tri_uv[pa], tri_uv[pb], box)
        total += _slabs_area(tri_uv[members], events, box)
    return total


def _cluster_events(tri, pa, pb, box) -> np.ndarray:
    """float64 sorted unique x's in [x0, x1] where a cluster's cross-sections change: vertices,
    edges crossing the box's lower/upper bound, edges of the pairs (pa[i], pb[i]) crossing."""
    x0, y0, x1, y1 = box
    start, stop = tri, np.roll(tri, -1, axis=1)
    xs = [tri[:, :, 0].ravel(), np.array([x0, x1])]
    with np.errstate(divide="ignore", invalid="ignore"):
        for yc in (y0, y1):
            ya, yb = start[..., 1], stop[..., 1]
            hit = ((ya < yc) & (yc < yb)) | ((yb < yc) & (yc < ya))
            xa, xb = start[..., 0][hit], stop[..., 0][hit]
            xs.append(xa + (xb - xa) * ((yc - ya[hit]) / (yb[hit] - ya[hit])))
        p1, p2 = pa[:, :, None], np.roll(pa, -1, axis=1)[:, :, None]  # (q, 3, 1, 2)
        q1, q2 = pb[:, None], np.roll(pb, -1, axis=1)[:, None]  # (q, 1, 3, 2)
        d1, d2 = _orient(q1, q2, p1), _orient(q1, q2, p2)
        d3, d4 = _orient(p1, p2, q1), _orient(p1, p2, q2)
        cross = ~(((d1 > 0) & (d2 > 0)) | ((d1 < 0) & (d2 < 0)) | (d1 == d2))
        cross &= ~(((d3 > 0) & (d4 > 0)) | ((d3 < 0) & (d4 < 0)))
        t = d1 / (d1 - d2)
        px = np.broadcast_to(p1[..., 0], d1.shape)
        dx = np.broadcast_to(p2[..., 0] - p1[..., 0], d1.shape)
        xs.append((px + dx * t)[cross])
    x = np.concatenate(xs)
    return np.unique(x[(x >= x0) & (x <= x1)])


def _slabs_area(tri, events, box) -> float:
    """The area inside box of the union of triangles tri (n, 3, 2), whose cross-sections change
    only at the sorted x's `events`: per slab, the union length at its midpoint times its width."""
    x0, y0, x1, y1 = box
    width = np.diff(events)
    keep = width > 0
    mids, width = (0.5 * (events[:-1] + events[1:]))[keep], width[keep]
    n = len(tri)
    xa_all, ya_all = tri[:, :, 0], tri[:, :, 1]
    xb_all, yb_all = np.roll(xa_all, -1, axis=1), np.roll(ya_all, -1, axis=1)
    xmin, xmax = xa_all.min(axis=1), xa_all.max(axis=1)
    step = max(1, _SLAB_CHUNK // max(n, 1))
    total = 0.0
    for s in range(0, len(mids), step):
        xm = mids[s:s + step, None]
        lo = np.full((len(xm), n), np.inf)
        hi = np.full((len(xm), n), -np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            for e in range(3):
                xa, xb, ya, yb = xa_all[:, e], xb_all[:, e], ya_all[:, e], yb_all[:, e]
                hit = ((xa < xm) & (xm < xb)) | ((xb < xm) & (xm < xa))
                y = ya + (xm - xa) * ((yb - ya) / (xb - xa))
                lo = np.where(hit, np.minimum(lo, y), lo)
                hi = np.where(hit, np.maximum(hi, y), hi)
        lo, hi = np.clip(lo, y0, y1), np.clip(hi, y0, y1)
        empty = ~((xmin < xm) & (xm < xmax)) | ~(hi > lo)
        lo[empty] = y0
        hi[empty] = y0
        order = np.argsort(lo, axis=1)
        lo, hi = np.take_along_axis(lo, order, axis=1), np.take_along_axis(hi, order, axis=1)
        reach = np.maximum.accumulate(hi, axis=1)
        before = np.concatenate([np.full((len(xm), 1), y0), reach[:, :-1]], axis=1)
        length = np.maximum(hi - np.maximum(lo, before), 0.0).sum(axis=1)
        total += float((length * width[s:s + step]).sum())
    return total
