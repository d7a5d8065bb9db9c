# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loops of render: a z-buffer rasterizer that writes a visibility buffer.

numpy would have to materialize every candidate pixel of every triangle's bounding box before the
depth test (tens of millions for a 1M-triangle mesh); these loops test as they go, in one nogil pass.

    triangles(xyz, tri, ids, depth)
        xyz    (V, 3) float64 screen coordinates: x, y in pixels (pixel (i, j) has its centre at
               x = i + 0.5, y = j + 0.5; y grows downwards), z the depth (smaller is nearer)
        tri    (T, 3) int64 rows of xyz
        ids    (H, W) int32 visibility buffer, -1 where nothing was drawn: the nearest triangle
        depth  (H, W) float64 z-buffer (start at +inf)
        A pixel is covered when its centre is inside the triangle or on an edge (either winding:
        back faces are drawn, the shading turns their normals round); the edge functions are
        computed the same way for both triangles of a side, so a closed mesh has no cracks. Equal depths keep the
        triangle drawn first, so the picture depends only on the input order: deterministic.
    segments(xyz, seg, width, bias, ids, depth, line_depth)
        seg    (S, 2) int64 rows of xyz; each is drawn as a `width`-pixel line (a square brush at
               the centre of every pixel column, or row, along its longer axis) where it is no more than `bias` behind the
               surface in `depth`; ids (H, W) int32 gets the segment, line_depth the line's depth
    points(xyz, index, width, bias, ids, depth, line_depth)
        the same for single positions (a width x width square each)

