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
from libc.stdint cimport int64_t, uint64_t

from meshtool.core._hashing cimport mix64
from meshtool.core._union_find cimport uf_find, uf_union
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


def dense_grid_candidates(const double[:, :, ::1] tri, const double[::1] area, const int64_t[::1] group,
                          const double[:, ::1] lo, const double[:, ::1] hi,
                          const int64_t[:, ::1] c0, const int64_t[:, ::1] c1,
                          const unsigned char[::1] skip, Py_ssize_t nx, Py_ssize_t ny):
    """grid_overlap_candidates on a dense nx x ny grid built here by counting sort.

    lo, hi  (K, 2) float64 the triangles' bounding boxes (overlap.boxes)
    c0, c1  (K, 2) int64 first and last cell of each box, floor((lo - origin) / cell) and
            floor((hi - origin) / cell) (0 <= c0 <= c1 < (nx, ny) checked)
    skip    (K,) uint8 boxes left out of the grid (the big ones)

    A pair is reported in the cell of the lower-left corner of the two boxes' intersection:
    floor is monotonic, so that cell is (max of the c0 x's, max of the c0 y's), exactly.
    """
    cdef Py_ssize_t k = tri.shape[0]
    cdef Py_ssize_t b, x, y, g, p, q, a, e, s0, s1, n_cells, total = 0
    cdef PairBuffer buf
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (K, 3, 2)")
    if group.shape[0] != k or area.shape[0] != k or c0.shape[0] != k or c1.shape[0] != k or skip.shape[0] != k \
            or lo.shape[0] != k or hi.shape[0] != k:
        raise ValueError("per-triangle arrays must have one row per triangle")
    if c0.shape[1] != 2 or c1.shape[1] != 2 or lo.shape[1] != 2 or hi.shape[1] != 2:
        raise ValueError("lo, hi, c0, c1 must have shape (K, 2)")
    if nx < 1 or ny < 1 or nx > (1 << 31) or ny > (1 << 31):
        raise ValueError("bad grid size")
    n_cells = nx * ny
    for b in range(k):
        if skip[b]:
            continue
        if c0[b, 0] < 0 or c0[b, 1] < 0 or c1[b, 0] >= nx or c1[b, 1] >= ny or \
                c0[b, 0] > c1[b, 0] or c0[b, 1] > c1[b, 1]:
            raise ValueError("box cell range outside the grid")
        total += (c1[b, 0] - c0[b, 0] + 1) * (c1[b, 1] - c0[b, 1] + 1)
    start_arr = np.zeros(n_cells + 1, dtype=np.int64)
    fill_arr = np.zeros(n_cells, dtype=np.int64)
    entry_arr = np.empty(max(total, 1), dtype=np.int64)
    cdef int64_t[::1] start = start_arr
    cdef int64_t[::1] fill = fill_arr
    cdef int64_t[::1] entry = entry_arr
    _init(&buf)
    with nogil:
        for b in range(k):
            if skip[b]:
                continue
            for x in range(c0[b, 0], c1[b, 0] + 1):
                for y in range(c0[b, 1], c1[b, 1] + 1):
                    start[x * ny + y + 1] += 1
        for g in range(n_cells):
            start[g + 1] += start[g]
        for b in range(k):
            if skip[b]:
                continue
            for x in range(c0[b, 0], c1[b, 0] + 1):
                for y in range(c0[b, 1], c1[b, 1] + 1):
                    g = x * ny + y
                    entry[start[g] + fill[g]] = b
                    fill[g] += 1
        for g in range(n_cells):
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
                    # strict overlap of the boxes, reported in the cell of their intersection's corner
                    if not (lo[a, 0] < hi[e, 0] and lo[e, 0] < hi[a, 0] and
                            lo[a, 1] < hi[e, 1] and lo[e, 1] < hi[a, 1]):
                        continue
                    if max(c0[a, 0], c0[e, 0]) != x or max(c0[a, 1], c0[e, 1]) != y:
                        continue
                    if _separates(tri, area, a, e) or _separates(tri, area, e, a):
                        continue
                    _push(&buf, a, e)
    return _take(&buf)


cdef int64_t CHAIN_LIMIT = 64


