# Per-face geometry kernels shared by the native modules (cimported; nothing here is compiled on
# its own). The one definition of a face's Newell vector, area, unit normal, degeneracy and corner
# angles in C: the expressions and their order are those of meshtool/core/geometry.py's numpy code
# (FaceGeometry), so both give the same bits. core/_geometry.pyx exposes face_geometry(); the
# fused kernels of ops/normals/_normals.pyx call face_of() inside their own passes.

from libc.math cimport atan2, sqrt
from libc.stdint cimport int64_t

# a face is degenerate when |N| <= DEGENERATE_SINE x its rounding bound (core/geometry.py has the
# same number, and asserts at import that core/_geometry.pyx was built with it)
cdef extern from *:
    """
    #define MESHTOOL_DEGENERATE_SINE 1e-12
    #define MESHTOOL_TWO_PI 6.283185307179586
    """
    const double DEGENERATE_SINE "MESHTOOL_DEGENERATE_SINE"
    const double TWO_PI "MESHTOOL_TWO_PI"


cdef struct Face:
    double vx, vy, vz       # Newell vector (twice the area, along the normal)
    double length           # its length
    double ux, uy, uz       # unit normal, 0 for a degenerate face
    bint degenerate


cdef inline void triangle_geometry(const double* P, int64_t a, int64_t b, int64_t c, Face* g,
                                   double* angle) noexcept nogil:
    """Face g of triangle (a, b, c); its corner angles into angle[0..2] unless NULL."""
    cdef const double* p0 = P + 3 * a
    cdef const double* p1 = P + 3 * b
    cdef const double* p2 = P + 3 * c
    cdef double e1x = p1[0] - p0[0], e1y = p1[1] - p0[1], e1z = p1[2] - p0[2]
    cdef double e2x = p2[0] - p0[0], e2y = p2[1] - p0[1], e2z = p2[2] - p0[2]
    cdef double l2, e11, e22, inv, e3x, e3y, e3z
    # the same expressions as np.cross (geometry.face_vectors): equal bit for bit
    g.vx = e1y * e2z - e1z * e2y
    g.vy = e1z * e2x - e1x * e2z
    g.vz = e1x * e2y - e1y * e2x
    l2 = g.vx * g.vx + g.vy * g.vy + g.vz * g.vz
    e11 = e1x * e1x + e1y * e1y + e1z * e1z
    e22 = e2x * e2x + e2y * e2y + e2z * e2z
    # |N| <= 1e-12 |e1| |e2|: the cross product is rounding noise (NaN counts as degenerate)
    g.degenerate = not (l2 > (DEGENERATE_SINE * DEGENERATE_SINE) * (e11 * e22))
    g.length = sqrt(l2)
    if g.degenerate:
        g.ux = g.uy = g.uz = 0.0
    else:
        inv = 1.0 / g.length
        g.ux = g.vx * inv
        g.uy = g.vy * inv
        g.uz = g.vz * inv
    if angle != NULL:
        # |cross| of the two edges at any corner of a triangle is |N|: only the cosines differ
        e3x = p2[0] - p1[0]
        e3y = p2[1] - p1[1]
        e3z = p2[2] - p1[2]
        angle[0] = atan2(g.length, e1x * e2x + e1y * e2y + e1z * e2z)
        angle[1] = atan2(g.length, -(e1x * e3x + e1y * e3y + e1z * e3z))
        angle[2] = atan2(g.length, e2x * e3x + e2y * e3y + e2z * e3z)


