# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native byte builders of the binary writers (STL records, PLY vertex and face rows): one pass
over the mesh, each value converted once and stored straight into the output buffer, instead of
numpy assignments into strided, unaligned structured fields (several passes and temporaries).

Each builder fills one range of rows (first, last) from `offset` of `out`, so that a writer can
format a big mesh block by block into one small reused buffer (meshtool.formats.blocks) instead of
building the whole file in memory.

    stl_records(P, corners, out, offset, first=0, last=-1)
        P        (V, 3) float64 C-contiguous   positions
        corners  (3F,)  int64                  triangle corners (position indices)
        out      uint8 buffer                  50 bytes per facet (facets first .. last - 1; last
                                               -1: F) written from `offset`: the unit normal
                                               (core/_face_geometry.pxd's triangle_geometry, the
                                               numbers FaceGeometry gives), the three vertices,
                                               all float32 little-endian, attribute 0
    ply_vertices(P, N, T, C, out, offset, double_p, double_n, double_t, first=0, last=-1)
            -> (rounded, overflow)
        P (V, 3), N (V, 3) or (0, 3), T (V, >= 2) or (0, 2) float64; C (V, 3) or (0, 3) uint8
        one row per vertex (vertices first .. last - 1): x y z [nx ny nz] [s t] [red green blue],
        each group float32 (or float64 where double_* is set); rounded / overflow: per group
        (positions, normals, texcoords) how many values float32 changed / turned infinite (0 for
        a float64 group)
    ply_faces(start, corners, out, offset, count_bytes, first=0) -> (next face, bytes written)
        start (F + 1,), corners (C,) int64 CSR; rows 'count v0 v1 ...' from face `first`, as many
        whole rows as fit in out[offset:]: count uint8 (count_bytes 1) or int32 (4), the values
        int32; every value must be in [0, 2**31)
    ply_triangles(corners, out, offset, first=0, last=-1)
        ply_faces' rows when every face has 3 corners: '3 v0 v1 v2' (13 bytes), face_start unread
    degree_range(start) -> (smallest, largest) face size
    span32(a) -> (smallest, largest) of an int32 array (one pass when it is constant)
    narrow_indices(index, out, offset, size, first=0, last=-1)
        int64 indices as uint16 / uint32 (glTF's index buffer), block by block
    float32_overflows(X) -> int
        how many finite values of X (n, k) float64 float32 turns infinite (ply_vertices' overflow
        count, for a writer that must know before it writes the header)

Bounds safety: every index is checked against its table (and the buffer's length against what is
written) before anything is written; a bad one is a ValueError. The bytes are little-endian: the
Python side uses these kernels only on a little-endian machine (numpy code elsewhere).
"""

from libc.stdint cimport int32_t, int64_t, uint8_t, uint16_t, uint32_t, uint64_t
from libc.string cimport memcpy, memset
from libc.math cimport INFINITY, fabs, sqrt

from meshtool.core._face_geometry cimport Face, triangle_geometry


cdef inline bint _bad_indices(const int64_t[::1] index, Py_ssize_t n) noexcept nogil:
    cdef Py_ssize_t i
    cdef int64_t bad = 0
    for i in range(index.shape[0]):
        bad |= (index[i] < 0) | (index[i] >= n)
    return bad != 0


cdef inline Py_ssize_t _range(Py_ssize_t n, Py_ssize_t first, Py_ssize_t last, str what) except -1:
    """last (-1: n), after checking 0 <= first <= last <= n."""
    if last < 0:
        last = n
    if first < 0 or first > last or last > n:
        raise ValueError(f"{what}: rows {first} .. {last} are not within 0 .. {n}")
    return last


def stl_records(const double[:, ::1] P, const int64_t[::1] corners, uint8_t[::1] out, Py_ssize_t offset,
                Py_ssize_t first=0, Py_ssize_t last=-1):
    cdef Py_ssize_t nf, f, k
    cdef Face g
    cdef float rec[12]
    cdef uint16_t zero = 0
    cdef uint8_t* at
    cdef const double* pos
    if corners.shape[0] % 3 or P.shape[1] != 3:
        raise ValueError("stl_records: corners must be 3 per facet, positions (V, 3)")
    last = _range(corners.shape[0] // 3, first, last, "stl_records")
    nf = last - first
    if offset < 0 or out.shape[0] < offset + 50 * nf:
        raise ValueError("stl_records: the output buffer is too short")
    if _bad_indices(corners[3 * first:3 * last], P.shape[0]):
        raise ValueError("stl_records: a corner index is out of range")
    if nf == 0:
        return
    pos = &P[0, 0]
    with nogil:
        for f in range(first, last):
            triangle_geometry(pos, corners[3 * f], corners[3 * f + 1], corners[3 * f + 2], &g, NULL)
            rec[0] = <float>g.ux
            rec[1] = <float>g.uy
            rec[2] = <float>g.uz
            for k in range(3):
                rec[3 + 3 * k] = <float>pos[3 * corners[3 * f + k]]
                rec[4 + 3 * k] = <float>pos[3 * corners[3 * f + k] + 1]
                rec[5 + 3 * k] = <float>pos[3 * corners[3 * f + k] + 2]
            at = &out[offset + 50 * (f - first)]
            memcpy(at, rec, 48)
            memcpy(at + 48, &zero, 2)


cdef inline Py_ssize_t _put(uint8_t* at, double x, bint wide, Py_ssize_t* rounded,
                            Py_ssize_t* overflow) noexcept nogil:
    """Store x as float64 (wide) or float32 at `at`; the bytes written. Counts a float32 that
    differs from x (NaN never: it has no value to keep) and a finite x that became infinite."""
    cdef float f
    if wide:
        memcpy(at, &x, 8)
        return 8
    f = <float>x
    memcpy(at, &f, 4)
    if <double>f != x and x == x:
        rounded[0] += 1
        if f - f != 0 and x - x == 0:
            overflow[0] += 1
    return 4


cdef inline Py_ssize_t _float_at(uint8_t* at, double x, Py_ssize_t* overflow) noexcept nogil:
    """_put's float32 case: x stored as float32 at `at`; 1 when that changed x (never for NaN),
    and a finite x that became infinite counted in overflow. Branchy on purpose: the branch is
    predictable but for rounded texcoords, and a branchless count costs twice the instructions."""
    cdef float f = <float>x
    memcpy(at, &f, 4)
    if <double>f != x and x == x:
        if f - f != 0 and x - x == 0:
            overflow[0] += 1
        return 1
    return 0


cdef void _float_rows(const double[:, :] P, const double[:, :] N, const double[:, :] T, bint has_n,
                      bint has_t, uint8_t* at, Py_ssize_t first, Py_ssize_t last, Py_ssize_t* rp,
                      Py_ssize_t* rn, Py_ssize_t* rt, Py_ssize_t* op, Py_ssize_t* on,
                      Py_ssize_t* ot) noexcept nogil:
    """ply_vertices' rows when every group is float32 and there are no colours: x y z [nx ny nz]
    [s t], each value stored straight into the row (a row built in a small array and copied
    whole waits on store forwarding), the counts in locals (through the pointers, every value
    would wait on a store)."""
    cdef Py_ssize_t i, r0 = 0, r1 = 0, r2 = 0, o0 = 0, o1 = 0, o2 = 0
    cdef Py_ssize_t width = 4 * (3 + 3 * has_n + 2 * has_t), t = 24 if has_n else 12
    for i in range(first, last):
        r0 += _float_at(at, P[i, 0], &o0) + _float_at(at + 4, P[i, 1], &o0) + _float_at(at + 8, P[i, 2], &o0)
        if has_n:
            r1 += _float_at(at + 12, N[i, 0], &o1) + _float_at(at + 16, N[i, 1], &o1) \
                + _float_at(at + 20, N[i, 2], &o1)
        if has_t:
            r2 += _float_at(at + t, T[i, 0], &o2) + _float_at(at + t + 4, T[i, 1], &o2)
        at += width
    rp[0] += r0
    rn[0] += r1
    rt[0] += r2
    op[0] += o0
    on[0] += o1
    ot[0] += o2


def ply_vertices(const double[:, :] P, const double[:, :] N, const double[:, :] T, const uint8_t[:, :] C,
                 uint8_t[::1] out, Py_ssize_t offset, bint double_p, bint double_n, bint double_t,
                 Py_ssize_t first=0, Py_ssize_t last=-1):
    cdef Py_ssize_t n = P.shape[0], i, at = offset, k
    cdef bint has_n = N.shape[0] > 0, has_t = T.shape[0] > 0, has_c = C.shape[0] > 0
    cdef Py_ssize_t row = 3 * (8 if double_p else 4)
    cdef Py_ssize_t rp = 0, rn = 0, rt = 0, op = 0, on = 0, ot = 0
    cdef uint8_t* base
    if P.shape[1] < 3 or (has_n and (N.shape[0] != n or N.shape[1] < 3)) \
            or (has_t and (T.shape[0] != n or T.shape[1] < 2)) or (has_c and (C.shape[0] != n or C.shape[1] < 3)):
        raise ValueError("ply_vertices: every table needs one row per vertex (or none)")
    row += (3 * (8 if double_n else 4)) if has_n else 0
    row += (2 * (8 if double_t else 4)) if has_t else 0
    row += 3 if has_c else 0
    last = _range(n, first, last, "ply_vertices")
    if offset < 0 or out.shape[0] < offset + (last - first) * row:
        raise ValueError("ply_vertices: the output buffer is too short")
    if last == first:
        return (0, 0, 0), (0, 0, 0)
    base = &out[0]
    if not (double_p or double_n or double_t or has_c) and P.strides[1] == 8 \
            and (not has_n or N.strides[1] == 8) and (not has_t or T.strides[1] == 8):
        with nogil:
            _float_rows(P, N, T, has_n, has_t, base + offset, first, last, &rp, &rn, &rt, &op, &on, &ot)
        return (rp, rn, rt), (op, on, ot)
    with nogil:
        for i in range(first, last):
            for k in range(3):
                at += _put(base + at, P[i, k], double_p, &rp, &op)
            if has_n:
                for k in range(3):
                    at += _put(base + at, N[i, k], double_n, &rn, &on)
            if has_t:
                for k in range(2):
                    at += _put(base + at, T[i, k], double_t, &rt, &ot)
            if has_c:
                for k in range(3):
                    base[at + k] = C[i, k]
                at += 3
    return (rp, rn, rt), (op, on, ot)


def ply_faces(const int64_t[::1] start, const int64_t[::1] corners, uint8_t[::1] out, Py_ssize_t offset,
              int count_bytes, Py_ssize_t first=0):
    cdef Py_ssize_t nf = start.shape[0] - 1, f, c, room
    cdef int64_t deg, bad = 0, limit = 255 if count_bytes == 1 else 2147483647
    cdef int32_t word
    cdef uint8_t* at
    cdef uint8_t* begin
    if count_bytes != 1 and count_bytes != 4:
        raise ValueError("ply_faces: count_bytes must be 1 or 4")
    if nf < 0 or start[0] != 0 or start[nf] != corners.shape[0]:
        raise ValueError("ply_faces: start must run from 0 to the number of corners")
    if first < 0 or first > nf:
        raise ValueError("ply_faces: the first face is not within the faces")
    if offset < 0 or offset > out.shape[0]:
        raise ValueError("ply_faces: the output buffer is too short")
    if first == nf:
        return first, 0
    room = out.shape[0] - offset
    begin = &out[0] + offset
    at = begin
    with nogil:
        # checked as written (start is monotone from 0 to C when no degree is negative, so every
        # corner read is in range); a bad value is raised after, the buffer then discarded
        for f in range(first, nf):
            deg = start[f + 1] - start[f]
            bad |= (deg < 0) | (deg > limit)
            if bad:
                break
            if count_bytes + 4 * deg > room - (at - begin):
                break   # the row does not fit: the caller writes this block and goes on from f
            if count_bytes == 1:
                at[0] = <uint8_t>deg
            else:
                word = <int32_t>deg
                memcpy(at, &word, 4)
            at += count_bytes
            for c in range(start[f], start[f + 1]):
                bad |= (corners[c] < 0) | (corners[c] > 2147483647)
                word = <int32_t>corners[c]
                memcpy(at, &word, 4)
                at += 4
        else:
            f = nf
    if bad:
        raise ValueError("ply_faces: a face size or corner index does not fit its PLY type")
    return f, at - begin


def float32_overflows(const double[:, :] X):
    cdef Py_ssize_t i, k, count = 0
    cdef float f
    cdef double x
    with nogil:
        for i in range(X.shape[0]):
            for k in range(X.shape[1]):
                x = X[i, k]
                f = <float>x
                if f - f != 0 and x - x == 0:
                    count += 1
    return count


def ply_triangles(const int64_t[::1] corners, uint8_t[::1] out, Py_ssize_t offset, Py_ssize_t first=0,
                  Py_ssize_t last=-1):
    """ply_faces' rows for faces first .. last - 1 of a mesh whose faces all have 3 corners (3 per
    face in `corners`): '3 v0 v1 v2', uint8 and int32, 13 bytes each."""
    cdef Py_ssize_t f, k
    cdef uint64_t bad = 0
    cdef int64_t c
    cdef int32_t word
    cdef uint8_t* at
    if corners.shape[0] % 3:
        raise ValueError("ply_triangles: corners must be 3 per face")
    last = _range(corners.shape[0] // 3, first, last, "ply_triangles")
    if offset < 0 or out.shape[0] < offset + 13 * (last - first):
        raise ValueError("ply_triangles: the output buffer is too short")
    if last == first:
        return
    at = &out[offset]
    with nogil:
        for f in range(first, last):
            at[0] = 3
            for k in range(3):   # each word stored on its own (one 12-byte copy of a small
                c = corners[3 * f + k]   # array waits on store forwarding)
                bad |= <uint64_t>c
                word = <int32_t>c
                memcpy(at + 1 + 4 * k, &word, 4)
            at += 13
    if bad >> 31:   # a negative index or one past 2**31 - 1 sets a bit from 31 up
        raise ValueError("ply_triangles: a corner index does not fit its PLY type")


def degree_range(const int64_t[::1] start):
    """(smallest, largest) start[f + 1] - start[f] ((0, 0) for no faces)."""
    cdef Py_ssize_t f
    cdef int64_t lo, hi, d
    if start.shape[0] < 2:
        return 0, 0
    lo = hi = start[1] - start[0]
    with nogil:
        for f in range(1, start.shape[0] - 1):
            d = start[f + 1] - start[f]
            lo = d if d < lo else lo
            hi = d if d > hi else hi
    return lo, hi


def max_degree(const int64_t[::1] start):
    """The largest start[f + 1] - start[f] (0 for no faces)."""
    cdef Py_ssize_t f
    cdef int64_t best = 0
    with nogil:
        for f in range(start.shape[0] - 1):
            if start[f + 1] - start[f] > best:
                best = start[f + 1] - start[f]
    return best


def mark_used(const int64_t[::1] index, uint8_t[::1] used):
    """used[i] = 1 for every i in index (each in [0, len(used))); returns how many entries of
    `used` are 1 afterwards. Checked as it goes (one pass over index): at a bad index `used` is
    cleared again and nothing is left written."""
    cdef Py_ssize_t i, n = used.shape[0], count = 0
    cdef int64_t j
    cdef bint bad = False
    with nogil:
        for i in range(index.shape[0]):
            j = index[i]
            if <uint64_t>j >= <uint64_t>n:
                bad = True
                break
            used[j] = 1
        if bad:
            if n:
                memset(&used[0], 0, n)
        else:
            for i in range(n):
                count += used[i]
    if bad:
        raise ValueError("mark_used: an index is out of range")
    return count


def span32(const int32_t[::1] a):
    """(smallest, largest) of a ((0, -1) when empty). A constant array (a mesh without objects,
    groups or materials: all -1) is known from one vectorised pass; else numpy's min and max."""
    cdef Py_ssize_t i
    cdef int32_t first
    cdef uint32_t differ = 0
    if a.shape[0] == 0:
        return 0, -1
    first = a[0]
    with nogil:
        for i in range(a.shape[0]):
            differ |= <uint32_t>(a[i] ^ first)
    if differ == 0:
        return first, first
    import numpy
    values = numpy.asarray(a)
    return int(values.min()), int(values.max())


