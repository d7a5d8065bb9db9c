# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loop of the single-index conversion: the distinct (position, texcoord, normal) index
tuples of the corners, numbered in first-occurrence order (what unique_rows gives for the rows
[p, t, n], without turning the indices into floats or hashing them).

    unique_tuples_by_position(p, t, n, n_positions, max_steps)
        p  (C,) int64 in [0, n_positions)     t, n  (C,) int64 (any values, -1 for none)
        -> (inverse (C,) int64, first (U,) int64), or None when the chains grew past max_steps
           probes in all (one position shared by very many distinct tuples: the caller then
           uses the hash table of core/_rows.pyx instead)

Each position keeps a chain of its tuples: a corner compares its (t, n) with the tuples seen on
its position (one or two on a mesh), so the work follows the mesh's own index order (cache
friendly) instead of a hash table's random probes.

Bounds safety: every position index is checked against n_positions before the loop; every other
index comes from the loop counters or the arrays allocated here.
"""

import numpy as np

from libc.stdint cimport int64_t


def unique_tuples_by_position(const int64_t[::1] p, const int64_t[::1] t, const int64_t[::1] n,
                              Py_ssize_t n_positions, Py_ssize_t max_steps):
    cdef Py_ssize_t C = p.shape[0], i, count = 0, steps = 0
    cdef int64_t v, pi, bad = 0
    if t.shape[0] != C or n.shape[0] != C:
        raise ValueError("unique_tuples_by_position: p, t and n need the same length")
    for i in range(C):
        bad |= (p[i] < 0) | (p[i] >= n_positions)
    if bad:
        raise ValueError("unique_tuples_by_position: a position index is out of range")
    head_arr = np.full(n_positions, -1, dtype=np.int64)
    inverse_arr = np.empty(C, dtype=np.int64)
    first_arr = np.empty(C, dtype=np.int64)
    chain_arr = np.empty(C, dtype=np.int64)
    vt_arr = np.empty(C, dtype=np.int64)
    vn_arr = np.empty(C, dtype=np.int64)
    cdef int64_t[::1] head = head_arr, inverse = inverse_arr, first = first_arr
    cdef int64_t[::1] chain = chain_arr, vt = vt_arr, vn = vn_arr
    with nogil:
        for i in range(C):
            pi = p[i]
            v = head[pi]
            while v >= 0 and (vt[v] != t[i] or vn[v] != n[i]):
                v = chain[v]
                steps += 1
            if v < 0:
                v = count
                count += 1
                first[v] = i
                vt[v] = t[i]
                vn[v] = n[i]
                chain[v] = head[pi]
                head[pi] = v
            inverse[i] = v
            if steps > max_steps:
                break
    if steps > max_steps:
        return None
    return inverse_arr, first_arr[:count].copy()