def uv_edge_topology(const int64_t[::1] corner_pos, const int64_t[::1] corner_uv,
                     const int64_t[::1] corner_next, const int64_t[::1] corner_face,
                     const unsigned char[::1] use_corner, Py_ssize_t n_faces):
    """Half-edges of the UV faces grouped by 3D edge and by UV pair; islands by union-find over
    shared wedges (corners with the same welded position and the same welded UV).

    corner_pos   (C,) int64 welded position id of each corner
    corner_uv    (C,) int64 welded UV id of each corner
    corner_next  (C,) int64 next corner of the same face
    corner_face  (C,) int64 face of each corner
    use_corner   (C,) uint8 1 for corners of UV faces (the others are ignored)
    n_faces      F
    -> he_corner (H,) int64   corners owning a half-edge (UV face, two different welded positions)
       he_interior (H,) bool  another half-edge has the same 3D edge and the same UV pair
       seam_he (Hs,) int64    the half-edges (index into he_*) whose 3D edge is a seam, in order
       seam_of (Hs,) int64    the seam number of each
       seam_first (S,) int64  index into he_* of the first half-edge of each seam edge
       n_islands, face_island (F,) int64  faces joined through shared wedges, numbered by
                              their lowest face; -1 for faces with no UV corner
    A 3D edge is a seam when its half-edges carry two or more distinct UV pairs.
    """
    cdef Py_ssize_t n = corner_pos.shape[0]
    cdef Py_ssize_t c, h, n_he = 0, size = 16, e, g, n_edges = 0, n_groups = 0, n_seams = 0
    cdef int64_t a, b, ua, ub, lo, hi, ulo, uhi, f, r1
    cdef uint64_t mask, slot
    if corner_uv.shape[0] != n or corner_next.shape[0] != n or corner_face.shape[0] != n or \
            use_corner.shape[0] != n:
        raise ValueError("corner arrays must all have one entry per corner")
    if n_faces < 0:
        raise ValueError("n_faces must be >= 0")
    for c in range(n):
        if corner_next[c] < 0 or corner_next[c] >= n:
            raise ValueError("corner_next index out of range")
        if corner_face[c] < 0 or corner_face[c] >= n_faces:
            raise ValueError("corner_face index out of range")
    while size < n + n // 4 + 1:  # never full: there are at most n edges
        size *= 2
    mask = <uint64_t>(size - 1)
    # per edge / per UV group tables, filled when an edge or group is created (np.empty: no
    # page is touched before it is needed)
    # how many half-edges start at each (smaller) welded position: small -> chains, huge -> hash
    n_pos = 1
    for c in range(n):
        if corner_pos[c] < 0:
            raise ValueError("corner_pos must be >= 0")
        if corner_pos[c] + 1 > n_pos:
            n_pos = corner_pos[c] + 1
    if n_pos > 4 * n + 16:
        raise ValueError("corner_pos ids must be compact (welded ids)")
    vertex_degree_arr = np.zeros(n_pos, dtype=np.int64)
    head_arr = np.full(n_pos, -1, dtype=np.int64)
    edge_next_arr = np.empty(max(n, 1), dtype=np.int64)
    cdef int64_t[::1] vertex_degree = vertex_degree_arr
    cdef int64_t[::1] head = head_arr
    cdef int64_t[::1] edge_next = edge_next_arr
    cdef bint need_table = False
    with nogil:
        for c in range(n):
            if use_corner[c]:
                a = corner_pos[c]
                b = corner_pos[corner_next[c]]
                if a != b:
                    lo = a if a < b else b
                    vertex_degree[lo] += 1
                    if vertex_degree[lo] > CHAIN_LIMIT:
                        need_table = True
    if not need_table:
        size = 1
        mask = 0
    table_arr = np.full(size, -1, dtype=np.int64)        # slot -> edge (only for huge degrees)
    # edge -> smaller welded position: only hashed edges compare it (a chain is one position's)
    edge_lo_arr = np.empty(max(n, 1) if need_table else 1, dtype=np.int64)
    edge_hi_arr = np.empty(max(n, 1), dtype=np.int64)
    edge_group_arr = np.empty(max(n, 1), dtype=np.int64)  # edge -> its first UV group
    group_ulo_arr = np.empty(max(n, 1), dtype=np.int64)
    group_uhi_arr = np.empty(max(n, 1), dtype=np.int64)
    group_next_arr = np.empty(max(n, 1), dtype=np.int64)
    group_count_arr = np.empty(max(n, 1), dtype=np.int64)
    he_corner_arr = np.empty(n, dtype=np.int64)
    he_edge_arr = np.empty(n, dtype=np.int64)
    he_group_arr = np.empty(n, dtype=np.int64)
    parent_arr = np.arange(max(n_faces, 1), dtype=np.int64)
    face_island_arr = np.full(n_faces, -1, dtype=np.int64)
    root_label_arr = np.full(max(n_faces, 1), -1, dtype=np.int64)
    has_uv_arr = np.zeros(max(n_faces, 1), dtype=np.uint8)
    cdef int64_t[::1] table = table_arr
    cdef int64_t[::1] edge_lo = edge_lo_arr
    cdef int64_t[::1] edge_hi = edge_hi_arr
    cdef int64_t[::1] edge_group = edge_group_arr
    cdef int64_t[::1] group_ulo = group_ulo_arr
    cdef int64_t[::1] group_uhi = group_uhi_arr
    cdef int64_t[::1] group_next = group_next_arr
    cdef int64_t[::1] group_count = group_count_arr
    cdef int64_t[::1] he_corner = he_corner_arr
    cdef int64_t[::1] he_edge = he_edge_arr
    cdef int64_t[::1] he_group = he_group_arr
    cdef int64_t[::1] parent = parent_arr
    cdef int64_t* pp = &parent[0]
    cdef int64_t[::1] face_island = face_island_arr
    cdef int64_t[::1] root_label = root_label_arr
    cdef unsigned char[::1] has_uv = has_uv_arr
    cdef int64_t n_islands = 0, last
    # wedges (position, UV) for the islands: chained per vertex, hashed for vertices with more
    # than CHAIN_LIMIT corners (the table is allocated only if there is such a vertex)
    cdef Py_ssize_t wsize = 16, n_wedges = 0, w
    while wsize < n + n // 4 + 1:
        wsize *= 2
    corners_at_arr = np.zeros(n_pos, dtype=np.int64)
    cdef int64_t[::1] corners_at = corners_at_arr
    cdef bint need_wedge_table = False
    with nogil:
        for c in range(n):
            if use_corner[c]:
                corners_at[corner_pos[c]] += 1
                if corners_at[corner_pos[c]] > CHAIN_LIMIT:
                    need_wedge_table = True
    wedge_table_arr = np.full(wsize if need_wedge_table else 1, -1, dtype=np.int64)
    cdef uint64_t wmask = <uint64_t>(wedge_table_arr.shape[0] - 1)
    wedge_head_arr = np.full(n_pos, -1, dtype=np.int64)
    wedge_pos_arr = np.empty(max(n, 1) if need_wedge_table else 1, dtype=np.int64)  # hashed wedges only
    wedge_uv_arr = np.empty(max(n, 1), dtype=np.int64)
    wedge_face_arr = np.empty(max(n, 1), dtype=np.int64)
    wedge_next_arr = np.empty(max(n, 1), dtype=np.int64)
    cdef int64_t[::1] wedge_head = wedge_head_arr
    cdef int64_t[::1] wedge_pos = wedge_pos_arr
    cdef int64_t[::1] wedge_uv = wedge_uv_arr
    cdef int64_t[::1] wedge_face = wedge_face_arr
    cdef int64_t[::1] wedge_next = wedge_next_arr
    cdef int64_t[::1] wedge_table = wedge_table_arr
    with nogil:
        for c in range(n):
            if not use_corner[c]:
                continue
            has_uv[corner_face[c]] = 1
            a = corner_pos[c]
            b = corner_pos[corner_next[c]]
            if a == b:
                continue
            ua = corner_uv[c]
            ub = corner_uv[corner_next[c]]
            if a < b:
                lo = a
                hi = b
                ulo = ua
                uhi = ub
            else:
                lo = b
                hi = a
                ulo = ub
                uhi = ua
            if vertex_degree[lo] <= CHAIN_LIMIT:
                # the edges of a vertex of small degree: a short chain from head[lo] (vertex ids
                # are local in a mesh, so this stays in cache, unlike a hash table)
                e = head[lo]
                while e >= 0 and edge_hi[e] != hi:
                    e = edge_next[e]
                if e < 0:
                    e = n_edges
                    n_edges += 1
                    edge_hi[e] = hi
                    edge_group[e] = -1
                    edge_next[e] = head[lo]
                    head[lo] = e
            else:  # a vertex of huge degree (a fan's centre): its edges go through the hash table
                slot = mix64(mix64(<uint64_t>lo ^ <uint64_t>0x9E3779B97F4A7C15) ^ <uint64_t>hi) & mask
                while True:
                    e = table[slot]
                    if e < 0:
                        e = n_edges
                        n_edges += 1
                        table[slot] = e
                        edge_lo[e] = lo
                        edge_hi[e] = hi
                        edge_group[e] = -1
                        break
                    if edge_lo[e] == lo and edge_hi[e] == hi:
                        break
                    slot = (slot + 1) & mask
            h = n_he
            n_he += 1
            he_corner[h] = c
            he_edge[h] = e
            # the UV group of this side: an existing one with the same UV pair, or a new one
            g = edge_group[e]
            last = -1
            while g >= 0:
                if group_ulo[g] == ulo and group_uhi[g] == uhi:
                    break
                last = g
                g = group_next[g]
            if g < 0:
                g = n_groups
                n_groups += 1
                group_ulo[g] = ulo
                group_uhi[g] = uhi
                group_next[g] = -1
                group_count[g] = 0
                if last < 0:
                    edge_group[e] = g
                else:
                    group_next[last] = g
            group_count[g] += 1
            he_group[h] = g
        # islands: faces sharing a wedge (the same welded position with the same welded UV) join.
        # A vertex's wedges form a short chain (a vertex has few corners); a vertex with more than
        # CHAIN_LIMIT corners (a fan's centre) keeps its wedges in the hash table instead.
        for c in range(n):
            if not use_corner[c]:
                continue
            a = corner_pos[c]
            ua = corner_uv[c]
            if corners_at[a] <= CHAIN_LIMIT:
                w = wedge_head[a]
                while w >= 0 and wedge_uv[w] != ua:
                    w = wedge_next[w]
                if w < 0:
                    w = n_wedges
                    n_wedges += 1
                    wedge_uv[w] = ua
                    wedge_face[w] = corner_face[c]
                    wedge_next[w] = wedge_head[a]
                    wedge_head[a] = w
                    continue
            else:
                slot = mix64(mix64(<uint64_t>a ^ <uint64_t>0x2545F4914F6CDD1D) ^ <uint64_t>ua) & wmask
                while True:
                    w = wedge_table[slot]
                    if w < 0 or (wedge_pos[w] == a and wedge_uv[w] == ua):
                        break
                    slot = (slot + 1) & wmask
                if w < 0:
                    w = n_wedges
                    n_wedges += 1
                    wedge_uv[w] = ua
                    wedge_pos[w] = a
                    wedge_face[w] = corner_face[c]
                    wedge_table[slot] = w
                    continue
            uf_union(pp, corner_face[c], wedge_face[w])
        # islands numbered by their lowest face
        for c in range(n_faces):
            if not has_uv[c]:
                continue
            r1 = uf_find(pp, <int64_t>c)
            if root_label[r1] < 0:
                root_label[r1] = n_islands
                n_islands += 1
            face_island[c] = root_label[r1]
    he_interior_arr = np.empty(n_he, dtype=bool)
    seam_he_arr = np.empty(n_he, dtype=np.int64)  # np.empty: only the pages used are touched
    seam_of_arr = np.empty(n_he, dtype=np.int64)
    seam_of_edge_arr = np.full(max(n_edges, 1), -1, dtype=np.int64)  # only the edges that exist
    seam_first_arr = np.empty(n_edges, dtype=np.int64)
    cdef unsigned char[::1] he_interior = he_interior_arr.view(np.uint8)
    cdef int64_t[::1] seam_he = seam_he_arr
    cdef int64_t[::1] seam_of = seam_of_arr
    cdef int64_t[::1] seam_of_edge = seam_of_edge_arr
    cdef int64_t[::1] seam_first = seam_first_arr
    cdef Py_ssize_t n_seam_he = 0
    with nogil:
        for h in range(n_he):
            he_interior[h] = group_count[he_group[h]] >= 2
            e = he_edge[h]
            if group_next[edge_group[e]] >= 0:  # two or more UV groups: a seam
                if seam_of_edge[e] < 0:
                    seam_of_edge[e] = n_seams
                    seam_first[n_seams] = h
                    n_seams += 1
                seam_he[n_seam_he] = h
                seam_of[n_seam_he] = seam_of_edge[e]
                n_seam_he += 1
    return (he_corner_arr if n_he == n else he_corner_arr[:n_he].copy(), he_interior_arr,
            seam_he_arr[:n_seam_he].copy(), seam_of_arr[:n_seam_he].copy(), seam_first_arr[:n_seams].copy(),
            int(n_islands), face_island_arr)