def narrow_indices(const int64_t[::1] index, uint8_t[::1] out, Py_ssize_t offset, int size,
                   Py_ssize_t first=0, Py_ssize_t last=-1):
    """index[first:last] as uint16 (size 2) or uint32 (size 4) little-endian at out[offset:], as
    numpy's astype converts (the caller knows every index fits)."""
    cdef Py_ssize_t i
    cdef uint16_t h
    cdef uint32_t w
    cdef uint8_t* at
    if size != 2 and size != 4:
        raise ValueError("narrow_indices: size must be 2 or 4")
    last = _range(index.shape[0], first, last, "narrow_indices")
    if offset < 0 or out.shape[0] < offset + size * (last - first):
        raise ValueError("narrow_indices: the output buffer is too short")
    if last == first:
        return
    at = &out[offset]
    with nogil:
        if size == 2 and (<size_t>at) % 2 == 0:   # aligned (a block's start): typed, vectorised
            for i in range(first, last):
                (<uint16_t*>at)[i - first] = <uint16_t>index[i]
        elif size == 4 and (<size_t>at) % 4 == 0:
            for i in range(first, last):
                (<uint32_t*>at)[i - first] = <uint32_t>index[i]
        elif size == 2:
            for i in range(first, last):
                h = <uint16_t>index[i]
                memcpy(at, &h, 2)
                at += 2
        else:
            for i in range(first, last):
                w = <uint32_t>index[i]
                memcpy(at, &w, 4)
                at += 4