cdef inline void polygon_geometry(const double* P, const int64_t* cp, Py_ssize_t k, Face* g,
                                  double* angle) noexcept nogil:
    """Face g of the polygon with corners cp[0..k-1] (Newell's method); angles unless NULL."""
    cdef const double* p0 = P + 3 * cp[0]
    cdef const double* pa
    cdef const double* pb
    cdef const double* pc
    cdef Py_ssize_t i
    cdef double ax, ay, az, bx, by, bz, cx, cy, cz, bound = 0.0, inv, t
    g.vx = g.vy = g.vz = 0.0
    for i in range(k):
        pa = P + 3 * cp[i]
        pb = P + 3 * cp[i + 1 if i + 1 < k else 0]
        ax = pa[0] - p0[0]
        ay = pa[1] - p0[1]
        az = pa[2] - p0[2]
        bx = pb[0] - p0[0]
        by = pb[1] - p0[1]
        bz = pb[2] - p0[2]
        g.vx += ay * bz - az * by
        g.vy += az * bx - ax * bz
        g.vz += ax * by - ay * bx
        # rounding bound of the Newell sum: sum of |r_i| |r_i+1|, r relative to the first corner
        bound += sqrt(ax * ax + ay * ay + az * az) * sqrt(bx * bx + by * by + bz * bz)
    g.length = sqrt(g.vx * g.vx + g.vy * g.vy + g.vz * g.vz)
    g.degenerate = not (g.length > DEGENERATE_SINE * bound)
    if g.degenerate:
        g.ux = g.uy = g.uz = 0.0
    else:
        inv = 1.0 / g.length
        g.ux = g.vx * inv
        g.uy = g.vy * inv
        g.uz = g.vz * inv
    if angle == NULL:
        return
    for i in range(k):
        pa = P + 3 * cp[i]
        pb = P + 3 * cp[i + 1 if i + 1 < k else 0]
        pc = P + 3 * cp[i - 1 if i > 0 else k - 1]
        ax = pb[0] - pa[0]
        ay = pb[1] - pa[1]
        az = pb[2] - pa[2]
        bx = pc[0] - pa[0]
        by = pc[1] - pa[1]
        bz = pc[2] - pa[2]
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        cz = ax * by - ay * bx
        # + 0.0 as numpy's einsum sums from +0: a zero edge's dot is +0, its angle 0 (not pi)
        t = atan2(sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz + 0.0)
        # a reflex corner of a concave polygon turns against the face normal: the larger angle
        if cx * g.vx + cy * g.vy + cz * g.vz < 0:
            t = TWO_PI - t
        angle[i] = t


cdef inline double triangle_corner_angle(const double* P, int64_t v, int64_t nxt, int64_t prv,
                                         double length) noexcept nogil:
    """Interior angle at position v of the triangle with neighbours nxt, prv and |N| length: the
    bits of triangle_geometry's (|cross| of two edges there is |N|, and (p_next - p).(p_prev - p)
    is the dot _triangle takes at that corner, up to exact negations). A polygon has no such
    shortcut: whether its corner is reflex is decided against the face's Newell vector (the
    rounded unit normal can flip the sign of a turn that is exactly 0), so its angles come from
    polygon_geometry only."""
    cdef const double* p = P + 3 * v
    cdef const double* pa = P + 3 * nxt
    cdef const double* pb = P + 3 * prv
    cdef double ax = pa[0] - p[0], ay = pa[1] - p[1], az = pa[2] - p[2]
    cdef double bx = pb[0] - p[0], by = pb[1] - p[1], bz = pb[2] - p[2]
    return atan2(length, ax * bx + ay * by + az * bz)


cdef inline void face_of(const double* P, const int64_t* cp, const int64_t* face_start,
                         Py_ssize_t f, bint tri, Face* g, double* angle) noexcept nogil:
    cdef int64_t first = face_start[f]
    if tri:
        triangle_geometry(P, cp[first], cp[first + 1], cp[first + 2], g, angle)
    else:
        polygon_geometry(P, cp + first, face_start[f + 1] - first, g, angle)


cdef inline bint face_start_bad(const int64_t[::1] face_start, Py_ssize_t nc) noexcept nogil:
    """True unless face_start (F + 1,) rises strictly from 0 to nc."""
    cdef Py_ssize_t nf = face_start.shape[0] - 1, f
    if nf < 0 or face_start[0] != 0 or face_start[nf] != nc:
        return 1
    for f in range(nf):
        if face_start[f + 1] <= face_start[f]:
            return 1
    return 0


cdef inline int check_connectivity(const int64_t[::1] corner_position,
                                   const int64_t[::1] face_start, Py_ssize_t nv, bint* tri) except -1:
    """Raise ValueError unless face_start rises strictly from 0 to C and positions lie in [0, V);
    set tri when every face has three corners (the triangle formulas are then used)."""
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1, f, c
    cdef bint bad = 0, triangles = 1
    if nf < 0:
        raise ValueError("corner_fans: face_start must rise from 0 to C, positions lie in [0, V)")
    if nc >= 2147483647 or nv >= 2147483647:
        raise ValueError("more than 2**31 - 1 corners or positions: too many for one fan table")
    with nogil:
        bad = face_start_bad(face_start, nc)
        for f in range(nf):
            if face_start[f + 1] - face_start[f] != 3:
                triangles = 0
                break
        for c in range(nc):
            if corner_position[c] < 0 or corner_position[c] >= nv:
                bad = 1
    if bad:
        raise ValueError("corner_fans: face_start must rise from 0 to C, positions lie in [0, V)")
    tri[0] = triangles and nf > 0
    return 0
