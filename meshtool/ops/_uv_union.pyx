# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native kernel of uv-check's coverage: the exact area of a union of triangles inside a box.

    cell_union_area(tri, entry_tri, cell_start, cell_x, cell_y, origin, cell, box) -> float
        tri         (M, 3, 2) float64 triangles, either winding (zero-area ones add nothing)
        entry_tri   (E,) int64 the triangle of each grid entry, entries sorted by cell
        cell_start  (G + 1,) int64 CSR offsets of each occupied cell's entries
        cell_x, cell_y  (G,) int64 integer coordinates of each occupied cell
        origin      (2,) float64, cell float64 > 0: cell (i, j) is [origin + (i, j) cell,
                    origin + (i + 1, j + 1) cell]
        box         (4,) float64 x0, y0, x1, y1: the clip box (a UDIM tile, the unit square)
        -> the area of (union of the triangles) inside the box, provided every triangle is entered
           in every cell its bounding box meets (cells partition the plane, so the union splits
           into the cells' parts, and each cell adds the union of its own entries inside
           cell-and-box)

Per cell, a vertical slab decomposition: the events are the cell's x bounds, every vertex x
inside it, every x where an edge crosses the cell's lower or upper bound, and every x where two
edges of the cell's triangles cross. Between two consecutive events no triangle starts or ends
and no two edges (or an edge and a bound) change order, so the length of the union of the
triangles' vertical cross-sections (clamped to the cell) is linear in x: its value at the slab's
midpoint times the slab's width is the slab's area, exactly (up to rounding). An extra event is
harmless; an event missed by rounding costs a sliver of the order of that rounding.

Cost per cell: O(m^2) edge pairs and O(events x m) cross-sections for its m entries; with cells
of about a triangle's size m is the stacking depth times a small constant.

Bounds safety: shapes, every entry index and every offset are checked before the loop (ValueError
otherwise), as is that every coordinate is finite; work buffers grow by doubling.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport INFINITY
from libc.stdint cimport int64_t
from libc.stdlib cimport free, malloc, realloc

from meshtool.core._sort cimport sort_small

cnp.import_array()


cdef struct Tri:
    double x[3]
    double y[3]
    double xmin
    double xmax
    double ymin
    double ymax


cdef struct Interval:
    double lo
    double hi


cdef struct Work:
    Tri *tri            # the cell's triangles, sorted by xmin
    Interval *iv        # cross-sections of one slab
    Py_ssize_t *act     # the triangles that may span the current slab
    Py_ssize_t tri_cap
    double *ev          # event x's
    Py_ssize_t ev_cap
    bint failed


cdef int _cmp_double(const void *a, const void *b) noexcept nogil:
    cdef double x = (<const double *> a)[0]
    cdef double y = (<const double *> b)[0]
    return (x > y) - (x < y)


cdef int _cmp_interval(const void *a, const void *b) noexcept nogil:
    cdef double x = (<const Interval *> a).lo
    cdef double y = (<const Interval *> b).lo
    return (x > y) - (x < y)


cdef int _cmp_tri(const void *a, const void *b) noexcept nogil:
    cdef double x = (<const Tri *> a).xmin
    cdef double y = (<const Tri *> b).xmin
    return (x > y) - (x < y)


cdef bint _reserve(Work *w, Py_ssize_t m, Py_ssize_t n_ev) noexcept nogil:
    # room for m triangles (and their intervals, active slots) and n_ev events; False (and
    # failed) when out of memory
    cdef void *p
    if w.failed:
        return False
    if m > w.tri_cap:
        p = realloc(w.tri, 2 * m * sizeof(Tri))
        if p == NULL:
            w.failed = True
            return False
        w.tri = <Tri *> p
        p = realloc(w.iv, 2 * m * sizeof(Interval))
        if p == NULL:
            w.failed = True
            return False
        w.iv = <Interval *> p
        p = realloc(w.act, 2 * m * sizeof(Py_ssize_t))
        if p == NULL:
            w.failed = True
            return False
        w.act = <Py_ssize_t *> p
        w.tri_cap = 2 * m
    if n_ev > w.ev_cap:
        p = realloc(w.ev, 2 * n_ev * sizeof(double))
        if p == NULL:
            w.failed = True
            return False
        w.ev = <double *> p
        w.ev_cap = 2 * n_ev
    return True


cdef inline Py_ssize_t _push(Work *w, Py_ssize_t ne, double x) noexcept nogil:
    # append event x at ne (growing the buffer); the new count (ne unchanged when out of memory)
    if ne >= w.ev_cap and not _reserve(w, 0, ne + 1):
        return ne
    w.ev[ne] = x
    return ne + 1


cdef inline double _orient(double ax, double ay, double bx, double by, double px, double py) noexcept nogil:
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