def gltf_vertices(const double[:, :] P, const double[:, :] N, const double[:, :] T,
                  float[:, ::1] out_p, float[:, ::1] out_n, float[:, ::1] out_t, double tolerance):
    """float32 POSITION (and its bounds, of the float32 values), NORMAL, TEXCOORD_0 (u, 1 - v)
    of the vertices: out_* (n, 3 | 3 | 2), N and T (0, k) when absent. Returns (min (3,), max (3,),
    non-unit normals): a normal whose length differs from 1 by more than `tolerance` (or is NaN)
    is counted, and the caller writes the normals its own way (normalised, with a warning)."""
    cdef Py_ssize_t n = P.shape[0], i, k, bad = 0
    cdef bint has_n = N.shape[0] > 0, has_t = T.shape[0] > 0
    cdef float lo[3]
    cdef float hi[3]
    cdef float f
    cdef double length
    if P.shape[1] < 3 or out_p.shape[0] != n or out_p.shape[1] != 3 \
            or (has_n and (N.shape[0] != n or N.shape[1] < 3 or out_n.shape[0] != n or out_n.shape[1] != 3)) \
            or (has_t and (T.shape[0] != n or T.shape[1] < 2 or out_t.shape[0] != n or out_t.shape[1] != 2)):
        raise ValueError("gltf_vertices: every table needs one row per vertex (or none)")
    for k in range(3):
        lo[k] = INFINITY
        hi[k] = -INFINITY
    with nogil:
        for i in range(n):
            for k in range(3):
                f = <float>P[i, k]
                out_p[i, k] = f
                if f < lo[k]:
                    lo[k] = f
                if f > hi[k]:
                    hi[k] = f
        if has_n:
            for i in range(n):
                length = sqrt(N[i, 0] * N[i, 0] + N[i, 1] * N[i, 1] + N[i, 2] * N[i, 2])
                if not (fabs(length - 1) <= tolerance):
                    bad += 1
                for k in range(3):
                    out_n[i, k] = <float>N[i, k]
        if has_t:
            for i in range(n):
                out_t[i, 0] = <float>T[i, 0]
                out_t[i, 1] = <float>(1.0 - T[i, 1])
    return [lo[0], lo[1], lo[2]], [hi[0], hi[1], hi[2]], bad
