# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native Lawson flips of a 2D triangulation toward its constrained Delaunay triangulation (the
loop of ops.tessellate.flips: a stack of edges to test, each flip pushing the four edges around
its quad).

    lawson(points, triangles, neighbours, held, limit) -> flips
        points      float64 (n, 2)
        triangles   int64 (t, 3) counter-clockwise, changed in place
        neighbours  int64 (t, 3) the triangle across edge k (corner k to corner k + 1), -1 for
                    none; changed in place along with the triangles
        held        int64 (h,) sorted keys lo * n + hi of edges never flipped
        limit       the most flips (a guard: the flips end on their own)
        flips       how many were made

An edge a-b between (a, b, c) and (b, a, d) flips to c-d when d lies inside the circumcircle of
(a, b, c) by more than 1e-9 of the triangle's size to the fourth power (a point on the circle,
such as a grid cell's fourth corner, does not), and the quad a d b c is strictly convex.
"""

from libc.stdint cimport int64_t
from libc.stdlib cimport free, malloc, realloc

from meshtool.core._sort cimport sorted_contains

ctypedef int64_t i64


cdef inline double _orient(const double[:, ::1] p, i64 a, i64 b, i64 c) noexcept nogil:
    return (p[b, 0] - p[a, 0]) * (p[c, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[c, 0] - p[a, 0])


cdef inline double _incircle(const double[:, ::1] p, i64 a, i64 b, i64 c, i64 d) noexcept nogil:
    cdef double adx = p[a, 0] - p[d, 0], ady = p[a, 1] - p[d, 1]
    cdef double bdx = p[b, 0] - p[d, 0], bdy = p[b, 1] - p[d, 1]
    cdef double cdx = p[c, 0] - p[d, 0], cdy = p[c, 1] - p[d, 1]
    cdef double ad = adx * adx + ady * ady, bd = bdx * bdx + bdy * bdy, cd = cdx * cdx + cdy * cdy
    cdef double det = (ad * (bdx * cdy - cdx * bdy) - bd * (adx * cdy - cdx * ady)
                       + cd * (adx * bdy - bdx * ady))
    cdef double scale = ad
    if bd > scale:
        scale = bd
    if cd > scale:
        scale = cd
    scale = scale * scale
    return det / scale if scale > 0 else 0.0


cdef inline int _slot(i64[:, ::1] nb, i64 t, i64 other) noexcept nogil:
    cdef int k
    for k in range(3):
        if nb[t, k] == other:
            return k
    return -1


cdef inline void _row(i64[:, ::1] a, i64 r, i64 x, i64 y, i64 z) noexcept nogil:
    a[r, 0] = x
    a[r, 1] = y
    a[r, 2] = z


cdef inline void _repoint(i64[:, ::1] nb, i64 t, i64 old, i64 new) noexcept nogil:
    """Triangle t's neighbour `old` (across the edge that moved) is `new` now (t < 0: none)."""
    cdef int s
    if t >= 0:
        s = _slot(nb, t, old)
        if s >= 0:
            nb[t, s] = new


def lawson(const double[:, ::1] points, i64[:, ::1] triangles, i64[:, ::1] neighbours,
           const i64[::1] held, i64 limit):
    cdef Py_ssize_t nt = triangles.shape[0]
    cdef i64 n = points.shape[0]
    if neighbours.shape[0] != nt:
        raise ValueError("neighbours must have a row per triangle")
    cdef Py_ssize_t cap = 3 * nt + 16, top = 0
    cdef i64* stack = <i64*>malloc(cap * sizeof(i64))
    cdef i64* grown
    if stack == NULL:
        raise MemoryError()
    cdef i64 flips = 0, t1, t2, a, b, c, d, n_bc, n_ca, n_ad, n_db, lo, hi, e
    cdef int k1, k2
    cdef bint failed = False
    with nogil:
        for t1 in range(nt):
            for k1 in range(3):
                if neighbours[t1, k1] > t1:   # each inner edge once
                    stack[top] = 3 * t1 + k1
                    top += 1
        while top > 0 and flips < limit:
            top -= 1
            e = stack[top]
            t1 = e // 3
            k1 = <int>(e % 3)
            t2 = neighbours[t1, k1]
            if t2 < 0:
                continue
            k2 = _slot(neighbours, t2, t1)
            if k2 < 0:
                continue
            a = triangles[t1, k1]
            b = triangles[t1, (k1 + 1) % 3]
            c = triangles[t1, (k1 + 2) % 3]
            d = triangles[t2, (k2 + 2) % 3]
            lo = a if a < b else b
            hi = b if a < b else a
            if held.shape[0] and sorted_contains(&held[0], held.shape[0], lo * n + hi):
                continue
            if _incircle(points, a, b, c, d) <= 1e-9:
                continue
            if _orient(points, c, a, d) <= 0 or _orient(points, c, d, b) <= 0:
                continue
            n_bc = neighbours[t1, (k1 + 1) % 3]
            n_ca = neighbours[t1, (k1 + 2) % 3]
            n_ad = neighbours[t2, (k2 + 1) % 3]
            n_db = neighbours[t2, (k2 + 2) % 3]
            _row(triangles, t1, c, a, d)      # edges c-a, a-d, d-c
            _row(triangles, t2, c, d, b)      # edges c-d, d-b, b-c
            _row(neighbours, t1, n_ca, n_ad, t2)
            _row(neighbours, t2, t1, n_db, n_bc)
            _repoint(neighbours, n_ad, t2, t1)   # a-d moved from t2 to t1, b-c from t1 to t2
            _repoint(neighbours, n_bc, t1, t2)
            flips += 1
            if top + 4 > cap:
                cap = 2 * cap
                grown = <i64*>realloc(stack, cap * sizeof(i64))
                if grown == NULL:
                    failed = True
                    break
                stack = grown
            stack[top] = 3 * t1
            stack[top + 1] = 3 * t1 + 1
            stack[top + 2] = 3 * t2 + 1
            stack[top + 3] = 3 * t2 + 2
            top += 4
    free(stack)
    if failed:
        raise MemoryError()
    return flips
