# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native per-corner passes of the lint rules (meshtool/ops/lint/context.py and the MT4xx rules).
Each computes what its numpy code computes, with the same expressions in the same order: the same bits. A dot
product of three terms is summed as np.einsum("ij,ij->i") sums it, (x + z) + y; context.native()
checks that on sample rows when it loads this module and uses numpy when they differ.

    side_lengths(corner_position, face_start, positions) -> float64 (C,)
        length of each corner's outgoing side |p[next corner] - p[corner]|
    normals_against(corner_normal, face_start, normals, face_normals) -> (count (F,) int64,
        low (F,) float64): per face, how many corners' normals point against the face normal
        (cos < 0, cos = n . face_normal / |n|, 0 for a zero normal) and the least such cos (1.0
        where none does)

Bounds safety: face_start must rise strictly from 0 to C, positions lie in [0, V), normal
indices in [-1, N) (checked, ValueError otherwise).
"""

import numpy as np

from libc.math cimport sqrt
from libc.stdint cimport int64_t

from meshtool.core._face_geometry cimport check_connectivity, face_start_bad


def side_lengths(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                 const double[:, ::1] positions):
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1, f, c, end
    cdef bint tri
    if positions.shape[1] != 3:
        raise ValueError("positions must be (V, 3)")
    check_connectivity(corner_position, face_start, positions.shape[0], &tri)
    out_arr = np.empty(nc, dtype=np.float64)
    cdef double[::1] out = out_arr
    cdef double dx, dy, dz
    cdef int64_t a, b
    with nogil:
        for f in range(nf):
            end = face_start[f + 1]
            for c in range(face_start[f], end):
                a = corner_position[c]
                b = corner_position[c + 1 if c + 1 < end else face_start[f]]
                dx = positions[b, 0] - positions[a, 0]
                dy = positions[b, 1] - positions[a, 1]
                dz = positions[b, 2] - positions[a, 2]
                out[c] = sqrt((dx * dx + dz * dz) + dy * dy)
    return out_arr


def normals_against(const int64_t[::1] corner_normal, const int64_t[::1] face_start,
                    const double[:, ::1] normals, const double[:, ::1] face_normals):
    cdef Py_ssize_t nc = corner_normal.shape[0], nf = face_start.shape[0] - 1, f, c
    cdef Py_ssize_t nn = normals.shape[0]
    cdef bint bad = 0
    if normals.shape[1] != 3 or face_normals.shape[1] != 3 or face_normals.shape[0] != nf or nf < 0:
        raise ValueError("normals_against: normals and face_normals must be (N, 3) and (F, 3)")
    with nogil:
        bad = face_start_bad(face_start, nc)
        for c in range(nc):
            if corner_normal[c] < -1 or corner_normal[c] >= nn:
                bad = 1
    if bad:
        raise ValueError("normals_against: face_start must rise from 0 to C, normals lie in [-1, N)")
    count_arr = np.zeros(nf, dtype=np.int64)
    low_arr = np.ones(nf, dtype=np.float64)
    cdef int64_t[::1] count = count_arr
    cdef double[::1] low = low_arr
    cdef double nx, ny, nz, length, dot, cos
    cdef int64_t k
    with nogil:
        for f in range(nf):
            for c in range(face_start[f], face_start[f + 1]):
                k = corner_normal[c]
                if k < 0:
                    continue
                nx = normals[k, 0]
                ny = normals[k, 1]
                nz = normals[k, 2]
                length = sqrt((nx * nx + nz * nz) + ny * ny)
                dot = (nx * face_normals[f, 0] + nz * face_normals[f, 2]) + ny * face_normals[f, 1]
                cos = dot / length if length > 0 else 0.0
                if cos < 0:
                    count[f] += 1
                    if cos < low[f]:
                        low[f] = cos
    return count_arr, low_arr
