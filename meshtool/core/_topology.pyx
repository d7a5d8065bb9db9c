# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native edge table for core/topology.py's EdgeTopology: the same arrays as its numpy code
(sorted unique keys lo * V + hi), by two counting-sort passes instead of a sort and a search.

    edge_table(corner_position, face_start, nv)
        -> (edges (E, 2) int64, half_edge_edge (C,) int64, forward (C,) bool, by_edge (C,) int64)

edges: the unique undirected edges (lo < hi, or lo == hi for a repeated corner), rows sorted;
half_edge_edge: each corner's outgoing half-edge's edge; forward: the half-edge runs lo -> hi
(position < next position); by_edge: the corners sorted by (edge, corner), which is what
np.argsort(half_edge_edge, kind="stable") gives.
Bounds safety: positions must index [0, nv) and face_start rise strictly from 0 to C (checked).
"""

import numpy as np

from libc.stdint cimport int64_t, uint8_t

from meshtool.core._face_geometry cimport check_connectivity


cdef int64_t _LOW = 0xFFFFFFFF


def edge_table(const int64_t[::1] corner_position, const int64_t[::1] face_start, Py_ssize_t nv):
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1
    cdef bint tri
    check_connectivity(corner_position, face_start, nv, &tri)
    cdef int64_t n = nv if nv > 0 else 1
    he_arr = np.empty(nc, dtype=np.int64)
    tmp_arr = np.empty(nc, dtype=np.int64)
    order_arr = np.empty(nc, dtype=np.int64)
    forward_arr = np.empty(nc, dtype=np.uint8)
    count_arr = np.zeros(n + 1, dtype=np.int64)
    cdef int64_t[::1] he = he_arr, tmp = tmp_arr, order = order_arr, count = count_arr
    cdef uint8_t[::1] forward = forward_arr
    cdef Py_ssize_t f, c, k, end, e = 0
    cdef int64_t a, b, key, prev = -1
    # check_connectivity: nv < 2**31, so a key packs (lo, hi) into one int64 as lo << 32 | hi,
    # ordered as lo * n + hi (no division to unpack it)
    with nogil:
        for f in range(nf):  # he holds each half-edge's key until the last pass
            end = face_start[f + 1]
            for c in range(face_start[f], end):
                a = corner_position[c]
                b = corner_position[c + 1 if c + 1 < end else face_start[f]]
                forward[c] = a < b
                he[c] = (a << 32) | b if a < b else (b << 32) | a
                count[(he[c] & _LOW) + 1] += 1
        for k in range(n):  # pass 1: by hi, stable in corner order
            count[k + 1] += count[k]
        for c in range(nc):
            k = he[c] & _LOW
            tmp[count[k]] = c
            count[k] += 1
        for k in range(n + 1):
            count[k] = 0
        for c in range(nc):
            count[(he[c] >> 32) + 1] += 1
        for k in range(n):  # pass 2: by lo, stable: sorted by (lo, hi, corner)
            count[k + 1] += count[k]
        for k in range(nc):
            c = tmp[k]
            a = he[c] >> 32
            order[count[a]] = c
            count[a] += 1
        for k in range(nc):  # number the runs of equal keys; tmp[:E] collects the unique keys
            c = order[k]
            key = he[c]
            if k == 0 or key != prev:
                tmp[e] = key
                e += 1
                prev = key
            he[c] = e - 1
    del count_arr
    keys = tmp_arr[:e]
    edges = np.empty((e, 2), dtype=np.int64)
    np.right_shift(keys, 32, out=edges[:, 0])
    np.bitwise_and(keys, _LOW, out=edges[:, 1])
    return edges, he_arr, forward_arr.view(bool), order_arr
