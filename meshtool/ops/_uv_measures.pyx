# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native per-triangle passes of uv-check: what numpy does in a dozen full-size temporaries, here in
one pass per triangle, released from the GIL (the caller may split the triangles over threads).

    triangle_measures(positions, corner_position, corner_uv, tri_corner, whole, signed, dbl, s1, s2, lo, hi)
        positions       (V, 3) float64
        corner_position (C,) int64 index into positions
        corner_uv       (C, 2) float64 each corner's UV
        tri_corner      (K, 3) int64 corner indices of the UV triangles (ignored when whole)
        whole           triangle k is corners 3k, 3k + 1, 3k + 2 (K = C / 3)
        signed, dbl, s1, s2  (K,) float64 outputs, filled for triangles lo <= k < hi: the signed UV
                        area, twice the 3D area, the singular values s1 >= s2 of the Jacobian of
                        the map from the triangle's plane to UV (nan / inf where the 3D triangle
                        has no area), the same IEEE operations in the same order as
                        meshtool.ops.uv.geometry.triangle_measures_numpy (so the same bits)
    triangle_boxes(tri) -> (lo (K, 2), hi (K, 2), extent (K,))
        bounding boxes of UV triangles (K, 3, 2) and max(width, height) of each
    grid_cells(lo, hi, origin, cell, max_cells) -> (c0 (K, 2), c1 (K, 2), big (B,))
        the first and last grid cell of each box (floor((x - origin) / cell)) and the boxes that
        span more than max_cells cells
    grid_extent(lo, hi, origin, cell, max_cells) -> (largest last cell x, largest y, big (B,))
        the same cells, only their extent and the big boxes (no per-box arrays)

Bounds safety: every index is checked against the array sizes before the loops (ValueError).
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport fabs, floor, hypot, isfinite, signbit, sqrt
from libc.stdint cimport int64_t

cnp.import_array()


cdef void _measure(const double[:, ::1] positions, const int64_t[::1] cp, const double[:, ::1] uv,
                   int64_t c0, int64_t c1, int64_t c2, double *signed, double *dbl, double *s1,
                   double *s2) noexcept nogil:
    cdef int64_t p0 = cp[c0], p1 = cp[c1], p2 = cp[c2]
    cdef double e1x = positions[p1, 0] - positions[p0, 0]
    cdef double e1y = positions[p1, 1] - positions[p0, 1]
    cdef double e1z = positions[p1, 2] - positions[p0, 2]
    cdef double e2x = positions[p2, 0] - positions[p0, 0]
    cdef double e2y = positions[p2, 1] - positions[p0, 1]
    cdef double e2z = positions[p2, 2] - positions[p0, 2]
    cdef double d1x = uv[c1, 0] - uv[c0, 0]
    cdef double d1y = uv[c1, 1] - uv[c0, 1]
    cdef double d2x = uv[c2, 0] - uv[c0, 0]
    cdef double d2y = uv[c2, 1] - uv[c0, 1]
    cdef double cx = e1y * e2z - e1z * e2y
    cdef double cy = e1z * e2x - e1x * e2z
    cdef double cz = e1x * e2y - e1y * e2x
    cdef double two_area = sqrt(cx * cx + cy * cy + cz * cz)
    # the dot products add as numpy's einsum("ij,ij->i") does for rows of 3: (x + z) + y
    cdef double l1 = sqrt((e1x * e1x + e1z * e1z) + e1y * e1y)
    cdef double x2 = ((e1x * e2x + e1z * e2z) + e1y * e2y) / l1
    cdef double y2 = two_area / l1
    cdef double inv00 = 1.0 / l1
    cdef double inv01 = -x2 / (l1 * y2)
    cdef double inv11 = 1.0 / y2
    cdef double a = d1x * inv00
    cdef double b = d1x * inv01 + d2x * inv11
    cdef double c = d1y * inv00
    cdef double d = d1y * inv01 + d2y * inv11
    cdef double q = hypot(0.5 * (a + d), 0.5 * (c - b))
    cdef double r = hypot(0.5 * (a - d), 0.5 * (c + b))
    signed[0] = 0.5 * (d1x * d2y - d1y * d2x)
    dbl[0] = two_area
    s1[0] = q + r
    s2[0] = fabs(q - r)


