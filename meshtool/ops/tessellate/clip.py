"""A surface cut in its parameter domain on the grid it would have untrimmed: the grid's cells
that lie wholly inside the domain (no loop edge touches them) keep their two triangles, and only
the band between them and the loops is ear-cut (trim.triangulate_region), so a trimmed surface
costs about what its grid costs (not a triangulation refined from the loops inward).

    clipped(regions, us, vs) -> (points (n, 2), triangles (t, 3), on_grid (t,) bool)
        regions  [(outer (n, 2), [hole (m, 2), ...]), ...] closed polygons in parameter space
                 (trim.regions)
        us, vs   the grid's parameters (increasing)
        points   the grid's points the kept cells use and the band's points (each once);
                 triangles counter-clockwise in (u, v); on_grid: the kept cells' triangles (those
                 the grid's counts already keep within the tolerance)

The band of a region is what is left of it without the kept cells: the region's loops and the
kept cells' boundary loops together, nested by even-odd containment (the kept cells lie inside the
region, so the band is the exclusive or of the two). A kept cell that meets another only at a
corner (a pinch, where the cells' boundary would touch itself) goes back to the band.
"""

from __future__ import annotations

import numpy as np

from .flips import delaunay_flips
from .stitch import cell_triangles, grid_uv
from .trim import area2, triangulate_region


def _segments(loops):
    """The edges (a, b) of closed polygons, the last point back to the first."""
    a = np.concatenate(loops)
    b = np.concatenate([np.roll(x, -1, axis=0) for x in loops])
    return a, b


def _touched(a, b, us, vs) -> np.ndarray:
    """(ny - 1, nx - 1) whether a segment touches each cell's closed rectangle: each segment cut
    at the grid lines it crosses, every cut point, end point and piece midpoint marking the cells
    whose rectangle holds it (two a side where it lies on a grid line)."""
    m = len(a)
    ts = [np.zeros(m), np.ones(m)]
    seg = [np.arange(m), np.arange(m)]
    for axis, lines in ((0, us), (1, vs)):
        lo, hi = np.minimum(a[:, axis], b[:, axis]), np.maximum(a[:, axis], b[:, axis])
        i0 = np.searchsorted(lines, lo, "left")
        count = np.searchsorted(lines, hi, "right") - i0
        s = np.repeat(np.arange(m), count)
        idx = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) \
            + np.repeat(i0, count)
        d = b[s, axis] - a[s, axis]
        along = d != 0   # a segment on a grid line: its end points and midpoints cover it
        ts.append((lines[idx[along]] - a[s[along], axis]) / d[along])
        seg.append(s[along])
    t, s = np.concatenate(ts), np.concatenate(seg)
    order = np.lexsort((t, s))
    t, s = t[order], s[order]
    same = s[1:] == s[:-1]
    t = np.concatenate([t, 0.5 * (t[1:] + t[:-1])[same]])
    s = np.concatenate([s, s[1:][same]])
    p = a[s] + t[:, None] * (b[s] - a[s])
    touched = np.zeros((len(vs) - 1, len(us) - 1), dtype=bool)
    for di in (0, 1):
        for dj in (0, 1):
            i = np.searchsorted(us, p[:, 0], "right" if di else "left") - 1
            j = np.searchsorted(vs, p[:, 1], "right" if dj else "left") - 1
            ok = (i >= 0) & (i < len(us) - 1) & (j >= 0) & (j < len(vs) - 1)
            touched[j[ok], i[ok]] = True
    return touched


def _inside_centres(a, b, us, vs) -> np.ndarray:
    """(ny - 1, nx - 1) whether each cell's centre is inside the polygons (even-odd): per row, the
    crossings of the row's centre line, counted left of each centre."""
    uc, vc = 0.5 * (us[1:] + us[:-1]), 0.5 * (vs[1:] + vs[:-1])
    lo, hi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    r0 = np.searchsorted(vc, lo, "left")        # rows with lo <= vc < hi (half open: a vertex
    count = np.searchsorted(vc, hi, "left") - r0   # on the line counted once)
    s = np.repeat(np.arange(len(a)), count)
    row = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) \
        + np.repeat(r0, count)
    f = (vc[row] - a[s, 1]) / (b[s, 1] - a[s, 1])
    x = a[s, 0] + f * (b[s, 0] - a[s, 0])
    order = np.lexsort((x, row))
    row, x = row[order], x[order]
    inside = np.zeros((len(vc), len(uc)), dtype=bool)
    starts = np.searchsorted(row, np.arange(len(vc) + 1))
    for j in range(len(vc)):
        xs = x[starts[j]:starts[j + 1]]
        if len(xs):
            inside[j] = np.searchsorted(xs, uc, "right") % 2 == 1
    return inside