cdef Py_ssize_t _edge_events(Work *w, const Tri *t, double cx0, double cx1, double cy0, double cy1,
                             Py_ssize_t ne) noexcept nogil:
    # the x's of t's vertices in the cell, and where its edges cross the cell's lower/upper bound
    # (a vertex above or below the cell changes nothing inside it: the chain it bends is clamped)
    cdef int e, f, s
    cdef double xa, ya, xb, yb, yc, x
    for e in range(3):
        f = (e + 1) % 3
        xa = t.x[e]
        ya = t.y[e]
        xb = t.x[f]
        yb = t.y[f]
        if cx0 < xa < cx1 and cy0 <= ya <= cy1:
            ne = _push(w, ne, xa)
        for s in range(2):
            yc = cy0 if s == 0 else cy1
            if (ya < yc < yb) or (yb < yc < ya):
                x = xa + (xb - xa) * ((yc - ya) / (yb - ya))
                if cx0 < x < cx1:
                    ne = _push(w, ne, x)
    return ne


cdef Py_ssize_t _crossing_events(Work *w, const Tri *s, const Tri *t, double cx0, double cx1,
                                 double cy0, double cy1, Py_ssize_t ne) noexcept nogil:
    # the x of every proper crossing of an edge of s with an edge of t inside the cell (one
    # above or below it changes nothing inside: both chains are clamped there)
    cdef int e, f, g, h
    cdef double d1, d2, d3, d4, r, x, y
    for e in range(3):
        f = (e + 1) % 3
        for g in range(3):
            h = (g + 1) % 3
            d1 = _orient(t.x[g], t.y[g], t.x[h], t.y[h], s.x[e], s.y[e])
            d2 = _orient(t.x[g], t.y[g], t.x[h], t.y[h], s.x[f], s.y[f])
            # a proper crossing only: where an end touches the other edge, that end is a vertex,
            # already an event (and so is every crossing of collinear edges)
            if not ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)):
                continue
            d3 = _orient(s.x[e], s.y[e], s.x[f], s.y[f], t.x[g], t.y[g])
            d4 = _orient(s.x[e], s.y[e], s.x[f], s.y[f], t.x[h], t.y[h])
            if not ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
                continue
            r = d1 / (d1 - d2)
            x = s.x[e] + (s.x[f] - s.x[e]) * r
            y = s.y[e] + (s.y[f] - s.y[e]) * r
            if cx0 < x < cx1 and cy0 <= y <= cy1:
                ne = _push(w, ne, x)
    return ne


cdef inline void _section(const Tri *t, double xm, double *lo, double *hi) noexcept nogil:
    # the vertical cross-section [lo, hi] of triangle t at x = xm (empty: lo > hi)
    cdef int e, f
    cdef double xa, xb, y
    lo[0] = INFINITY
    hi[0] = -INFINITY
    for e in range(3):
        f = (e + 1) % 3
        xa = t.x[e]
        xb = t.x[f]
        if (xa < xm < xb) or (xb < xm < xa):
            y = t.y[e] + (xm - xa) * ((t.y[f] - t.y[e]) / (xb - xa))
            lo[0] = min(lo[0], y)
            hi[0] = max(hi[0], y)


cdef double _union_length(Interval *iv, Py_ssize_t n) noexcept nogil:
    # total length of the union of intervals iv[:n] (sorted here)
    cdef Py_ssize_t k
    cdef double total = 0.0, cur_lo, cur_hi
    if n == 0:
        return 0.0
    sort_small(iv, n, sizeof(Interval), _cmp_interval, 24)
    cur_lo = iv[0].lo
    cur_hi = iv[0].hi
    for k in range(1, n):
        if iv[k].lo > cur_hi:
            total += cur_hi - cur_lo
            cur_lo = iv[k].lo
            cur_hi = iv[k].hi
        elif iv[k].hi > cur_hi:
            cur_hi = iv[k].hi
    return total + (cur_hi - cur_lo)


cdef Py_ssize_t _events(Work *w, Py_ssize_t m, double cx0, double cx1, double cy0, double cy1) noexcept nogil:
    # the cell's events, sorted, in w.ev; their count
    cdef Py_ssize_t a, b, ne = 0
    cdef Tri *tri = w.tri
    ne = _push(w, ne, cx0)
    ne = _push(w, ne, cx1)
    for a in range(m):
        ne = _edge_events(w, &tri[a], cx0, cx1, cy0, cy1, ne)
        for b in range(a + 1, m):  # pairs whose boxes meet (tri is sorted by xmin)
            if tri[b].xmin > tri[a].xmax:
                break
            if tri[b].ymin > tri[a].ymax or tri[a].ymin > tri[b].ymax:
                continue
            ne = _crossing_events(w, &tri[a], &tri[b], cx0, cx1, cy0, cy1, ne)
    if not w.failed:
        sort_small(w.ev, ne, sizeof(double), _cmp_double, 24)
    return ne