def triangle_measures(const double[:, ::1] positions, const int64_t[::1] corner_position,
                      const double[:, ::1] corner_uv, const int64_t[:, ::1] tri_corner,
                      bint whole, double[::1] signed, double[::1] dbl, double[::1] s1,
                      double[::1] s2, Py_ssize_t lo, Py_ssize_t hi):
    """Fill signed, dbl, s1, s2 for triangles lo..hi-1 (module docstring); runs without the GIL."""
    cdef Py_ssize_t n_corners = corner_position.shape[0], n_pos = positions.shape[0]
    cdef Py_ssize_t k = n_corners // 3 if whole else tri_corner.shape[0]
    cdef Py_ssize_t t, j
    cdef int64_t c0, c1, c2
    if positions.shape[1] != 3 or corner_uv.shape[1] != 2 or tri_corner.shape[1] != 3:
        raise ValueError("positions must be (V, 3), corner_uv (C, 2), tri_corner (K, 3)")
    if corner_uv.shape[0] != n_corners:
        raise ValueError("corner_uv must have one row per corner")
    if signed.shape[0] != k or dbl.shape[0] != k or s1.shape[0] != k or s2.shape[0] != k:
        raise ValueError("outputs must have one entry per triangle")
    if lo < 0 or hi > k or lo > hi:
        raise ValueError("triangle range out of bounds")
    for t in range(lo, hi):
        for j in range(3):
            c0 = 3 * t + j if whole else tri_corner[t, j]
            if c0 < 0 or c0 >= n_corners:
                raise ValueError("tri_corner index out of range")
            if corner_position[c0] < 0 or corner_position[c0] >= n_pos:
                raise ValueError("corner_position index out of range")
    with nogil:
        for t in range(lo, hi):
            if whole:
                c0, c1, c2 = 3 * t, 3 * t + 1, 3 * t + 2
            else:
                c0, c1, c2 = tri_corner[t, 0], tri_corner[t, 1], tri_corner[t, 2]
            _measure(positions, corner_position, corner_uv, c0, c1, c2, &signed[t], &dbl[t], &s1[t], &s2[t])


def triangle_boxes(const double[:, :, ::1] tri):
    """(lo (K, 2), hi (K, 2), extent (K,)) of triangles (K, 3, 2) (module docstring)."""
    cdef Py_ssize_t k = tri.shape[0], t
    cdef int j, d
    cdef double v, w
    if tri.shape[1] != 3 or tri.shape[2] != 2:
        raise ValueError("tri must have shape (K, 3, 2)")
    lo_arr = np.empty((k, 2))
    hi_arr = np.empty((k, 2))
    ext_arr = np.empty(k)
    cdef double[:, ::1] lo = lo_arr
    cdef double[:, ::1] hi = hi_arr
    cdef double[::1] ext = ext_arr
    with nogil:
        for t in range(k):
            for d in range(2):
                lo[t, d] = tri[t, 0, d]
                hi[t, d] = tri[t, 0, d]
                for j in range(1, 3):
                    v = tri[t, j, d]
                    if v < lo[t, d]:
                        lo[t, d] = v
                    if v > hi[t, d]:
                        hi[t, d] = v
            v = hi[t, 0] - lo[t, 0]
            w = hi[t, 1] - lo[t, 1]
            v = v if v >= w else w
            ext[t] = v if v > 0.0 else 0.0
    return lo_arr, hi_arr, ext_arr