Bounds safety: every row of tri/seg/index is checked against len(xyz) first (ValueError).
"""

import numpy as np

from libc.math cimport ceil, floor, fabs
from libc.stdint cimport int32_t, int64_t


def _check(const int64_t[:, ::1] rows, Py_ssize_t n):
    cdef Py_ssize_t i, k
    for i in range(rows.shape[0]):
        for k in range(rows.shape[1]):
            if rows[i, k] < 0 or rows[i, k] >= n:
                raise ValueError(f"row {i} names point {rows[i, k]} of {n}")


def triangles(const double[:, ::1] xyz, const int64_t[:, ::1] tri, int32_t[:, ::1] ids,
              double[:, ::1] depth):
    if xyz.shape[1] != 3 or tri.shape[1] != 3 or ids.shape[0] != depth.shape[0] \
            or ids.shape[1] != depth.shape[1]:
        raise ValueError("shape mismatch")
    _check(tri, xyz.shape[0])
    with nogil:
        _triangles(xyz, tri, ids, depth)


cdef inline double _edge(const double[:, ::1] xyz, int64_t p, int64_t q, double px,
                         double py) noexcept nogil:
    # twice the signed area of (p, q, pixel), always computed from the lower-numbered end: the two
    # triangles on a shared side get exactly opposite values, so no pixel centre on it falls
    # through a crack between them (watertight)
    cdef double s = 1.0
    cdef int64_t t
    if q < p:
        t = p; p = q; q = t
        s = -1.0
    return s * ((xyz[q, 0] - xyz[p, 0]) * (py - xyz[p, 1]) - (xyz[q, 1] - xyz[p, 1]) * (px - xyz[p, 0]))


cdef void _triangles(const double[:, ::1] xyz, const int64_t[:, ::1] tri, int32_t[:, ::1] ids,
                     double[:, ::1] depth) noexcept nogil:
    cdef Py_ssize_t t, i, j, i0, i1, j0, j1
    cdef Py_ssize_t H = ids.shape[0], W = ids.shape[1]
    cdef int64_t a, b, c
    cdef double area, px, py, w0, w1, w2, z, lox, hix, loy, hiy
    for t in range(tri.shape[0]):
        a = tri[t, 0]; b = tri[t, 1]; c = tri[t, 2]
        area = _edge(xyz, a, b, xyz[c, 0], xyz[c, 1])
        if area == 0 or area != area:
            continue
        lox = min(xyz[a, 0], min(xyz[b, 0], xyz[c, 0])); hix = max(xyz[a, 0], max(xyz[b, 0], xyz[c, 0]))
        loy = min(xyz[a, 1], min(xyz[b, 1], xyz[c, 1])); hiy = max(xyz[a, 1], max(xyz[b, 1], xyz[c, 1]))
        # pixels whose centres can lie inside: i + 0.5 in [min x, max x]
        i0 = <Py_ssize_t>max(ceil(lox - 0.5), 0.0)
        i1 = <Py_ssize_t>min(floor(hix - 0.5), W - 1.0)
        j0 = <Py_ssize_t>max(ceil(loy - 0.5), 0.0)
        j1 = <Py_ssize_t>min(floor(hiy - 0.5), H - 1.0)
        for j in range(j0, j1 + 1):
            py = j + 0.5
            for i in range(i0, i1 + 1):
                px = i + 0.5
                w0 = _edge(xyz, b, c, px, py)
                w1 = _edge(xyz, c, a, px, py)
                w2 = _edge(xyz, a, b, px, py)
                if area < 0:
                    w0 = -w0; w1 = -w1; w2 = -w2
                if w0 < 0 or w1 < 0 or w2 < 0:
                    continue
                z = (w0 * xyz[a, 2] + w1 * xyz[b, 2] + w2 * xyz[c, 2]) / (w0 + w1 + w2)
                if z < depth[j, i]:
                    depth[j, i] = z
                    ids[j, i] = <int32_t>t


cdef inline void _dab(double x, double y, double z, int width, double bias, int32_t value,
                      int32_t[:, ::1] ids, const double[:, ::1] depth,
                      double[:, ::1] line_depth) noexcept nogil:
    cdef Py_ssize_t H = ids.shape[0], W = ids.shape[1], i, j
    cdef Py_ssize_t i0 = <Py_ssize_t>floor(x - 0.5 * (width - 1))
    cdef Py_ssize_t j0 = <Py_ssize_t>floor(y - 0.5 * (width - 1))
    for j in range(max(j0, 0), min(j0 + width, H)):
        for i in range(max(i0, 0), min(i0 + width, W)):
            if z <= depth[j, i] + bias and z < line_depth[j, i]:
                line_depth[j, i] = z
                ids[j, i] = value


def segments(const double[:, ::1] xyz, const int64_t[:, ::1] seg, int width, double bias,
             int32_t[:, ::1] ids, const double[:, ::1] depth, double[:, ::1] line_depth):
    if seg.shape[1] != 2:
        raise ValueError("segments must be (S, 2)")
    _check(seg, xyz.shape[0])
    cdef Py_ssize_t s, k, k0, k1
    cdef double ax, ay, az, bx, by, bz, f, dx, dy
    with nogil:
        for s in range(seg.shape[0]):
            ax = xyz[seg[s, 0], 0]; ay = xyz[seg[s, 0], 1]; az = xyz[seg[s, 0], 2]
            bx = xyz[seg[s, 1], 0]; by = xyz[seg[s, 1], 1]; bz = xyz[seg[s, 1], 2]
            dx = bx - ax
            dy = by - ay
            if fabs(dx) >= fabs(dy):   # one step per pixel column, at the column's centre
                k0 = <Py_ssize_t>floor(min(ax, bx))
                k1 = <Py_ssize_t>floor(max(ax, bx))
                for k in range(max(k0, -1), min(k1, ids.shape[1]) + 1):
                    f = min(max((k + 0.5 - ax) / dx, 0.0), 1.0) if dx != 0 else 0.0
                    _dab(ax + f * dx, ay + f * dy, az + f * (bz - az), width, bias, <int32_t>s,
                         ids, depth, line_depth)
            else:                      # one step per pixel row
                k0 = <Py_ssize_t>floor(min(ay, by))
                k1 = <Py_ssize_t>floor(max(ay, by))
                for k in range(max(k0, -1), min(k1, ids.shape[0]) + 1):
                    f = min(max((k + 0.5 - ay) / dy, 0.0), 1.0)
                    _dab(ax + f * dx, ay + f * dy, az + f * (bz - az), width, bias, <int32_t>s,
                         ids, depth, line_depth)


def points(const double[:, ::1] xyz, const int64_t[:, ::1] index, int width, double bias,
           int32_t[:, ::1] ids, const double[:, ::1] depth, double[:, ::1] line_depth):
    _check(index, xyz.shape[0])
    cdef Py_ssize_t s
    with nogil:
        for s in range(index.shape[0]):
            _dab(xyz[index[s, 0], 0], xyz[index[s, 0], 1], xyz[index[s, 0], 2], width, bias,
                 <int32_t>s, ids, depth, line_depth)