def _without_pinches(keep: np.ndarray) -> np.ndarray:
    """keep with one cell of every diagonal pair that meets only at a corner given back, until
    no grid point has such a pair around it."""
    keep = keep.copy()
    while True:
        a, b = keep[:-1, :-1], keep[:-1, 1:]
        c, d = keep[1:, :-1], keep[1:, 1:]
        pinch = (a & d & ~b & ~c) | (b & c & ~a & ~d)
        if not pinch.any():
            return keep
        j, i = np.nonzero(pinch)
        first = a[j, i] & d[j, i]
        keep[j[first], i[first]] = False          # the lower left cell of an a-d pair
        keep[j[~first], i[~first] + 1] = False    # the lower right cell of a b-c pair


def _cell_loops(keep: np.ndarray, nx: int) -> list:
    """The boundary loops of the kept cells as grid point indices (j * nx + i), with the cells on
    their left (counter-clockwise around a patch of cells, clockwise around a gap in one): each
    cell side whose neighbour across is not kept."""
    pad = np.pad(keep, 1)
    inner = pad[1:-1, 1:-1]
    src, dst = [], []
    for (dj, di), (a, b) in (((-1, 0), ((0, 0), (0, 1))), ((0, 1), ((0, 1), (1, 1))),
                             ((1, 0), ((1, 1), (1, 0))), ((0, -1), ((1, 0), (0, 0)))):
        across = pad[1 + dj:pad.shape[0] - 1 + dj, 1 + di:pad.shape[1] - 1 + di]
        j, i = np.nonzero(inner & ~across)
        src.append((j + a[0]) * nx + i + a[1])
        dst.append((j + b[0]) * nx + i + b[1])
    loops = _chained(dict(zip(np.concatenate(src).tolist(), np.concatenate(dst).tolist(),
                              strict=True)))
    return [np.array(x, dtype=np.int64) for x in loops]


def _chained(nxt: dict) -> list | None:
    """The closed chains of the directed edges {from: to} (each point leaving once), as lists of
    points; None if one does not close."""
    loops = []
    while nxt:
        start, k = nxt.popitem()
        loop = [start]
        while k != start:
            loop.append(k)
            k = nxt.pop(k, None)
            if k is None:
                return None
        loops.append(loop)
    return loops


def _contains(poly, point) -> bool:
    """Whether point lies inside the closed polygon (even-odd)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > point[1]) != (b[:, 1] > point[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (point[1] - a[:, 1]) / (b[:, 1] - a[:, 1]) * (b[:, 0] - a[:, 0])
    return bool((crosses & (x > point[0])).sum() % 2)


def _nested(loops) -> list:
    """[(outer, [holes])] of disjoint closed polygons by even-odd nesting: a loop inside an even
    number of others is an outer, one inside an odd number a hole of the innermost one around it."""
    inside = np.array([[k != m and _contains(loops[m], loops[k][0]) for m in range(len(loops))]
                       for k in range(len(loops))]).reshape(len(loops), len(loops))
    depth = inside.sum(axis=1)
    out = {k: (loops[k], []) for k in range(len(loops)) if depth[k] % 2 == 0}
    for k in np.flatnonzero(depth % 2 == 1):
        around = [m for m in np.flatnonzero(inside[k]) if depth[m] == depth[k] - 1]
        if around:
            out[around[0]][1].append(loops[k])
    return list(out.values())


def _loop_edges(points, loops) -> set:
    """The loops' edges as (lo, hi) index pairs into points (which hold every loop point)."""
    index = {p.tobytes(): i for i, p in enumerate(points)}
    out = set()
    for loop in loops:
        k = [index[p.tobytes()] for p in loop]
        out |= {(min(a, b), max(a, b)) for a, b in zip(k, k[1:] + k[:1], strict=True)}
    return out