def grid_cells(const double[:, ::1] lo, const double[:, ::1] hi, const double[::1] origin, double cell,
               int64_t max_cells):
    """(c0 (K, 2), c1 (K, 2), big (B,)) cell ranges of boxes lo, hi (K, 2) (module docstring)."""
    cdef Py_ssize_t k = lo.shape[0], t, n_big = 0
    cdef int d
    if lo.shape[1] != 2 or hi.shape[1] != 2 or hi.shape[0] != k or origin.shape[0] != 2:
        raise ValueError("lo, hi must be (K, 2), origin (2,)")
    if not cell > 0:
        raise ValueError("cell must be positive")
    c0_arr = np.empty((k, 2), dtype=np.int64)
    c1_arr = np.empty((k, 2), dtype=np.int64)
    big_arr = np.empty(k, dtype=np.int64)
    cdef int64_t[:, ::1] c0 = c0_arr
    cdef int64_t[:, ::1] c1 = c1_arr
    cdef int64_t[::1] big = big_arr
    with nogil:
        for t in range(k):
            for d in range(2):
                c0[t, d] = <int64_t> floor((lo[t, d] - origin[d]) / cell)
                c1[t, d] = <int64_t> floor((hi[t, d] - origin[d]) / cell)
            if (c1[t, 0] - c0[t, 0] + 1) * (c1[t, 1] - c0[t, 1] + 1) > max_cells:
                big[n_big] = t
                n_big += 1
    return c0_arr, c1_arr, big_arr[:n_big].copy()


def grid_extent(const double[:, ::1] lo, const double[:, ::1] hi, const double[::1] origin, double cell,
                int64_t max_cells):
    """(largest c1 x, largest c1 y, big (B,)): grid_cells without its (K, 2) arrays."""
    cdef Py_ssize_t k = lo.shape[0], t, n_big = 0
    cdef int64_t x0, y0, x1, y1, mx = 0, my = 0
    if lo.shape[1] != 2 or hi.shape[1] != 2 or hi.shape[0] != k or origin.shape[0] != 2:
        raise ValueError("lo, hi must be (K, 2), origin (2,)")
    if not cell > 0:
        raise ValueError("cell must be positive")
    big_arr = np.empty(k, dtype=np.int64)
    cdef int64_t[::1] big = big_arr
    with nogil:
        for t in range(k):
            x0 = <int64_t> floor((lo[t, 0] - origin[0]) / cell)
            y0 = <int64_t> floor((lo[t, 1] - origin[1]) / cell)
            x1 = <int64_t> floor((hi[t, 0] - origin[0]) / cell)
            y1 = <int64_t> floor((hi[t, 1] - origin[1]) / cell)
            if t == 0 or x1 > mx:
                mx = x1
            if t == 0 or y1 > my:
                my = y1
            if (x1 - x0 + 1) * (y1 - y0 + 1) > max_cells:
                big[n_big] = t
                n_big += 1
    return int(mx), int(my), big_arr[:n_big].copy()


cdef inline double _maximum(double a, double b) noexcept nogil:
    # np.maximum: nan when either is nan
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


def triangle_stretch(const double[::1] s1, const double[::1] s2, const double[::1] dbl,
                     const int64_t[::1] tri_face, const unsigned char[::1] measurable,
                     const int64_t[::1] face_island, const double[::1] island_scale,
                     double[::1] face_stretch, double[::1] face_area, double[::1] face_angle):
    """Stretch, area and angle distortion of the faces of a triangle mesh (one UV triangle per face),
    as meshtool.ops.uv.checks_stretch computes them in numpy (the same operations in the same order).

    s1, s2, dbl (K,) the triangles' singular values and twice their 3D area; tri_face (K,) their
    faces (each at most once); measurable (F,) uint8; face_island (F,); island_scale (I,);
    face_stretch, face_area, face_angle (F,) outputs, written only for measured faces.
    """
    cdef Py_ssize_t k = s1.shape[0], nf = measurable.shape[0], n_isl = island_scale.shape[0], t
    cdef int64_t f, i
    cdef double scale, n1, n2, stretch, ratio, angle
    if s2.shape[0] != k or dbl.shape[0] != k or tri_face.shape[0] != k:
        raise ValueError("per-triangle arrays must have one entry per triangle")
    if face_island.shape[0] != nf or face_stretch.shape[0] != nf or face_area.shape[0] != nf or \
            face_angle.shape[0] != nf:
        raise ValueError("per-face arrays must have one entry per face")
    for t in range(k):
        f = tri_face[t]
        if f < 0 or f >= nf:
            raise ValueError("tri_face index out of range")
        if measurable[f] and (face_island[f] < 0 or face_island[f] >= n_isl):
            raise ValueError("face_island index out of range")
    with nogil:
        for t in range(k):
            f = tri_face[t]
            if not measurable[f]:
                continue
            scale = island_scale[face_island[f]]
            n1 = s1[t] / scale
            n2 = s2[t] / scale
            stretch = _maximum(n1, 1.0 / n2)
            ratio = n1 * n2
            angle = s1[t] / s2[t]
            if not (isfinite(stretch) and isfinite(angle) and dbl[t] > 0):
                continue
            face_stretch[f] = stretch
            face_area[f] = _maximum(ratio, 1.0 / ratio)
            face_angle[f] = angle


