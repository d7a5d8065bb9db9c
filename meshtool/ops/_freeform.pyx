# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native evaluation of free-form curves and surfaces (ops.tessellate.basis describes the forms):
one nogil loop over the points (the caller runs slices of them on threads), each point's
degree + 1 basis values computed on the stack.

    curve(kind, p, parm, count, step, matrix, weighted, control, t, h, dh)   h, dh (A, k) are
                                                                           added to (dh (0, k):
                                                                           not wanted)
    surface(ku, p, parm_u, count_u, step_u, matrix_u, weighted_u, kv, q, parm_v, count_v, step_v,
            matrix_v, weighted_v, control, u, v, h, hu, hv)                (pass zeros;
                                                                           hu, hv (0, k): not wanted)

    kind     KIND_BSPLINE (Cox-de Boor over the knots parm), KIND_BEZIER (segments of parm, the
             de Casteljau triangle), KIND_MATRIX (segments of parm, N_r(s) = sum_j matrix[r, j] s^j)
    control  float64 (count, k) homogeneous control points; a surface's (count_v * count_u, k),
             u fastest
    weighted 0: a non-rational form: the last column is the weight 1 exactly (its derivatives 0),
             not the basis's sum (Taylor and Hermite bases do not sum to 1)
Every index is clamped to the control points that exist (the Python side has checked the counts).
"""


KIND_BSPLINE = 0
KIND_BEZIER = 1
KIND_MATRIX = 2
MAX_DEGREE = 20

cdef enum:
    K_BSPLINE = 0
    K_BEZIER = 1
    K_MATRIX = 2
    MAXD = 21


cdef struct Dir:
    int kind
    int p
    int count
    int step
    int nparm
    const double* parm
    const double* matrix


cdef inline Py_ssize_t _upper(const double* a, Py_ssize_t lo, Py_ssize_t hi, double t) noexcept nogil:
    """The first index in [lo, hi) with a[i] > t (hi if none)."""
    cdef Py_ssize_t mid
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return lo


cdef int _basis(const Dir* d, double t, double* n, double* dn, bint want) noexcept nogil:
    """n[0..p], and (want) dn[0..p], at t; returns the first control point used."""
    cdef int p = d.p, j, r, i, span, seg, first
    cdef double left[MAXD]
    cdef double right[MAXD]
    cdef double lower[MAXD]
    cdef double saved, temp, denom, s, h, a, b, pw
    cdef const double* k = d.parm
    if d.kind == K_BSPLINE:
        span = <int>_upper(k, p, d.count + 1, t) - 1
        if span < p:
            span = p
        if span > d.count - 1:
            span = d.count - 1
        while span > p and k[span] >= k[span + 1]:
            span -= 1
        n[0] = 1.0
        lower[0] = 1.0
        for j in range(1, p + 1):
            left[j] = t - k[span + 1 - j]
            right[j] = k[span + j] - t
            if j == p:
                for r in range(p):
                    lower[r] = n[r]
            saved = 0.0
            for r in range(j):
                denom = right[r + 1] + left[j - r]
                temp = n[r] / denom if denom != 0.0 else 0.0
                n[r] = saved + right[r + 1] * temp
                saved = left[j - r] * temp
            n[j] = saved
        if not want:   # positions only: no derivative basis (half the divisions)
            return span - p
        for r in range(p + 1):
            dn[r] = 0.0
            if p == 0:
                continue
            i = span - p + r
            if r >= 1:
                h = k[i + p] - k[i]
                if h != 0.0:
                    dn[r] += lower[r - 1] / h
            if r <= p - 1:
                h = k[i + p + 1] - k[i + 1]
                if h != 0.0:
                    dn[r] -= lower[r] / h
            dn[r] *= p
        return span - p
    seg = <int>_upper(k, 0, d.nparm, t) - 1
    if seg < 0:
        seg = 0
    if seg > d.nparm - 2:
        seg = d.nparm - 2
    a = k[seg]
    b = k[seg + 1]
    h = b - a
    s = (t - a) / h
    first = seg * d.step
    if first > d.count - p - 1:
        first = d.count - p - 1
    if first < 0:
        first = 0
    if d.kind == K_BEZIER:
        # the de Casteljau triangle on the unit control points: level by level
        n[0] = 1.0
        lower[0] = 1.0
        for j in range(1, p + 1):
            if j == p:
                for r in range(p):
                    lower[r] = n[r]
            n[j] = s * n[j - 1]
            for r in range(j - 1, 0, -1):
                n[r] = (1.0 - s) * n[r] + s * n[r - 1]
            n[0] = (1.0 - s) * n[0]
        if not want:
            return first
        for r in range(p + 1):
            dn[r] = 0.0
            if p == 0:
                continue
            if r >= 1:
                dn[r] += lower[r - 1]
            if r <= p - 1:
                dn[r] -= lower[r]
            dn[r] *= p / h
        return first
    for r in range(p + 1):
        n[r] = 0.0
        dn[r] = 0.0
        pw = 1.0
        for j in range(p + 1):
            n[r] += d.matrix[r * (p + 1) + j] * pw
            if j + 1 <= p:
                dn[r] += (j + 1) * d.matrix[r * (p + 1) + j + 1] * pw
            pw *= s
        dn[r] /= h
    return first


cdef Dir _dir(int kind, int p, const double[::1] parm, int count, int step, const double[::1] matrix):
    cdef Dir d
    if p < 0 or p >= MAXD:
        raise ValueError("degree out of range")
    if kind == K_BSPLINE and parm.shape[0] != count + p + 1:
        raise ValueError("knot count does not match")
    if kind != K_BSPLINE and parm.shape[0] < 2:
        raise ValueError("at least 2 parameter values needed")
    if kind == K_MATRIX and matrix.shape[0] != (p + 1) * (p + 1):
        raise ValueError("basis matrix size does not match the degree")
    if count < p + 1:
        raise ValueError("fewer control points than degree + 1")
    d.kind = kind
    d.p = p
    d.count = count
    d.step = step
    d.nparm = parm.shape[0]
    d.parm = &parm[0]
    d.matrix = &matrix[0] if matrix.shape[0] else NULL
    return d


def curve(int kind, int p, const double[::1] parm, int count, int step, const double[::1] matrix,
          int weighted, const double[:, ::1] control, const double[::1] t, double[:, ::1] h,
          double[:, ::1] dh):
    cdef Dir d = _dir(kind, p, parm, count, step, matrix)
    if control.shape[0] != count:
        raise ValueError("control point count does not match")
    cdef Py_ssize_t na = t.shape[0], kk = control.shape[1], a, c, r
    if h.shape[0] != na or h.shape[1] != kk or (dh.shape[0] != 0 and (dh.shape[0] != na or
                                                                      dh.shape[1] != kk)):
        raise ValueError("output shape does not match")
    cdef bint want = dh.shape[0] != 0
    cdef double n[MAXD]
    cdef double dn[MAXD]
    cdef int first
    with nogil:
        for a in range(na):
            first = _basis(&d, t[a], n, dn, want)
            for r in range(p + 1):
                for c in range(kk):
                    h[a, c] += n[r] * control[first + r, c]
            if want:
                for r in range(p + 1):
                    for c in range(kk):
                        dh[a, c] += dn[r] * control[first + r, c]
            if not weighted:
                h[a, kk - 1] = 1.0
                if want:
                    dh[a, kk - 1] = 0.0


def surface(int ku, int p, const double[::1] parm_u, int count_u, int step_u,
            const double[::1] matrix_u, int weighted_u, int kv, int q, const double[::1] parm_v,
            int count_v, int step_v, const double[::1] matrix_v, int weighted_v,
            const double[:, ::1] control,
            const double[::1] u, const double[::1] v, double[:, ::1] h, double[:, ::1] hu,
            double[:, ::1] hv):
    cdef Dir du = _dir(ku, p, parm_u, count_u, step_u, matrix_u)
    cdef Dir dv = _dir(kv, q, parm_v, count_v, step_v, matrix_v)
    cdef bint weighted = weighted_u and weighted_v
    if control.shape[0] != count_u * count_v:
        raise ValueError("control point count does not match")
    if u.shape[0] != v.shape[0]:
        raise ValueError("u and v must have the same length")
    cdef Py_ssize_t na = u.shape[0], kk = control.shape[1], a, c, i, j, row
    if kk > 8:
        raise ValueError("at most 8 coordinates")
    cdef bint want = hu.shape[0] != 0
    if (h.shape[0] != na or h.shape[1] != kk or (want and (
            hu.shape[0] != na or hv.shape[0] != na or hu.shape[1] != kk or hv.shape[1] != kk))):
        raise ValueError("output shape does not match")
    cdef double nu[MAXD]
    cdef double dnu[MAXD]
    cdef double nv[MAXD]
    cdef double dnv[MAXD]
    cdef double acc[8]
    cdef double accu[8]
    cdef int fu, fv
    cdef const double* cp = &control[0, 0]
    cdef const double* cr
    cdef double x0, x1, x2, x3, z0, z1, z2, z3, w
    if (kk == 3 or kk == 4) and not want:   # positions only, 3 or 4 coordinates: in registers
        with nogil:
            for a in range(na):
                fu = _basis(&du, u[a], nu, dnu, 0)
                fv = _basis(&dv, v[a], nv, dnv, 0)
                z0 = z1 = z2 = z3 = 0.0
                for j in range(q + 1):
                    cr = cp + ((fv + j) * count_u + fu) * kk
                    x0 = x1 = x2 = x3 = 0.0
                    for i in range(p + 1):
                        w = nu[i]
                        x0 += w * cr[0]
                        x1 += w * cr[1]
                        x2 += w * cr[2]
                        if kk == 4:
                            x3 += w * cr[3]
                        cr += kk
                    w = nv[j]
                    z0 += w * x0
                    z1 += w * x1
                    z2 += w * x2
                    z3 += w * x3
                h[a, 0] += z0
                h[a, 1] += z1
                h[a, 2] += z2
                if kk == 4:
                    h[a, 3] += z3
                if not weighted:
                    h[a, kk - 1] = 1.0
        return
    with nogil:
        for a in range(na):
            fu = _basis(&du, u[a], nu, dnu, want)
            fv = _basis(&dv, v[a], nv, dnv, want)
            for j in range(q + 1):
                row = (fv + j) * count_u + fu
                for c in range(kk):
                    acc[c] = 0.0
                    accu[c] = 0.0
                for i in range(p + 1):
                    for c in range(kk):
                        acc[c] += nu[i] * control[row + i, c]
                if want:
                    for i in range(p + 1):
                        for c in range(kk):
                            accu[c] += dnu[i] * control[row + i, c]
                for c in range(kk):
                    h[a, c] += nv[j] * acc[c]
                if want:
                    for c in range(kk):
                        hu[a, c] += nv[j] * accu[c]
                        hv[a, c] += dnv[j] * acc[c]
            if not weighted:
                h[a, kk - 1] = 1.0
                if want:
                    hu[a, kk - 1] = 0.0
                    hv[a, kk - 1] = 0.0
