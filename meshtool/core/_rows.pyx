# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loops of welding: exact row deduplication and greedy radius clustering by spatial hashing.

Both number their clusters in first-occurrence order, so the same input always gives the same
output order. Neither can be written as whole-array numpy (a hash table is a sequential loop).

    unique_rows_first(X)             X  (n, k) float64 C-contiguous
        -> inverse (n,) int64        cluster of each row, clusters numbered by first occurrence
           first   (U,) int64        the row that opened each cluster
    weld_greedy(X, radius, group)    X  (n, d) float64, d <= 4; radius > 0; group (n,) int64
        -> inverse (n,), first (U,)  as above: row i joins the earliest-opened cluster whose first
                                     row is within `radius` (Euclidean, <=) and has the same group;
                                     if there is none it opens a new cluster. Cells are 2 radius
                                     wide; each row looks at the 2**d cells (3 along an axis where
                                     it sits within rounding error of its cell's middle) that can
                                     hold a point within the radius

Bounds safety: every index comes from the loop counters or the tables allocated here; a cell
coordinate beyond +-2**61 (a huge coordinate or a tiny radius) is never cast to int64: such a
point is keyed by its own bits instead (see _far_key), so nothing overflows and nothing turns
quadratic.
"""

import numpy as np

cimport numpy as cnp
from libc.float cimport DBL_EPSILON
from libc.math cimport INFINITY, fabs, floor
from libc.string cimport memcpy
from libc.stdint cimport int32_t, int64_t, uint32_t, uint64_t

from meshtool.core._hashing cimport MESHTOOL_PREFETCH, mix64

cnp.import_array()

cdef double CELL_LIMIT = 2305843009213693952.0  # 2**61
DEF AHEAD = 8  # unique_rows_first prefetches the slot of the row this far ahead (< 16)


cdef inline uint64_t _bits(double x) noexcept nogil:
    # +0.0 turns -0.0 into +0.0, so the two zeros (equal as numbers) hash alike
    cdef double y = x + 0.0
    cdef uint64_t bits
    memcpy(&bits, &y, 8)  # not a pointer cast: that breaks strict aliasing under -O3
    return bits


cdef inline Py_ssize_t _table_size(Py_ssize_t n) except -1:
    # the hash tables hold 32-bit slots (half the memory traffic of int64: the tables are the cost)
    if n >= 2147483647:
        raise ValueError("more than 2**31 - 1 rows: too many to weld in one table")
    cdef Py_ssize_t size = 16
    while size < 2 * n:
        size *= 2
    return size


cdef inline uint64_t _row_hash(const double[:, ::1] X, Py_ssize_t i, Py_ssize_t k) noexcept nogil:
    cdef uint64_t h = <uint64_t>0x9E3779B97F4A7C15
    cdef Py_ssize_t j
    for j in range(k):
        h = mix64(h ^ _bits(X[i, j]))
    return h


def unique_rows_first(const double[:, ::1] X):
    # A slot holds (tag << cbits) | (cluster + 1), 0 when empty: the tag (high hash bits, as many
    # as the cluster id leaves free) rules out most other rows without reading them (first[] and
    # X[] are random accesses once the table outgrows the cache). The slot of the row AHEAD rows
    # on is prefetched, so the table's cache misses overlap instead of queueing one by one.
    cdef Py_ssize_t n = X.shape[0], k = X.shape[1]
    cdef Py_ssize_t size = _table_size(n)
    cdef uint64_t mask = <uint64_t>(size - 1)
    cdef int cbits = 1
    while (<int64_t>1 << cbits) <= n:  # cluster + 1 <= n fits in cbits bits (n < 2**31: <= 31)
        cbits += 1
    cdef uint64_t cmask = (<uint64_t>1 << cbits) - 1
    cdef uint64_t tmask = (<uint64_t>1 << (32 - cbits)) - 1
    table_arr = np.zeros(size, dtype=np.uint32)
    inverse_arr = np.empty(n, dtype=np.int64)
    first_arr = np.empty(n, dtype=np.int64)
    cdef uint32_t[::1] table = table_arr
    cdef int64_t[::1] inverse = inverse_arr
    cdef int64_t[::1] first = first_arr
    cdef Py_ssize_t i, j, r, count = 0
    cdef uint64_t h, slot, tag, v
    cdef uint64_t ring[16]
    cdef int64_t cluster
    cdef bint same
    with nogil:
        for i in range(min(AHEAD, n)):
            ring[i & 15] = _row_hash(X, i, k)
            MESHTOOL_PREFETCH(&table[ring[i & 15] & mask])
        for i in range(n):
            h = ring[i & 15]
            if i + AHEAD < n:
                ring[(i + AHEAD) & 15] = _row_hash(X, i + AHEAD, k)
                MESHTOOL_PREFETCH(&table[ring[(i + AHEAD) & 15] & mask])
            tag = (h >> 40) & tmask
            slot = h & mask
            while True:
                v = table[slot]
                if v == 0:
                    table[slot] = <uint32_t>((tag << cbits) | <uint64_t>(count + 1))
                    first[count] = i
                    inverse[i] = count
                    count += 1
                    break
                if (v >> cbits) == tag:
                    cluster = <int64_t>(v & cmask) - 1
                    r = first[cluster]
                    same = True
                    for j in range(k):
                        if X[r, j] != X[i, j]:
                            same = False
                            break
                    if same:
                        inverse[i] = cluster
                        break
                slot = (slot + 1) & mask
    return inverse_arr, first_arr[:count].copy()


cdef inline int64_t _far_key(double x) noexcept nogil:
    # |x| / (2 radius) >= 2**61 (or NaN): the spacing of float64 numbers near x is >= 2**10 radius, so
    # only a coordinate equal to x can be within the radius, also across the 2**61 boundary. Key
    # the cell by x's own bits, in a range (|key| >= 2**62) that no regular cell uses: a single
    # clamped cell for all far points would make the search quadratic.
    cdef int64_t low = <int64_t>(_bits(x) & <uint64_t>0x1FFFFFFFFFFFFFFF)
    cdef int64_t key = <int64_t>4611686018427387904 + low  # 2**62 + low < 2**63 - 1
    return -key if x < 0 else key


cdef inline uint64_t _cell_hash(const int64_t* key, Py_ssize_t m) noexcept nogil:
    cdef uint64_t h = <uint64_t>0x9E3779B97F4A7C15
    cdef Py_ssize_t j
    for j in range(m):
        h = mix64(h ^ <uint64_t>key[j])
    return h


cdef inline int64_t _find_cell(const int32_t[::1] table, const int64_t[:, ::1] cell_key,
                               const int64_t* key, Py_ssize_t m, uint64_t mask,
                               uint64_t* slot_out) noexcept nogil:
    """The cell id whose key is `key` (m numbers), or -1; *slot_out: its slot (or the free slot
    where it belongs), by linear probing of the open-addressing table."""
    cdef uint64_t slot = _cell_hash(key, m) & mask
    cdef Py_ssize_t j
    cdef bint same
    while table[slot] >= 0:
        same = True
        for j in range(m):
            if cell_key[table[slot], j] != key[j]:
                same = False
                break
        if same:
            slot_out[0] = slot
            return table[slot]
        slot = (slot + 1) & mask
    slot_out[0] = slot
    return -1


def weld_greedy(const double[:, ::1] X, double radius, const int64_t[::1] group):
    cdef Py_ssize_t n = X.shape[0], d = X.shape[1]
    if d < 1 or d > 4:
        raise ValueError("weld_greedy: 1 to 4 columns expected")
    if group.shape[0] != n:
        raise ValueError("weld_greedy: group must have one entry per row")
    if not radius > 0:
        raise ValueError("weld_greedy: radius must be positive")
    cdef Py_ssize_t m = d + 1  # cell key: d cell coordinates and the group
    cdef Py_ssize_t size = _table_size(n)
    cdef uint64_t mask = <uint64_t>(size - 1)
    table_arr = np.full(size, -1, dtype=np.int32)          # slot -> cell id
    cell_key_arr = np.zeros((max(n, 1), m), dtype=np.int64)  # cell id -> key
    cell_head_arr = np.full(max(n, 1), -1, dtype=np.int64)   # cell id -> newest cluster in it
    next_arr = np.full(max(n, 1), -1, dtype=np.int64)        # cluster -> older cluster, same cell
    inverse_arr = np.empty(n, dtype=np.int64)
    first_arr = np.empty(n, dtype=np.int64)
    cdef int32_t[::1] table = table_arr
    cdef int64_t[:, ::1] cell_key = cell_key_arr
    cdef int64_t[::1] cell_head = cell_head_arr
    cdef int64_t[::1] next_cluster = next_arr
    cdef int64_t[::1] inverse = inverse_arr
    cdef int64_t[::1] first = first_arr
    cdef double r2 = radius * radius
    cdef double width = 2.0 * radius  # cells two radii wide: 2**d neighbours to look at, not 3**d
    cdef int64_t home[5]
    cdef int64_t probe[5]
    cdef int64_t low[5]
    cdef int64_t span[5]
    cdef Py_ssize_t i, j, t, n_offsets, count = 0, n_cells = 0, rest
    cdef int64_t best, cluster, cell, r
    cdef double q, c, frac, slack, diff, dist2
    cdef uint64_t slot
    if not (width < INFINITY):
        raise ValueError("weld_greedy: radius too large")
    with nogil:
        for i in range(n):
            n_offsets = 1
            for j in range(d):
                q = X[i, j] / width
                c = floor(q)
                if -CELL_LIMIT < c < CELL_LIMIT:
                    home[j] = <int64_t>c
                    # a point within the radius is within half a cell along this axis: the cell
                    # below is needed when we sit in the lower half, the one above in the upper
                    # half; near the middle (within the rounding error of the two divisions and
                    # of the distance test, `slack`) both
                    frac = q - c
                    slack = 16.0 * DBL_EPSILON * (fabs(q) + 1.0)
                    low[j] = -1 if frac < 0.5 + slack else 0
                    span[j] = (1 if frac >= 0.5 - slack else 0) - low[j] + 1
                else:
                    home[j] = _far_key(X[i, j])
                    low[j] = 0
                    span[j] = 1
                n_offsets *= span[j]
            home[d] = group[i]
            # the earliest cluster within radius, among the clusters of those cells
            best = -1
            for t in range(n_offsets):
                rest = t
                for j in range(d):
                    probe[j] = home[j] + low[j] + (rest % span[j])
                    rest = rest // span[j]
                probe[d] = home[d]
                cell = _find_cell(table, cell_key, probe, m, mask, &slot)
                if cell < 0:
                    continue
                cluster = cell_head[cell]
                while cluster >= 0:
                    if best < 0 or cluster < best:
                        r = first[cluster]
                        dist2 = 0.0
                        for j in range(d):
                            diff = X[r, j] - X[i, j]
                            dist2 = dist2 + diff * diff
                        if dist2 <= r2:
                            best = cluster
                    cluster = next_cluster[cluster]
            if best >= 0:
                inverse[i] = best
                continue
            # open a new cluster in our own cell
            cell = _find_cell(table, cell_key, home, m, mask, &slot)
            if cell < 0:
                cell = n_cells
                n_cells += 1
                table[slot] = <int32_t>cell
                for j in range(m):
                    cell_key[cell, j] = home[j]
            first[count] = i
            inverse[i] = count
            next_cluster[count] = cell_head[cell]
            cell_head[cell] = count
            count += 1
    return inverse_arr, first_arr[:count].copy()
