# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Connected components of an undirected graph by union-find (native, for core.topology).

    connected_labels(n, a, b) -> int64 (n,)   the smallest node of each node's component, for the
                                              graph on 0..n-1 with edges (a[k], b[k])

Union by smaller root (a root only ever points to a smaller node) with path halving: near-linear.
Every index is checked against n before the loop runs, which runs without the GIL.
"""

import numpy as np

from libc.stdint cimport int64_t

from meshtool.core._union_find cimport uf_union




def connected_labels(Py_ssize_t n, const int64_t[::1] a not None, const int64_t[::1] b not None):
    if a.shape[0] != b.shape[0]:
        raise ValueError("a and b differ in length")
    if n < 0:
        raise ValueError("n must be >= 0")
    if a.shape[0] and (min(np.min(a), np.min(b)) < 0 or max(np.max(a), np.max(b)) >= n):
        raise ValueError("an edge names a node outside 0..n-1")
    out = np.arange(n, dtype=np.int64)
    cdef int64_t[::1] parent = out
    cdef int64_t* p = &parent[0] if n else NULL
    cdef Py_ssize_t k, i, m = a.shape[0]

    with nogil:
        for k in range(m):
            uf_union(p, a[k], b[k])
        # parent[i] <= i throughout: in increasing order, parent[parent[i]] is already the root
        for i in range(n):
            parent[i] = parent[parent[i]]
    return out
