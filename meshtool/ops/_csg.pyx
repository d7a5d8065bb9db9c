# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loops of csg: the closed-and-oriented test of the inputs, property rows in and out of
manifold3d, and the stable order of the output faces. Each is one pass (or two) over arrays that
numpy would otherwise walk several times with temporaries of their size.

    half_edges_paired(a, b, n)       a, b (H,) int64 half-edges a[i] -> b[i] over positions [0, n)
        -> bool                      (b None: a is triangles' corners, each half-edge to the next
                                     corner) every undirected edge used exactly twice, once each way
    base_tuples(cp, ct, cn, n)       each position's first corner and the corners that differ from
                                     it (see its docstring)
    gather_rows(dst, col, table, index)
                                     dst[i, col:col + w] = table[index[i]] (w = table's width),
                                     zeros where index[i] < 0
    pass_through(out, ins, tid_col)  out (P, k) result property rows, ins (U, k) input rows
        -> (P,) int64                the input row each result row is, unchanged: column tid_col
                                     integral and naming row g of ins, and every column before it
                                     equal (==) to that row's; else -1
    repeats_position(cp)             some triangle names a position twice
    stable_order(key, n_keys)        key (n,) int64 in [0, n_keys)
        -> order (n,), place (n,)    the stable sort permutation of key (a counting sort) and its
                                     inverse (element i goes to place[i])
    corner_labels(tri_pv, place, side, has, pv_key, n_keys)
        -> labels (F * 3,), used (A,) the keys of the output corners ranked (see its docstring)

Bounds safety: every index read from an argument is range-checked before it is used (ValueError
otherwise); the rest come from loop counters and arrays allocated here. Sorting each position's
out-going half-edges keeps half_edges_paired O(H log d) whatever the degrees.
"""

import numpy as np

cimport numpy as cnp
from libc.stdint cimport int32_t, int64_t, uint8_t
from libc.math cimport floor

from meshtool.core._sort cimport sort_small, sorted_contains

cnp.import_array()


cdef int _cmp_int64(const void* x, const void* y) noexcept nogil:
    cdef int64_t a = (<const int64_t*>x)[0], b = (<const int64_t*>y)[0]
    return (a > b) - (a < b)


cdef inline int64_t _head(const int64_t* a, const int64_t* b, Py_ssize_t h) noexcept nogil:
    # b NULL: a holds triangles (3 corners a row), and half-edge h ends at the next corner
    if b != NULL:
        return b[h]
    return a[h + 1] if h % 3 != 2 else a[h - 2]


cdef bint _paired(const int64_t* a, const int64_t* b, Py_ssize_t H, Py_ssize_t n_positions,
                  int64_t* start, int64_t* fill, int64_t* dst) noexcept nogil:
    cdef Py_ssize_t h, p
    cdef int64_t q
    # the out-going half-edges of each position, by destination (CSR)
    for h in range(H):
        start[a[h] + 1] += 1
    for p in range(n_positions):
        start[p + 1] += start[p]
        fill[p] = start[p]
    for h in range(H):
        dst[fill[a[h]]] = _head(a, b, h)
        fill[a[h]] += 1
    for p in range(n_positions):
        sort_small(&dst[start[p]], start[p + 1] - start[p], sizeof(int64_t), _cmp_int64, 24)
        # a half-edge used twice in one direction
        for h in range(start[p] + 1, start[p + 1]):
            if dst[h] == dst[h - 1]:
                return False
    # no directed edge twice: every half-edge having its reverse means each edge is used exactly
    # once each way (all half-edges looked up: a test for "forward" would be a coin-flip branch)
    for h in range(H):
        q = _head(a, b, h)
        if a[h] == q or not sorted_contains(&dst[start[q]], start[q + 1] - start[q], a[h]):
            return False
    return True


def half_edges_paired(const int64_t[::1] a, b, Py_ssize_t n_positions):
    """b None: a is the (F * 3,) corners of triangles, each corner's half-edge ending at the next."""
    cdef Py_ssize_t H = a.shape[0], h
    cdef const int64_t[::1] bv
    cdef const int64_t* bp = NULL
    if b is not None:
        bv = b
        if bv.shape[0] != H:
            raise ValueError("a and b differ in length")
        if H:
            bp = &bv[0]
    elif H % 3:
        raise ValueError("triangle corners not a multiple of 3")
    if H == 0 or H % 2:
        return False
    for h in range(H):
        if a[h] < 0 or a[h] >= n_positions or (bp != NULL and (bp[h] < 0 or bp[h] >= n_positions)):
            raise ValueError(f"half-edge {h} names a position outside [0, {n_positions})")
    start_arr = np.zeros(n_positions + 1, dtype=np.int64)
    fill_arr = np.empty(n_positions, dtype=np.int64)
    dst_arr = np.empty(H, dtype=np.int64)
    cdef int64_t[::1] start = start_arr, fill = fill_arr, dst = dst_arr
    cdef bint ok
    with nogil:
        ok = _paired(&a[0], bp, H, n_positions, &start[0], &fill[0], &dst[0])
    return bool(ok)


def base_tuples(const int64_t[::1] cp, const int64_t[::1] ct, const int64_t[::1] cn,
                Py_ssize_t n_positions):
    """The base tuple of each position: the (position, texcoord, normal) of its first corner.

    cp, ct, cn  (C,) int64 corner position / texcoord / normal indices (ct, cn may be -1)
    returns     first (nv,) int64 first corner of each position (C where unused),
                base_position (B,) int64 the used positions in order,
                tuple_of_corner (C,) int64 base tuple of each corner's position (0..B-1),
                split (S,) int64 the corners whose texcoord or normal differs from their base's
    """
    cdef Py_ssize_t C = cp.shape[0], c, p, nb = 0, ns = 0
    if ct.shape[0] != C or cn.shape[0] != C:
        raise ValueError("corner arrays differ in length")
    for c in range(C):
        if cp[c] < 0 or cp[c] >= n_positions:
            raise ValueError(f"corner {c} names position {cp[c]} of {n_positions}")
    first_arr = np.full(n_positions, C, dtype=np.int64)
    base_of_arr = np.empty(n_positions, dtype=np.int64)
    base_arr = np.empty(n_positions, dtype=np.int64)
    tuple_arr = np.empty(C, dtype=np.int64)
    split_arr = np.empty(C, dtype=np.int64)
    cdef int64_t[::1] first = first_arr, base_of = base_of_arr, base = base_arr
    cdef int64_t[::1] tuple_of = tuple_arr, split = split_arr
    cdef int64_t r
    with nogil:
        for c in range(C - 1, -1, -1):
            first[cp[c]] = c
        for p in range(n_positions):
            if first[p] < C:
                base_of[p] = nb
                base[nb] = p
                nb += 1
        for c in range(C):
            r = first[cp[c]]
            tuple_of[c] = base_of[cp[c]]
            if ct[c] != ct[r] or cn[c] != cn[r]:
                split[ns] = c
                ns += 1
    return first_arr, base_arr[:nb].copy(), tuple_arr, split_arr[:ns].copy()


def gather_rows(double[:, ::1] dst, Py_ssize_t col, const double[:, ::1] table,
                const int64_t[::1] index):
    cdef Py_ssize_t n = dst.shape[0], w = table.shape[1], T = table.shape[0], i, j
    cdef int64_t r
    if index.shape[0] != n:
        raise ValueError("index and dst differ in length")
    if col < 0 or col + w > dst.shape[1]:
        raise ValueError("columns outside dst")
    for i in range(n):
        if index[i] >= T:
            raise ValueError(f"row {i} names table row {index[i]} of {T}")
    with nogil:
        for i in range(n):
            r = index[i]
            if r < 0:
                for j in range(w):
                    dst[i, col + j] = 0.0
            else:
                for j in range(w):
                    dst[i, col + j] = table[r, j]


def pass_through(const double[:, ::1] out, const double[:, ::1] ins, Py_ssize_t tid_col):
    cdef Py_ssize_t P = out.shape[0], U = ins.shape[0], i, j
    if tid_col < 0 or tid_col >= out.shape[1] or ins.shape[1] != out.shape[1]:
        raise ValueError("property rows of different widths")
    result_arr = np.empty(P, dtype=np.int64)
    cdef int64_t[::1] result = result_arr
    cdef double t
    cdef int64_t g
    with nogil:
        for i in range(P):
            t = out[i, tid_col]
            g = -1
            # the comparison is false for NaN, so a NaN id never gets here
            if t >= 0 and t < U and t == floor(t):
                g = <int64_t>t
                for j in range(tid_col):
                    if out[i, j] != ins[g, j]:
                        g = -1
                        break
            result[i] = g
    return result_arr


def stable_order(const int64_t[::1] key, Py_ssize_t n_keys):
    cdef Py_ssize_t n = key.shape[0], i
    for i in range(n):
        if key[i] < 0 or key[i] >= n_keys:
            raise ValueError(f"key {i} outside [0, {n_keys})")
    start_arr = np.zeros(n_keys + 1, dtype=np.int64)
    order_arr = np.empty(n, dtype=np.int64)
    place_arr = np.empty(n, dtype=np.int64)
    cdef int64_t[::1] start = start_arr, order = order_arr, place = place_arr
    with nogil:
        for i in range(n):
            start[key[i] + 1] += 1
        for i in range(n_keys):
            start[i + 1] += start[i]
        for i in range(n):
            place[i] = start[key[i]]
            order[place[i]] = i
            start[key[i]] += 1
    return order_arr, place_arr


cdef int _check_labels_input(const int64_t[:, ::1] tri_pv, const int64_t[::1] place,
                             const uint8_t* sp, const int64_t[::1] pv_key,
                             Py_ssize_t n_keys) except -1:
    """corner_labels' checks (ValueError): place a permutation of the triangles, sides 0/1, the
    property vertices and their keys in range."""
    cdef Py_ssize_t F = tri_pv.shape[0], P = pv_key.shape[0], f, j, k, o
    seen_arr = np.zeros(F, dtype=np.uint8)
    cdef uint8_t[::1] seen = seen_arr
    for f in range(F):
        o = place[f]
        if o < 0 or o >= F or seen[o] or (sp != NULL and sp[f] > 1):
            raise ValueError(f"triangle {f}: place {o} not a permutation of [0, {F}) (or side not 0/1)")
        seen[o] = 1
        for j in range(3):
            if tri_pv[f, j] < 0 or tri_pv[f, j] >= P:
                raise ValueError(f"triangle {f} names property vertex {tri_pv[f, j]} of {P}")
    for k in range(P):
        if pv_key[k] < 0 or pv_key[k] >= n_keys:
            raise ValueError(f"property vertex {k}: key {pv_key[k]} outside [0, {n_keys})")
    return 0


cdef Py_ssize_t _rank_pairs(const int64_t[:, ::1] tri_pv, const uint8_t* sp, const uint8_t* hp,
                            const int64_t[::1] pv_key, Py_ssize_t n_keys, Py_ssize_t n_sides,
                            int32_t* pair_label, int32_t* rank, int64_t* used) noexcept nogil:
    """The (side, property vertex) pairs the corners use (pair_label zeroed, n_sides x P), and
    their keys ranked (rank zeroed, n_sides x n_keys): the keys used, ascending, into used, and
    each used pair's label the rank of its key. Returns how many keys are used."""
    cdef Py_ssize_t F = tri_pv.shape[0], P = pv_key.shape[0], f, j, s_, pair, k, count = 0
    for f in range(F):
        if hp != NULL and not hp[f]:
            continue
        s_ = sp[f] if sp != NULL else 0
        for j in range(3):
            pair_label[s_ * P + tri_pv[f, j]] = 1
    for pair in range(n_sides * P):
        if pair_label[pair]:
            rank[(pair // P) * n_keys + pv_key[pair % P]] = 1
    for k in range(n_sides * n_keys):
        if rank[k]:
            used[count] = k
            rank[k] = <int32_t>count
            count += 1
    for pair in range(n_sides * P):
        if pair_label[pair]:
            pair_label[pair] = rank[(pair // P) * n_keys + pv_key[pair % P]]
    return count


def corner_labels(const int64_t[:, ::1] tri_pv, const int64_t[::1] place, side, has,
                  const int64_t[::1] pv_key, Py_ssize_t n_keys):
    """Each output corner's entry in a table of the distinct keys its property vertices name.

    tri_pv   (F, 3) int64 property vertex of each corner of manifold3d's triangles
    place    (F,) int64 a permutation: triangle f is output face place[f] (triangles are read in
             manifold3d's order, which follows its vertex order: far fewer cache misses)
    side     (F,) uint8 0/1 or None, per triangle: a corner of a side-1 triangle has key
             pv_key[pv] + n_keys
    has      (F,) uint8 or None, per triangle: those whose corners get an entry (the others -1)
    pv_key   (P,) int64 key of each property vertex, in [0, n_keys)
    returns  labels (F * 3,) int64 per output corner, the rank of its key among the keys used
             (or -1), used (A,) int64 the keys used, ascending (side-1 keys after all side-0 ones)
    """
    cdef Py_ssize_t F = tri_pv.shape[0], P = pv_key.shape[0]
    cdef Py_ssize_t j, f, s_, o, count = 0
    cdef const uint8_t[::1] sv
    cdef const uint8_t[::1] hv
    cdef const uint8_t* sp = NULL
    cdef const uint8_t* hp = NULL
    if place.shape[0] != F:
        raise ValueError("place and tri_pv differ in length")
    if side is not None:
        sv = side
        if sv.shape[0] != F:
            raise ValueError("side and tri_pv differ in length")
        if F:
            sp = &sv[0]
    if has is not None:
        hv = has
        if hv.shape[0] != F:
            raise ValueError("has and tri_pv differ in length")
        if F:
            hp = &hv[0]
    cdef Py_ssize_t n_sides = 2 if sp != NULL else 1
    _check_labels_input(tri_pv, place, sp, pv_key, n_keys)
    if n_sides * n_keys >= 2147483647 or n_sides * P >= 2147483647:
        raise ValueError("2**31 or more keys or property vertices: too many for one table")
    # int32 working tables: half the memory traffic (they and the corners are the cost)
    pair_arr = np.zeros(n_sides * P, dtype=np.int32)  # used flag, then the pair's label
    rank_arr = np.zeros(n_sides * n_keys, dtype=np.int32)
    used_arr = np.empty(min(n_sides * n_keys, n_sides * P), dtype=np.int64)
    labels_arr = np.empty(3 * F, dtype=np.int64)
    cdef int32_t* pair_label = <int32_t*>cnp.PyArray_DATA(pair_arr)
    cdef int32_t* rank = <int32_t*>cnp.PyArray_DATA(rank_arr)
    cdef int64_t* used = <int64_t*>cnp.PyArray_DATA(used_arr)
    cdef int64_t[::1] labels = labels_arr
    with nogil:
        count = _rank_pairs(tri_pv, sp, hp, pv_key, n_keys, n_sides, pair_label, rank, used)
        for f in range(F):
            o = 3 * place[f]
            if hp != NULL and not hp[f]:
                for j in range(3):
                    labels[o + j] = -1
                continue
            s_ = sp[f] if sp != NULL else 0
            for j in range(3):
                labels[o + j] = pair_label[s_ * P + tri_pv[f, j]]
    return labels_arr, used_arr[:count].copy()


def repeats_position(const int64_t[::1] cp):
    """True when some triangle (cp: (F * 3,) corner positions, 3 a triangle) names a position twice."""
    cdef Py_ssize_t n = cp.shape[0] // 3, t
    cdef bint found = False
    with nogil:
        for t in range(n):
            if cp[3 * t] == cp[3 * t + 1] or cp[3 * t + 1] == cp[3 * t + 2] or cp[3 * t] == cp[3 * t + 2]:
                found = True
                break
    return bool(found)