cdef double _cell_area(Work *w, Py_ssize_t m, double cx0, double cx1, double cy0, double cy1) noexcept nogil:
    # union area of w.tri[:m] inside the cell [cx0, cx1] x [cy0, cy1]: a sweep over the slabs,
    # keeping the triangles that have started (xmin < slab) and not ended in w.act
    cdef Py_ssize_t a, b, k, q, n_act = 0, n_iv, nxt = 0
    cdef double area = 0.0, width, xm, lo, hi
    cdef Tri *tri = w.tri
    cdef Py_ssize_t ne = _events(w, m, cx0, cx1, cy0, cy1)
    if w.failed:
        return 0.0
    for k in range(ne - 1):
        width = w.ev[k + 1] - w.ev[k]
        if not width > 0:
            continue
        xm = 0.5 * (w.ev[k] + w.ev[k + 1])
        while nxt < m and tri[nxt].xmin < xm:
            w.act[n_act] = nxt
            n_act += 1
            nxt += 1
        n_iv = 0
        q = 0
        for a in range(n_act):
            b = w.act[a]
            if not tri[b].xmax > xm:
                continue  # ended before this slab: dropped from the active list
            w.act[q] = b
            q += 1
            _section(&tri[b], xm, &lo, &hi)
            lo = max(lo, cy0)
            hi = min(hi, cy1)
            if hi > lo:
                w.iv[n_iv].lo = lo
                w.iv[n_iv].hi = hi
                n_iv += 1
        n_act = q
        area += width * _union_length(w.iv, n_iv)
    return area


cdef void _load(Work *w, const double[:, :, ::1] tri, const int64_t[::1] entry_tri, Py_ssize_t s0,
                Py_ssize_t s1) noexcept nogil:
    # the cell's triangles into w.tri, with their boxes, sorted by xmin
    cdef Py_ssize_t p, k
    cdef int v
    cdef Tri *t
    for p in range(s0, s1):
        k = entry_tri[p]
        t = &w.tri[p - s0]
        for v in range(3):
            t.x[v] = tri[k, v, 0]
            t.y[v] = tri[k, v, 1]
        t.xmin = min(t.x[0], min(t.x[1], t.x[2]))
        t.xmax = max(t.x[0], max(t.x[1], t.x[2]))
        t.ymin = min(t.y[0], min(t.y[1], t.y[2]))
        t.ymax = max(t.y[0], max(t.y[1], t.y[2]))
    sort_small(w.tri, s1 - s0, sizeof(Tri), _cmp_tri, 16)


def _validate(tri, entry_tri, cell_start, cell_x, cell_y, origin, cell, box):
    cdef Py_ssize_t k = tri.shape[0], n_entries = entry_tri.shape[0], n_cells = cell_x.shape[0]
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (M, 3, 2)")
    if cell_start.shape[0] != n_cells + 1 or cell_y.shape[0] != n_cells:
        raise ValueError("cell arrays do not match")
    if origin.shape[0] != 2 or box.shape[0] != 4:
        raise ValueError("origin must have 2 values, box 4")
    values = np.concatenate([np.asarray(tri).ravel(), np.asarray(origin), np.asarray(box), [cell]])
    if not np.isfinite(values).all() or not cell > 0:
        raise ValueError("coordinates must be finite and the cell positive")
    start = np.asarray(cell_start)
    if n_cells and (start[0] < 0 or start[n_cells] > n_entries or (np.diff(start) < 0).any()):
        raise ValueError("cell_start is not a valid CSR offset array")
    entries = np.asarray(entry_tri)
    if n_entries and (entries.min() < 0 or entries.max() >= k):
        raise ValueError("entry_tri index out of range")


def cell_union_area(const double[:, :, ::1] tri, const int64_t[::1] entry_tri,
                    const int64_t[::1] cell_start, const int64_t[::1] cell_x, const int64_t[::1] cell_y,
                    const double[::1] origin, double cell, const double[::1] box):
    _validate(tri, entry_tri, cell_start, cell_x, cell_y, origin, cell, box)
    cdef Py_ssize_t g, m, n_cells = cell_x.shape[0]
    cdef double ox = origin[0], oy = origin[1], total = 0.0
    cdef double bx0 = box[0], by0 = box[1], bx1 = box[2], by1 = box[3]
    cdef double cx0, cx1, cy0, cy1
    cdef Work w
    w.tri = NULL
    w.iv = NULL
    w.act = NULL
    w.ev = NULL
    w.tri_cap = 0
    w.ev_cap = 0
    w.failed = False
    with nogil:
        for g in range(n_cells):
            m = cell_start[g + 1] - cell_start[g]
            if m <= 0:
                continue
            cx0 = max(ox + cell_x[g] * cell, bx0)
            cx1 = min(ox + (cell_x[g] + 1) * cell, bx1)
            cy0 = max(oy + cell_y[g] * cell, by0)
            cy1 = min(oy + (cell_y[g] + 1) * cell, by1)
            if not (cx1 > cx0 and cy1 > cy0):
                continue
            # events: 2 bounds, per triangle 3 vertices + 6 bound crossings (pairs' crossings grow it)
            if not _reserve(&w, m, 2 + 9 * m):
                break
            _load(&w, tri, entry_tri, cell_start[g], cell_start[g + 1])
            total += _cell_area(&w, m, cx0, cx1, cy0, cy1)
            if w.failed:
                break
    free(w.tri)
    free(w.iv)
    free(w.act)
    free(w.ev)
    if w.failed:
        raise MemoryError("uv coverage: union of a cell's triangles")
    return total
