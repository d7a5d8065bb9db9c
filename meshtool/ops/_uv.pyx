# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loop of uv-check: candidate pairs of overlapping UV triangles from a uniform grid.

numpy can express the grid (meshtool.ops.uv_overlap.grid_pairs does), but it has to materialize
~20 candidate pairs per triangle before it can filter them; this loop filters as it goes.

    grid_overlap_candidates(tri, area, group, cell_entry_box, cell_start, cell_x, cell_y, origin, cell)
        tri             (K, 3, 2) float64 triangles, either winding
        area            (K,) float64 their signed areas (the winding; 0: never a candidate)
        group           (K,) int64 pairs of one group (the same face) are skipped
        cell_entry_box  (E,) int64 boxes of the grid entries, sorted by cell
        cell_start      (G + 1,) int64 CSR offsets of each occupied cell's entries
        cell_x, cell_y  (G,) int64 integer coordinates of each occupied cell
        origin          (2,) float64, cell float: the grid (cell of x is floor((x - origin) / cell))
        -> (i, j) int64 arrays, i < j: pairs whose boxes overlap with positive area (each pair once,
           in the cell holding the lower-left corner of the boxes' intersection) and that no edge
           line of either triangle separates (exact orientation signs; shared corners count as on
           the line) -- i.e. pairs that may share interior, for the exact clipping that follows.
    big_box_candidates(tri, area, group, big)
        the same test for boxes too large for the grid: each big box against every other box
        (a big-big pair once).

Bounds safety: every entry index and offset is checked against the array sizes before use
(ValueError otherwise); output buffers grow by doubling.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport floor
from libc.stdint cimport int32_t, int64_t

from libc.stdlib cimport free, malloc, realloc

cnp.import_array()


cdef inline double _orient(double ax, double ay, double bx, double by, double px, double py) noexcept nogil:
    # a corner shared with the edge is exactly on it, whatever the compiler does with the products
    if (px == ax and py == ay) or (px == bx and py == by):
        return 0.0
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


cdef inline bint _separates(const double[:, :, ::1] tri, const double[::1] area, Py_ssize_t s,
                            Py_ssize_t t) noexcept nogil:
    # does an edge line of triangle s have all corners of t on its outer side or on it? (for a
    # clockwise s the outer side is the left one: the orientations are negated, exactly)
    cdef int e, f
    cdef double ax, ay, bx, by
    cdef double sign = 1.0 if area[s] > 0 else -1.0
    for e in range(3):
        f = (e + 1) % 3
        ax = tri[s, e, 0]
        ay = tri[s, e, 1]
        bx = tri[s, f, 0]
        by = tri[s, f, 1]
        if (sign * _orient(ax, ay, bx, by, tri[t, 0, 0], tri[t, 0, 1]) <= 0.0 and
                sign * _orient(ax, ay, bx, by, tri[t, 1, 0], tri[t, 1, 1]) <= 0.0 and
                sign * _orient(ax, ay, bx, by, tri[t, 2, 0], tri[t, 2, 1]) <= 0.0):
            return True
    return False


cdef struct PairBuffer:
    int64_t *i
    int64_t *j
    Py_ssize_t n
    Py_ssize_t cap
    bint failed


cdef inline void _push(PairBuffer *buf, int64_t a, int64_t b) noexcept nogil:
    cdef int64_t *ni
    cdef int64_t *nj
    if buf.failed:
        return
    if buf.n == buf.cap:
        ni = <int64_t *> realloc(buf.i, 2 * buf.cap * sizeof(int64_t))
        if ni == NULL:
            buf.failed = True
            return
        buf.i = ni
        nj = <int64_t *> realloc(buf.j, 2 * buf.cap * sizeof(int64_t))
        if nj == NULL:
            buf.failed = True
            return
        buf.j = nj
        buf.cap *= 2
    if a < b:
        buf.i[buf.n] = a
        buf.j[buf.n] = b
    else:
        buf.i[buf.n] = b
        buf.j[buf.n] = a
    buf.n += 1


cdef inline bint _boxes_overlap(const double[:, :, ::1] tri, Py_ssize_t a, Py_ssize_t b,
                                double *rx, double *ry) noexcept nogil:
    # strict overlap of the two bounding boxes; (rx, ry) = lower-left corner of their intersection
    cdef double alo_x = min(tri[a, 0, 0], min(tri[a, 1, 0], tri[a, 2, 0]))
    cdef double ahi_x = max(tri[a, 0, 0], max(tri[a, 1, 0], tri[a, 2, 0]))
    cdef double blo_x = min(tri[b, 0, 0], min(tri[b, 1, 0], tri[b, 2, 0]))
    cdef double bhi_x = max(tri[b, 0, 0], max(tri[b, 1, 0], tri[b, 2, 0]))
    if not (alo_x < bhi_x and blo_x < ahi_x):
        return False
    cdef double alo_y = min(tri[a, 0, 1], min(tri[a, 1, 1], tri[a, 2, 1]))
    cdef double ahi_y = max(tri[a, 0, 1], max(tri[a, 1, 1], tri[a, 2, 1]))
    cdef double blo_y = min(tri[b, 0, 1], min(tri[b, 1, 1], tri[b, 2, 1]))
    cdef double bhi_y = max(tri[b, 0, 1], max(tri[b, 1, 1], tri[b, 2, 1]))
    if not (alo_y < bhi_y and blo_y < ahi_y):
        return False
    rx[0] = max(alo_x, blo_x)
    ry[0] = max(alo_y, blo_y)
    return True


cdef object _take(PairBuffer *buf):
    if buf.failed:
        free(buf.i)
        free(buf.j)
        raise MemoryError("uv overlap candidates")
    out_i = np.empty(buf.n, dtype=np.int64)
    out_j = np.empty(buf.n, dtype=np.int64)
    cdef int64_t[::1] oi = out_i
    cdef int64_t[::1] oj = out_j
    cdef Py_ssize_t k
    for k in range(buf.n):
        oi[k] = buf.i[k]
        oj[k] = buf.j[k]
    free(buf.i)
    free(buf.j)
    return out_i, out_j


cdef int _init(PairBuffer *buf) except -1:
    buf.cap = 1024
    buf.n = 0
    buf.failed = False
    buf.i = <int64_t *> malloc(buf.cap * sizeof(int64_t))
    buf.j = <int64_t *> malloc(buf.cap * sizeof(int64_t))
    if buf.i == NULL or buf.j == NULL:
        free(buf.i)
        free(buf.j)
        raise MemoryError("uv overlap candidates")
    return 0


def grid_overlap_candidates(const double[:, :, ::1] tri, const double[::1] area, const int64_t[::1] group,
                            const int64_t[::1] cell_entry_box, const int64_t[::1] cell_start,
                            const int64_t[::1] cell_x, const int64_t[::1] cell_y,
                            const double[::1] origin, double cell):
    cdef Py_ssize_t k = tri.shape[0], n_entries = cell_entry_box.shape[0]
    cdef Py_ssize_t n_cells = cell_x.shape[0]
    cdef Py_ssize_t g, p, q, a, b, s0, s1
    cdef double rx, ry, ox, oy
    cdef PairBuffer buf
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (K, 3, 2)")
    if group.shape[0] != k or area.shape[0] != k:
        raise ValueError("group and area must have one entry per triangle")
    if cell_start.shape[0] != n_cells + 1 or cell_y.shape[0] != n_cells or origin.shape[0] != 2:
        raise ValueError("cell arrays do not match")
    if not cell > 0:
        raise ValueError("cell must be positive")
    for g in range(n_cells):
        if cell_start[g] < 0 or cell_start[g] > cell_start[g + 1] or cell_start[g + 1] > n_entries:
            raise ValueError("cell_start is not a valid CSR offset array")
    for p in range(n_entries):
        if cell_entry_box[p] < 0 or cell_entry_box[p] >= k:
            raise ValueError("cell_entry_box index out of range")
    ox = origin[0]
    oy = origin[1]
    _init(&buf)
    with nogil:
        for g in range(n_cells):
            s0 = cell_start[g]
            s1 = cell_start[g + 1]
            for p in range(s0, s1):
                a = cell_entry_box[p]
                if area[a] == 0.0:
                    continue
                for q in range(p + 1, s1):
                    b = cell_entry_box[q]
                    if group[a] == group[b] or area[b] == 0.0:
                        continue
                    if not _boxes_overlap(tri, a, b, &rx, &ry):
                        continue
                    # the pair belongs to the cell of the intersection's lower-left corner only
                    if <int64_t> floor((rx - ox) / cell) != cell_x[g] or \
                            <int64_t> floor((ry - oy) / cell) != cell_y[g]:
                        continue
                    if _separates(tri, area, a, b) or _separates(tri, area, b, a):
                        continue
                    _push(&buf, a, b)
    return _take(&buf)


def big_box_candidates(const double[:, :, ::1] tri, const double[::1] area, const int64_t[::1] group,
                       const int64_t[::1] big):
    cdef Py_ssize_t k = tri.shape[0], n_big = big.shape[0]
    cdef Py_ssize_t m, a, b
    cdef double rx, ry
    cdef PairBuffer buf
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (K, 3, 2)")
    if group.shape[0] != k or area.shape[0] != k:
        raise ValueError("group and area must have one entry per triangle")
    is_big_arr = np.zeros(k, dtype=np.uint8)
    cdef unsigned char[::1] is_big = is_big_arr
    for m in range(n_big):
        if big[m] < 0 or big[m] >= k:
            raise ValueError("big index out of range")
        is_big[big[m]] = 1
    _init(&buf)
    with nogil:
        for m in range(n_big):
            a = big[m]
            if area[a] == 0.0:
                continue
            for b in range(k):
                if b == a or (is_big[b] and b < a) or group[a] == group[b] or area[b] == 0.0:
                    continue
                if not _boxes_overlap(tri, a, b, &rx, &ry):
                    continue
                if _separates(tri, area, a, b) or _separates(tri, area, b, a):
                    continue
                _push(&buf, a, b)
    return _take(&buf)


cdef Py_ssize_t _count_cells(const double[:, ::1] lo, const double[:, ::1] hi, double ox, double oy,
                             double cell, const unsigned char[::1] skip, Py_ssize_t nx, Py_ssize_t ny,
                             int32_t[:, ::1] c0, int64_t[::1] count) noexcept nogil:
    """Each box's first cell into c0, the boxes of each cell counted into count; the number of
    entries, or -1 when a box's cells are not inside the grid."""
    cdef Py_ssize_t b, x, y, total = 0
    cdef int64_t x0, y0, x1, y1
    for b in range(lo.shape[0]):
        if skip[b]:
            continue
        x0 = <int64_t> floor((lo[b, 0] - ox) / cell)
        y0 = <int64_t> floor((lo[b, 1] - oy) / cell)
        x1 = <int64_t> floor((hi[b, 0] - ox) / cell)
        y1 = <int64_t> floor((hi[b, 1] - oy) / cell)
        if x0 < 0 or y0 < 0 or x1 >= nx or y1 >= ny or x0 > x1 or y0 > y1:
            return -1
        c0[b, 0] = <int32_t> x0
        c0[b, 1] = <int32_t> y0
        for x in range(x0, x1 + 1):
            for y in range(y0, y1 + 1):
                count[x * ny + y] += 1
        total += (x1 - x0 + 1) * (y1 - y0 + 1)
    return total


cdef void _fill_cells(const double[:, ::1] hi, double ox, double oy, double cell,
                      const unsigned char[::1] skip, Py_ssize_t ny, const int32_t[:, ::1] c0,
                      int64_t[::1] start, Py_ssize_t total, int32_t[::1] entry) noexcept nogil:
    """The counts in start turned into each cell's start, the boxes filled backwards into the
    cells' ends so that each cell lists its boxes in ascending order (no per-cell cursors)."""
    cdef Py_ssize_t b, x, y, g, n_cells = start.shape[0] - 1
    cdef int64_t x1, y1
    for g in range(1, n_cells):
        start[g] += start[g - 1]
    start[n_cells] = total
    for b in range(hi.shape[0] - 1, -1, -1):
        if skip[b]:
            continue
        x1 = <int64_t> floor((hi[b, 0] - ox) / cell)
        y1 = <int64_t> floor((hi[b, 1] - oy) / cell)
        for x in range(c0[b, 0], x1 + 1):
            for y in range(c0[b, 1], y1 + 1):
                g = x * ny + y
                start[g] -= 1
                entry[start[g]] = <int32_t> b


cdef void _cell_pairs(const double[:, :, ::1] tri, const double[::1] area, const int64_t[::1] group,
                      const double[:, ::1] lo, const double[:, ::1] hi, Py_ssize_t ny,
                      const int32_t[:, ::1] c0, const int64_t[::1] start,
                      const int32_t[::1] entry, PairBuffer* buf) noexcept nogil:
    """The candidate pairs of every cell into buf: triangles of different groups, neither of zero
    area, whose boxes overlap strictly, reported in the cell of their intersection's lower-left
    corner, and that no edge of either separates."""
    cdef Py_ssize_t g, x, y, p, q, a, e, s0, s1
    for g in range(start.shape[0] - 1):
        s0 = start[g]
        s1 = start[g + 1]
        if s1 - s0 < 2:
            continue
        x = g // ny
        y = g % ny
        for p in range(s0, s1):
            a = entry[p]
            if area[a] == 0.0:
                continue
            for q in range(p + 1, s1):
                e = entry[q]
                if group[a] == group[e] or area[e] == 0.0:
                    continue
                if not (lo[a, 0] < hi[e, 0] and lo[e, 0] < hi[a, 0] and
                        lo[a, 1] < hi[e, 1] and lo[e, 1] < hi[a, 1]):
                    continue
                if max(c0[a, 0], c0[e, 0]) != x or max(c0[a, 1], c0[e, 1]) != y:
                    continue
                if _separates(tri, area, a, e) or _separates(tri, area, e, a):
                    continue
                _push(buf, a, e)


def dense_grid_candidates(const double[:, :, ::1] tri, const double[::1] area, const int64_t[::1] group,
                          const double[:, ::1] lo, const double[:, ::1] hi, const double[::1] origin,
                          double cell, const unsigned char[::1] skip, Py_ssize_t nx, Py_ssize_t ny):
    """grid_overlap_candidates on a dense nx x ny grid built here by counting sort.

    lo, hi  (K, 2) float64 the triangles' bounding boxes (overlap.boxes)
    origin (2,), cell  the grid: a box spans the cells floor((lo - origin) / cell) to
            floor((hi - origin) / cell) (as overlap.grid_layout; inside the nx x ny grid, checked)
    skip    (K,) uint8 boxes left out of the grid (the big ones)

    A pair is reported in the cell of the lower-left corner of the two boxes' intersection:
    floor is monotonic, so that cell is (max of the first cells' x, max of their y), exactly.
    The first cells are kept as int32 and the entries (box ids) as int32, filled backwards into
    the cells' ends so that each cell lists its boxes in ascending order (no per-cell cursors).
    """
    cdef Py_ssize_t k = tri.shape[0], total
    cdef PairBuffer buf
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (K, 3, 2)")
    if group.shape[0] != k or area.shape[0] != k or skip.shape[0] != k or lo.shape[0] != k or hi.shape[0] != k:
        raise ValueError("per-triangle arrays must have one row per triangle")
    if lo.shape[1] != 2 or hi.shape[1] != 2 or origin.shape[0] != 2:
        raise ValueError("lo, hi must have shape (K, 2), origin (2,)")
    if nx < 1 or ny < 1 or nx > (1 << 31) or ny > (1 << 31) or k >= 2147483647:
        raise ValueError("bad grid size")
    if not cell > 0:
        raise ValueError("cell must be positive")
    c0_arr = np.empty((max(k, 1), 2), dtype=np.int32)
    start_arr = np.zeros(nx * ny + 1, dtype=np.int64)  # counts, then each cell's end, then its start
    cdef int32_t[:, ::1] c0 = c0_arr
    cdef int64_t[::1] start = start_arr
    with nogil:
        total = _count_cells(lo, hi, origin[0], origin[1], cell, skip, nx, ny, c0, start)
    if total < 0:
        raise ValueError("box cell range outside the grid")
    entry_arr = np.empty(max(total, 1), dtype=np.int32)
    cdef int32_t[::1] entry = entry_arr
    _init(&buf)
    with nogil:
        _fill_cells(hi, origin[0], origin[1], cell, skip, ny, c0, start, total, entry)
        _cell_pairs(tri, area, group, lo, hi, ny, c0, start, entry, &buf)
    return _take(&buf)
