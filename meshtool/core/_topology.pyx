# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native edge table for core/topology.py's EdgeTopology: the same arrays as its numpy code
(sorted unique keys lo * V + hi), by two counting-sort passes instead of a sort and a search.

    edge_table(corner_position, face_start, nv)
        -> (edges (E, 2) int64, half_edge_edge (C,) int64, forward (C,) bool, by_edge (C,) int64,
            edge_face_count (E,) int64)
    corner_fans(corner_position, face_start, edges, half_edge_edge, by_edge, nv) -> int64 (C,)

edges: the unique undirected edges (lo < hi, or lo == hi for a repeated corner), rows sorted;
half_edge_edge: each corner's outgoing half-edge's edge; forward: the half-edge runs lo -> hi
(position < next position); by_edge: the corners sorted by (edge, corner), which is what
np.argsort(half_edge_edge, kind="stable") gives.
Bounds safety: positions must index [0, nv) and face_start rise strictly from 0 to C (checked).
"""

import numpy as np

from libc.stdint cimport int64_t, uint8_t

from meshtool.core._face_geometry cimport check_connectivity
from meshtool.core._union_find cimport uf_union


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
    count_arr = np.zeros(e, dtype=np.int64)
    cdef int64_t[::1] edge_count = count_arr
    with nogil:
        for c in range(nc):
            edge_count[he[c]] += 1
    return edges, he_arr, forward_arr.view(bool), order_arr, count_arr


def corner_fans(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                const int64_t[:, ::1] edges, const int64_t[::1] half_edge_edge,
                const int64_t[::1] by_edge, Py_ssize_t nv):
    """int64 (C,) EdgeTopology.corner_fan (the smallest corner of each corner's fan) from the edge
    table: the links of its numpy code (the two ends of each non-degenerate edge used by exactly
    two face sides, each corner to its next across a repeated-corner side), joined by union-find
    (core/_graph.pyx's: the labels are the components' smallest corners, as connected_labels')."""
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1, ne = edges.shape[0]
    cdef Py_ssize_t f, c, k, end
    cdef bint tri, bad = 0
    check_connectivity(corner_position, face_start, nv, &tri)
    if half_edge_edge.shape[0] != nc or by_edge.shape[0] != nc or edges.shape[1] != 2:
        raise ValueError("corner_fans: half_edge_edge and by_edge must have one entry per corner")
    with nogil:
        for c in range(nc):
            if half_edge_edge[c] < 0 or half_edge_edge[c] >= ne or by_edge[c] < 0 or by_edge[c] >= nc:
                bad = 1
    if bad:
        raise ValueError("corner_fans: an edge or corner index out of range")
    out = np.arange(nc, dtype=np.int64)
    nxt_arr = np.empty(nc, dtype=np.int64)
    cdef int64_t[::1] nxt = nxt_arr
    cdef int64_t[::1] out_view = out
    cdef int64_t* parent = &out_view[0] if nc else NULL
    cdef int64_t e, h1, h2, n1, n2
    with nogil:
        for f in range(nf):
            end = face_start[f + 1]
            for c in range(face_start[f], end):
                nxt[c] = c + 1 if c + 1 < end else face_start[f]
        k = 0
        while k < nc:
            e = half_edge_edge[by_edge[k]]
            end = k + 1
            while end < nc and half_edge_edge[by_edge[end]] == e:
                end += 1
            if end - k == 2 and edges[e, 0] != edges[e, 1]:
                h1 = by_edge[k]
                h2 = by_edge[k + 1]
                n1 = nxt[h1]
                n2 = nxt[h2]
                if corner_position[h1] == corner_position[h2]:  # both sides run one way
                    uf_union(parent, h1, h2)
                    uf_union(parent, n1, n2)
                else:
                    uf_union(parent, h1, n2)
                    uf_union(parent, n1, h2)
            k = end
        for c in range(nc):  # repeated-corner sides: one position, one face
            e = half_edge_edge[c]
            if edges[e, 0] == edges[e, 1]:
                uf_union(parent, c, nxt[c])
        for c in range(nc):  # parent[c] <= c: in increasing order, parent[parent[c]] is the root
            parent[c] = parent[parent[c]]
    return out
