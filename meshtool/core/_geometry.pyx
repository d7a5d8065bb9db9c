# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native face geometry (core/_face_geometry.pxd's kernels over every face), for core/geometry.py.

    face_geometry(corner_position, face_start, positions, want_angles, want_vectors)
        -> dict: record (F, 4) float64 with columns RECORD_UX, RECORD_UY, RECORD_UZ (unit normal, 0
           for a degenerate face) and RECORD_LENGTH (|Newell vector|); degenerate (F,) uint8;
           angles (C,) or None; vectors (F, 3) or None; is_triangles; n_degenerate

DEGENERATE_SINE is the threshold the kernels were compiled with (core/geometry.py asserts it).
Bounds safety: positions must index [0, V) and face_start rise strictly from 0 to C (checked).
"""

import numpy as np

from libc.stdint cimport int64_t, uint8_t

from meshtool.core._face_geometry cimport DEGENERATE_SINE as _SINE
from meshtool.core._face_geometry cimport Face, check_connectivity, face_of

RECORD_UX = 0
RECORD_UY = 1
RECORD_UZ = 2
RECORD_LENGTH = 3
DEGENERATE_SINE = _SINE

cdef double _no_positions[3]


def face_geometry(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                  const double[:, ::1] positions, bint want_angles, bint want_vectors):
    """Per-face unit normals, lengths and degeneracy (and corner angles, Newell vectors)."""
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1, f
    cdef bint tri
    if positions.shape[1] != 3:
        raise ValueError("positions must be (V, 3)")
    cdef const double* P = &positions[0, 0] if positions.shape[0] else _no_positions
    check_connectivity(corner_position, face_start, positions.shape[0], &tri)
    record_arr = np.empty((nf, 4), dtype=np.float64)
    degenerate_arr = np.empty(nf, dtype=np.uint8)
    angles_arr = np.empty(nc if want_angles else 0, dtype=np.float64)
    vectors_arr = np.empty((nf if want_vectors else 0, 3), dtype=np.float64)
    cdef double[:, ::1] record = record_arr
    cdef uint8_t[::1] degenerate = degenerate_arr
    cdef double[::1] angles = angles_arr
    cdef double[:, ::1] vectors = vectors_arr
    cdef const int64_t* cp = &corner_position[0] if nc else NULL
    cdef const int64_t* fs = &face_start[0]
    cdef Face g
    cdef Py_ssize_t n_degenerate = 0
    with nogil:
        for f in range(nf):
            face_of(P, cp, fs, f, tri, &g, &angles[fs[f]] if want_angles else NULL)
            record[f, 0] = g.ux
            record[f, 1] = g.uy
            record[f, 2] = g.uz
            record[f, 3] = g.length
            degenerate[f] = g.degenerate
            n_degenerate += g.degenerate
            if want_vectors:
                vectors[f, 0] = g.vx
                vectors[f, 1] = g.vy
                vectors[f, 2] = g.vz
    return {"record": record_arr, "degenerate": degenerate_arr,
            "angles": angles_arr if want_angles else None,
            "vectors": vectors_arr if want_vectors else None,
            "is_triangles": bool(tri), "n_degenerate": int(n_degenerate)}
