# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loops of diff: the face samples (sampling.py) and the attribute pass (distance.py), each
fused in one loop. sampling.py and distance.py keep the whole-array numpy definitions (the
fallback when this module is not built); the tests compare the two.

    face_samples(cumulative, strata, r1, r2, positions, triangles, xyz, triangle, weights, offset)
        fills rows offset .. offset + n of xyz (S, 3), triangle (S,) int64 and weights (S, 3) with
        the n stratified samples: the triangle whose cumulative area first exceeds each stratum
        point (np.searchsorted(cumulative, strata, "right"), capped at T - 1; strata ascend, so
        it is one merge walk), the weights (1 - s, s (1 - r2), s r2) with s = sqrt(r1), and the
        point they give in that triangle (distance.blend's expression)

    deviation(triangle, weights, hit, point, target_positions, target_triangles,
              own_corners, target_corners, own_uv_index, own_uv, target_uv_index, target_uv,
              own_normal_index, own_normals, target_normal_index, target_normals)
        -> (uv (S,) float64, uv_ok (S,) uint8, angle (S,) float64, angle_ok (S,) uint8)

    triangle  (S,) int64      the own triangle of each sample, -1 for a vertex sample (skipped)
    weights   (S, 3)          its barycentric coordinates there
    hit       (S,) int64      the target triangle closest to the sample, point (S, 3) the closest point
    target_positions (V, 3), target_triangles (T, 3): the target surface (comparison frame)
    own_corners (To, 3), target_corners (T, 3): the mesh corner each triangle corner came from
    *_uv_index, *_normal_index (C,) int64: a mesh's corner_texcoord / corner_normal (-1: none);
    *_uv (n, 2), *_normals (n, 3) (unit): the values they index. Zero-length index arrays turn
    that attribute off (its ok flags stay 0).

For each face sample of deviation: the barycentric coordinates of the closest point in the hit
triangle (distance.barycentric: the same expressions in the same order), the texcoords and unit
normals interpolated on both sides (distance.blend), |uv difference| and the normal angle in
degrees (atan2(|u x v|, u.v)); *_ok is 1 where all six corners carry the attribute. The face
samples and UV distances are numpy's to the bit; a normal angle may differ in its last digit
(libm's atan2 against numpy's arctan2).

Bounds safety: every index read (triangles, hits, corners, attribute indices) is checked against
the length of the array it indexes, and every array's length against the others; an index out of
range raises ValueError before anything is returned.
"""

import numpy as np

from libc.math cimport atan2, sqrt
from libc.stdint cimport int64_t, uint8_t

cdef double DEGREES = 180.0 / 3.14159265358979323846
cdef double _none[3]


cdef inline double _clip(double x) noexcept nogil:
    # np.clip(x, 0, 1): NaN stays NaN
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


cdef inline double _dot3(const double* x, const double* y) noexcept nogil:
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]


cdef inline bint _barycentric(const double* P, const int64_t* tri, Py_ssize_t nv, const double* p,
                              double* w) noexcept nogil:
    """distance.barycentric for one point; False when a position index is out of range."""
    cdef int64_t i0 = tri[0], i1 = tri[1], i2 = tri[2]
    if i0 < 0 or i0 >= nv or i1 < 0 or i1 >= nv or i2 < 0 or i2 >= nv:
        return False
    cdef const double* a = P + 3 * i0
    cdef const double* b = P + 3 * i1
    cdef const double* c = P + 3 * i2
    cdef double v0[3]
    cdef double v1[3]
    cdef double v2[3]
    cdef int k
    for k in range(3):
        v0[k] = b[k] - a[k]
        v1[k] = c[k] - a[k]
        v2[k] = p[k] - a[k]
    cdef double d00 = _dot3(v0, v0), d01 = _dot3(v0, v1), d11 = _dot3(v1, v1)
    cdef double d20 = _dot3(v2, v0), d21 = _dot3(v2, v1)
    cdef double denom = d00 * d11 - d01 * d01
    cdef double floor = d00 * d11
    if not floor >= 1e-300:   # np.maximum(x, 1e-300): NaN propagates
        floor = floor if floor != floor else 1e-300
    cdef double best, dist, dx, dy, dz
    cdef const double* corner[3]
    cdef int nearest
    if denom > 1e-300 * floor:
        w[1] = (d11 * d20 - d01 * d21) / denom
        w[2] = (d00 * d21 - d01 * d20) / denom
        w[0] = 1 - w[1] - w[2]
    else:   # degenerate: the weights of the nearest corner (np.argmin: the first on ties)
        corner[0], corner[1], corner[2] = a, b, c
        nearest = 0
        for k in range(3):
            dx, dy, dz = corner[k][0] - p[0], corner[k][1] - p[1], corner[k][2] - p[2]
            dist = sqrt(dx * dx + dy * dy + dz * dz)
            if k == 0 or dist < best:
                best, nearest = dist, k
        w[0] = w[1] = w[2] = 0.0
        w[nearest] = 1.0
    for k in range(3):
        w[k] = _clip(w[k])
    return True


cdef inline int _blend(const int64_t* index, Py_ssize_t ni, const int64_t* corners, const double* values,
                       Py_ssize_t n, int d, const double* w,
                       double* out) noexcept nogil:
    """distance._interpolate for one triangle: 1 all three corners carry the attribute (out is
    the blend), 0 some does not, -1 an index out of range."""
    cdef int64_t c
    cdef int64_t idx[3]
    cdef int k, j
    for k in range(3):
        c = corners[k]
        if c < 0 or c >= ni:
            return -1
        idx[k] = index[c]
        if idx[k] >= n:
            return -1
    if idx[0] < 0 or idx[1] < 0 or idx[2] < 0:
        return 0
    for j in range(d):
        out[j] = (values[d * idx[0] + j] * w[0] + values[d * idx[1] + j] * w[1]
                  + values[d * idx[2] + j] * w[2])
    return 1


cdef const double* _rows(const double[:, ::1] values, int d, str name) except NULL:
    if values.shape[0] and values.shape[1] != d:
        raise ValueError(f"{name} must be (n, {d})")
    return &values[0, 0] if values.shape[0] else _none


def deviation(const int64_t[::1] triangle, const double[:, ::1] weights, const int64_t[::1] hit,
              const double[:, ::1] point, const double[:, ::1] target_positions,
              const int64_t[:, ::1] target_triangles, const int64_t[:, ::1] own_corners,
              const int64_t[:, ::1] target_corners,
              const int64_t[::1] own_uv_index, const double[:, ::1] own_uv,
              const int64_t[::1] target_uv_index, const double[:, ::1] target_uv,
              const int64_t[::1] own_normal_index, const double[:, ::1] own_normals,
              const int64_t[::1] target_normal_index, const double[:, ::1] target_normals):
    """UV distance and normal angle at every face sample (see the module docstring)."""
    cdef Py_ssize_t ns = triangle.shape[0], s
    if weights.shape[0] != ns or hit.shape[0] != ns or point.shape[0] != ns:
        raise ValueError("triangle, weights, hit and point must have one row per sample")
    if ns and (weights.shape[1] != 3 or point.shape[1] != 3):
        raise ValueError("weights and point must be (S, 3)")
    if target_triangles.shape[0] != target_corners.shape[0]:
        raise ValueError("target_triangles and target_corners must have one row per triangle")
    for rows, columns in ((target_positions.shape[0], target_positions.shape[1]),
                          (target_triangles.shape[0], target_triangles.shape[1]),
                          (own_corners.shape[0], own_corners.shape[1]),
                          (target_corners.shape[0], target_corners.shape[1])):
        if rows and columns != 3:
            raise ValueError("positions, triangles and corners must have 3 columns")
    cdef const double* P = _rows(target_positions, 3, "target_positions")
    cdef const double* UA = _rows(own_uv, 2, "own_uv")
    cdef const double* UB = _rows(target_uv, 2, "target_uv")
    cdef const double* NA = _rows(own_normals, 3, "own_normals")
    cdef const double* NB = _rows(target_normals, 3, "target_normals")
    cdef Py_ssize_t nv = target_positions.shape[0], nt = target_triangles.shape[0]
    cdef Py_ssize_t no = own_corners.shape[0]
    cdef bint want_uv = own_uv_index.shape[0] > 0 and target_uv_index.shape[0] > 0
    cdef bint want_normal = own_normal_index.shape[0] > 0 and target_normal_index.shape[0] > 0
    uv_arr, angle_arr = np.zeros(ns), np.zeros(ns)
    uv_ok_arr, angle_ok_arr = np.zeros(ns, np.uint8), np.zeros(ns, np.uint8)
    cdef double[::1] uv = uv_arr, angle = angle_arr
    cdef uint8_t[::1] uv_ok = uv_ok_arr, angle_ok = angle_ok_arr
    cdef double wt[3]
    cdef double mine[3]
    cdef double theirs[3]
    cdef double cross[3]
    cdef int64_t t, h
    cdef int ra, rb
    cdef bint bad = False
    with nogil:
        for s in range(ns):
            t, h = triangle[s], hit[s]
            if t < 0:
                continue
            if t >= no or h < 0 or h >= nt or not _barycentric(P, &target_triangles[h, 0], nv,
                                                                 &point[s, 0], wt):
                bad = True
                break
            if want_uv:
                ra = _blend(&own_uv_index[0], own_uv_index.shape[0], &own_corners[t, 0],
                            UA, own_uv.shape[0], 2, &weights[s, 0], mine)
                rb = _blend(&target_uv_index[0], target_uv_index.shape[0], &target_corners[h, 0],
                            UB, target_uv.shape[0], 2, wt, theirs)
                if ra < 0 or rb < 0:
                    bad = True
                    break
                if ra and rb:
                    uv_ok[s] = 1
                    uv[s] = sqrt((mine[0] - theirs[0]) * (mine[0] - theirs[0])
                                 + (mine[1] - theirs[1]) * (mine[1] - theirs[1]))
            if want_normal:
                ra = _blend(&own_normal_index[0], own_normal_index.shape[0], &own_corners[t, 0],
                            NA, own_normals.shape[0], 3, &weights[s, 0], mine)
                rb = _blend(&target_normal_index[0], target_normal_index.shape[0],
                            &target_corners[h, 0], NB, target_normals.shape[0], 3, wt, theirs)
                if ra < 0 or rb < 0:
                    bad = True
                    break
                if ra and rb:
                    angle_ok[s] = 1
                    cross[0] = mine[1] * theirs[2] - mine[2] * theirs[1]
                    cross[1] = mine[2] * theirs[0] - mine[0] * theirs[2]
                    cross[2] = mine[0] * theirs[1] - mine[1] * theirs[0]
                    angle[s] = atan2(sqrt(_dot3(cross, cross)), _dot3(mine, theirs)) * DEGREES
    if bad:
        raise ValueError(f"an index is out of range at sample {s}")
    return uv_arr, uv_ok_arr, angle_arr, angle_ok_arr


def face_samples(const double[::1] cumulative, const double[::1] strata, const double[::1] r1,
                 const double[::1] r2, const double[:, ::1] positions, const int64_t[:, ::1] triangles,
                 double[:, ::1] xyz, int64_t[::1] triangle, double[:, ::1] weights, Py_ssize_t offset):
    """The n = len(strata) face samples into rows offset.. of xyz, triangle, weights (see the module)."""
    cdef Py_ssize_t n = strata.shape[0], nt = triangles.shape[0], nv = positions.shape[0], i, j = 0, k
    cdef Py_ssize_t t = 0
    if cumulative.shape[0] != nt or nt == 0:
        raise ValueError("cumulative must have one entry per triangle (and there must be one)")
    if r1.shape[0] != n or r2.shape[0] != n:
        raise ValueError("r1 and r2 must have one entry per stratum")
    if triangles.shape[1] != 3 or (nv and positions.shape[1] != 3):
        raise ValueError("positions and triangles must be (n, 3)")
    if offset < 0 or xyz.shape[0] < offset + n or triangle.shape[0] != xyz.shape[0] \
            or weights.shape[0] != xyz.shape[0] or xyz.shape[1] != 3 or weights.shape[1] != 3:
        raise ValueError("xyz, triangle and weights must have offset + n rows of 3 (1) columns")
    cdef const double* P = _rows(positions, 3, "positions")
    cdef const int64_t* tri
    cdef const double* c[3]
    cdef double x, previous = -1.0, root, w0, w1, w2
    cdef bint bad = False
    with nogil:
        for i in range(n):
            x = strata[i]
            if not x >= previous:   # not ascending (never, by construction): walk again from 0
                j = 0
            previous = x
            while j < nt and cumulative[j] <= x:
                j += 1
            t = j if j < nt and x == x else nt - 1   # NaN sorts last in np.searchsorted
            tri = &triangles[t, 0]
            for k in range(3):
                if tri[k] < 0 or tri[k] >= nv:
                    bad = True
                    break
                c[k] = P + 3 * tri[k]
            if bad:
                break
            root = sqrt(r1[i])
            w0, w1, w2 = 1 - root, root * (1 - r2[i]), root * r2[i]
            triangle[offset + i] = t
            weights[offset + i, 0], weights[offset + i, 1], weights[offset + i, 2] = w0, w1, w2
            for k in range(3):
                xyz[offset + i, k] = c[0][k] * w0 + c[1][k] * w1 + c[2][k] * w2
    if bad:
        raise ValueError(f"a position index is out of range in triangle {t}")