def _on_grid_sides(a, b, us, vs) -> np.ndarray:
    """Which segments are a grid edge on the parameter rectangle's boundary (between two
    consecutive grid points of a side): they touch no cell that has to give way to them."""
    out = np.zeros(len(a), dtype=bool)
    for axis, lines, other in ((1, vs, us), (0, us, vs)):
        for end in (lines[0], lines[-1]):
            on = (a[:, axis] == end) & (b[:, axis] == end)
            x, y = a[on, 1 - axis], b[on, 1 - axis]
            i = np.clip(np.searchsorted(other, np.minimum(x, y)), 0, len(other) - 2)
            out[on] = (other[i] == np.minimum(x, y)) & (other[i + 1] == np.maximum(x, y))
    return out


def _band_loops(loops, grid, keep, nx):
    """The boundary loops of the region (loops) without the kept cells: the region's edges and
    the kept cells' boundary reversed, an edge both have (a grid edge on the rectangle's side)
    cancelled; None where the rest does not chain into separate loops."""
    cell_loops = [grid[x][::-1] for x in _cell_loops(keep, nx)]
    own = [x if (area2(x) > 0) == (k == 0) else x[::-1] for k, x in enumerate(loops)]
    every = [x for x in own + cell_loops if len(x)]
    pts, site = np.unique(np.concatenate(every), axis=0, return_inverse=True)
    site = site.ravel()
    src, dst, at = [], [], 0
    for x in every:
        k = site[at:at + len(x)]
        at += len(x)
        src.append(k)
        dst.append(np.roll(k, -1))
    src, dst = np.concatenate(src), np.concatenate(dst)
    n = len(pts)
    fwd, rev = src * n + dst, dst * n + src
    left = ~np.isin(fwd, rev) & (src != dst)
    src, dst = src[left], dst[left]
    if len(np.unique(src)) != len(src):
        return None
    loops = _chained(dict(zip(src.tolist(), dst.tolist(), strict=True)))
    return None if loops is None else [pts[x] for x in loops]


def clipped(regions, us, vs):
    nx = len(us)
    grid = grid_uv(us, vs)
    pieces, cell_tris = [], []
    for outer, holes in regions:
        loops = [outer, *holes]
        a, b = _segments(loops)
        inside = _inside_centres(a, b, us, vs)
        on_sides = _on_grid_sides(a, b, us, vs)
        keep = _without_pinches(inside & ~_touched(a[~on_sides], b[~on_sides], us, vs))
        band = _band_loops(loops, grid, keep, nx)
        if band is None:   # the sides' cells too (a loop along a side between grid points)
            keep = _without_pinches(inside & ~_touched(a, b, us, vs))
            band = _band_loops(loops, grid, keep, nx)
        if band is None:   # loops that meet each other: no cells kept, the region cut whole
            keep = np.zeros_like(keep)
            band = loops
        j, i = np.nonzero(keep)
        cell_tris.append(cell_triangles(j * nx + i, nx))
        for o, hs in _nested([x for x in band if len(x) >= 3 and abs(area2(x)) > 0]):
            pts, tri = triangulate_region(o, hs)
            pieces.append((pts, delaunay_flips(pts, tri, _loop_edges(pts, [o, *hs]))))
    return _joined(grid, us, vs, cell_tris, pieces)


def _joined(grid, us, vs, cell_tris, pieces):
    """The kept cells' triangles (grid indices) and the band's pieces as one triangulation: a band
    point that is a grid point is that grid point, the others once each; only used points."""
    nx, n_grid = len(us), len(us) * len(vs)
    band_pts = np.concatenate([p for p, _ in pieces] + [np.zeros((0, 2))])
    i = np.clip(np.searchsorted(us, band_pts[:, 0]), 0, nx - 1)
    j = np.clip(np.searchsorted(vs, band_pts[:, 1]), 0, len(vs) - 1)
    is_grid = (us[i] == band_pts[:, 0]) & (vs[j] == band_pts[:, 1])
    extra, where = np.unique(band_pts[~is_grid], axis=0, return_inverse=True)
    site = j * nx + i
    site[~is_grid] = n_grid + where.ravel()
    offset = np.cumsum([0] + [len(p) for p, _ in pieces])
    band = [site[t + off] for (_, t), off in zip(pieces, offset, strict=False)]
    tris = np.concatenate(cell_tris + band + [np.zeros((0, 3), np.int64)]).astype(np.int64)
    on_grid = np.arange(len(tris)) < sum(len(t) for t in cell_tris)
    used = np.zeros(n_grid + len(extra), dtype=bool)
    used[tris] = True
    remap = np.cumsum(used) - 1
    return np.concatenate([grid, extra])[used], remap[tris], on_grid