def column_bounds(const double[:, ::1] x):
    """(min (d,), max (d,), negative_zero (d,) bool) of the columns of x (n, d), n >= 1, in one pass
    over the rows; negative_zero: the column holds a -0.0 (whose sign in a zero bound numpy's
    reductions decide)."""
    cdef Py_ssize_t n = x.shape[0], d = x.shape[1], j
    if n < 1:
        raise ValueError("column_bounds needs at least one row")
    lo_arr = np.empty(d)
    hi_arr = np.empty(d)
    neg_arr = np.zeros(d, dtype=np.uint8)
    cdef double[::1] lo = lo_arr
    cdef double[::1] hi = hi_arr
    cdef unsigned char[::1] neg = neg_arr
    for j in range(d):
        with nogil:
            _bounds(&x[0, 0] + j, n, d, &lo[j], &hi[j], &neg[j])
    return lo_arr, hi_arr, neg_arr.view(bool)


cdef void _bounds(const double *x, Py_ssize_t n, Py_ssize_t stride, double *lo_out, double *hi_out,
                  unsigned char *neg_out) noexcept nogil:
    # one column (every stride-th value from x): four independent minima and maxima, so that the
    # comparisons do not wait for each other (a zero bound's sign is decided by the caller)
    cdef double lo0 = x[0], lo1 = x[0], lo2 = x[0], lo3 = x[0]
    cdef double hi0 = x[0], hi1 = x[0], hi2 = x[0], hi3 = x[0]
    cdef double a, b, c, d
    cdef bint neg = False
    cdef Py_ssize_t i = 0
    while i + 4 <= n:
        a = x[i * stride]
        b = x[(i + 1) * stride]
        c = x[(i + 2) * stride]
        d = x[(i + 3) * stride]
        lo0 = a if a < lo0 else lo0
        lo1 = b if b < lo1 else lo1
        lo2 = c if c < lo2 else lo2
        lo3 = d if d < lo3 else lo3
        hi0 = a if a > hi0 else hi0
        hi1 = b if b > hi1 else hi1
        hi2 = c if c > hi2 else hi2
        hi3 = d if d > hi3 else hi3
        if a == 0.0 or b == 0.0 or c == 0.0 or d == 0.0:
            neg = neg or signbit(a) or signbit(b) or signbit(c) or signbit(d)
        i += 4
    while i < n:
        a = x[i * stride]
        lo0 = a if a < lo0 else lo0
        hi0 = a if a > hi0 else hi0
        if a == 0.0:
            neg = neg or signbit(a)
        i += 1
    lo0 = lo1 if lo1 < lo0 else lo0
    lo2 = lo3 if lo3 < lo2 else lo2
    hi0 = hi1 if hi1 > hi0 else hi0
    hi2 = hi3 if hi3 > hi2 else hi2
    lo_out[0] = lo2 if lo2 < lo0 else lo0
    hi_out[0] = hi2 if hi2 > hi0 else hi0
    neg_out[0] = neg
