# _shortest.pxi: included by _native.pyx (one compiled module, so every call is inlined);
# float64 to text: Grisu2 digits (always round-trip) shortened where a digit
# fewer still reads back, fixed precision, two-digits-at-a-time integer conversion.
# The shared declarations (statement kinds, error codes, ParseError, Buf) are in _native.pyx.

# 10^k for k = -348, -340, ..., 340: the 64-bit significand (rounded to nearest) and its binary
# exponent, 10^k ~= f * 2^e (Grisu's cached powers; generated with fractions.Fraction)
_CACHED_F = (
    0xfa8fd5a0081c0288, 0xbaaee17fa23ebf76, 0x8b16fb203055ac76, 0xcf42894a5dce35ea,
    0x9a6bb0aa55653b2d, 0xe61acf033d1a45df, 0xab70fe17c79ac6ca, 0xff77b1fcbebcdc4f,
    0xbe5691ef416bd60c, 0x8dd01fad907ffc3c, 0xd3515c2831559a83, 0x9d71ac8fada6c9b5,
    0xea9c227723ee8bcb, 0xaecc49914078536d, 0x823c12795db6ce57, 0xc21094364dfb5637,
    0x9096ea6f3848984f, 0xd77485cb25823ac7, 0xa086cfcd97bf97f4, 0xef340a98172aace5,
    0xb23867fb2a35b28e, 0x84c8d4dfd2c63f3b, 0xc5dd44271ad3cdba, 0x936b9fcebb25c996,
    0xdbac6c247d62a584, 0xa3ab66580d5fdaf6, 0xf3e2f893dec3f126, 0xb5b5ada8aaff80b8,
    0x87625f056c7c4a8b, 0xc9bcff6034c13053, 0x964e858c91ba2655, 0xdff9772470297ebd,
    0xa6dfbd9fb8e5b88f, 0xf8a95fcf88747d94, 0xb94470938fa89bcf, 0x8a08f0f8bf0f156b,
    0xcdb02555653131b6, 0x993fe2c6d07b7fac, 0xe45c10c42a2b3b06, 0xaa242499697392d3,
    0xfd87b5f28300ca0e, 0xbce5086492111aeb, 0x8cbccc096f5088cc, 0xd1b71758e219652c,
    0x9c40000000000000, 0xe8d4a51000000000, 0xad78ebc5ac620000, 0x813f3978f8940984,
    0xc097ce7bc90715b3, 0x8f7e32ce7bea5c70, 0xd5d238a4abe98068, 0x9f4f2726179a2245,
    0xed63a231d4c4fb27, 0xb0de65388cc8ada8, 0x83c7088e1aab65db, 0xc45d1df942711d9a,
    0x924d692ca61be758, 0xda01ee641a708dea, 0xa26da3999aef774a, 0xf209787bb47d6b85,
    0xb454e4a179dd1877, 0x865b86925b9bc5c2, 0xc83553c5c8965d3d, 0x952ab45cfa97a0b3,
    0xde469fbd99a05fe3, 0xa59bc234db398c25, 0xf6c69a72a3989f5c, 0xb7dcbf5354e9bece,
    0x88fcf317f22241e2, 0xcc20ce9bd35c78a5, 0x98165af37b2153df, 0xe2a0b5dc971f303a,
    0xa8d9d1535ce3b396, 0xfb9b7cd9a4a7443c, 0xbb764c4ca7a44410, 0x8bab8eefb6409c1a,
    0xd01fef10a657842c, 0x9b10a4e5e9913129, 0xe7109bfba19c0c9d, 0xac2820d9623bf429,
    0x80444b5e7aa7cf85, 0xbf21e44003acdd2d, 0x8e679c2f5e44ff8f, 0xd433179d9c8cb841,
    0x9e19db92b4e31ba9, 0xeb96bf6ebadf77d9, 0xaf87023b9bf0ee6b,
)
_CACHED_E = (
    -1220, -1193, -1166, -1140, -1113, -1087, -1060, -1034, -1007, -980, -954, -927, -901, -874,
    -847, -821, -794, -768, -741, -715, -688, -661, -635, -608, -582, -555, -529, -502, -475, -449,
    -422, -396, -369, -343, -316, -289, -263, -236, -210, -183, -157, -130, -103, -77, -50, -24, 3,
    30, 56, 83, 109, 136, 162, 189, 216, 242, 269, 295, 322, 348, 375, 402, 428, 455, 481, 508, 534,
    561, 588, 614, 641, 667, 694, 720, 747, 774, 800, 827, 853, 880, 907, 933, 960, 986, 1013, 1039,
    1066,
)

cdef uint64_t SIG_MASK = (1 << 52) - 1
cdef uint64_t HIDDEN_BIT = 1 << 52
cdef uint64_t CACHED_F[87]
cdef int CACHED_E[87]
for _k in range(87):
    CACHED_F[_k] = _CACHED_F[_k]
    CACHED_E[_k] = _CACHED_E[_k]

cdef uint64_t POW10U[20]
for _k in range(20):
    POW10U[_k] = 10 ** _k

cdef char DIGITS2[200]
for _k in range(100):
    DIGITS2[2 * _k] = 48 + _k // 10
    DIGITS2[2 * _k + 1] = 48 + _k % 10


# ------------------------------------------------------------------------------ number formatting
cdef extern from "Python.h":
    ctypedef struct PyObject
    PyObject* PyBytes_FromStringAndSize(const char* s, Py_ssize_t n)
    char* PyBytes_AS_STRING(PyObject* o)
    int _PyBytes_Resize(PyObject** o, Py_ssize_t n)
    void Py_DECREF(PyObject* o)

cdef extern from "<math.h>" nogil:
    double nearbyint(double x)
    int signbit(double x)

cdef extern from "<stdio.h>" nogil:
    int snprintf(char* s, size_t n, const char* fmt, ...)

cdef extern from "<string.h>" nogil:
    void* memmove(void* dst, const void* src, size_t n)


cdef inline int _utoa(uint64_t v, char* out) noexcept nogil:
    """Decimal digits of v at out; returns their count (two digits per step, from the right)."""
    cdef char tmp[24]
    cdef int i = 24, n
    cdef uint64_t q
    while v >= 100:
        q = v // 100
        i -= 2
        memcpy(tmp + i, DIGITS2 + 2 * (v - q * 100), 2)
        v = q
    if v >= 10:
        i -= 2
        memcpy(tmp + i, DIGITS2 + 2 * v, 2)
    else:
        i -= 1
        tmp[i] = <char>(48 + v)
    n = 24 - i
    memcpy(out, tmp + i, n)
    return n


cdef struct DiyFp:
    uint64_t f
    int e


cdef inline DiyFp _mul(DiyFp x, DiyFp y) noexcept nogil:
    """The upper 64 bits of the 128-bit product, rounded (Grisu's multiply)."""
    cdef uint64_t M32 = 0xFFFFFFFF
    cdef uint64_t a = x.f >> 32, b = x.f & M32, c = y.f >> 32, d = y.f & M32
    cdef uint64_t ac = a * c, bc = b * c, ad = a * d, bd = b * d
    cdef uint64_t tmp = (bd >> 32) + (ad & M32) + (bc & M32)
    cdef DiyFp r
    tmp += (<uint64_t>1) << 31
    r.f = ac + (ad >> 32) + (bc >> 32) + (tmp >> 32)
    r.e = x.e + y.e + 64
    return r


cdef inline void _round_weed(char* buffer, int length, uint64_t delta, uint64_t rest,
                             uint64_t ten_kappa, uint64_t wp_w) noexcept nogil:
    while rest < wp_w and delta - rest >= ten_kappa and (
            rest + ten_kappa < wp_w or wp_w - rest > rest + ten_kappa - wp_w):
        buffer[length - 1] -= 1
        rest += ten_kappa


cdef inline void _boundaries(double value, DiyFp* w, DiyFp* pl, DiyFp* mi) noexcept nogil:
    """value as a normalized DiyFp w, and the boundaries m+ (pl, normalized) and m- (mi, at
    m+'s exponent) halfway to its neighbours."""
    cdef uint64_t bits
    cdef DiyFp v
    memcpy(&bits, &value, 8)
    cdef uint64_t significand = bits & SIG_MASK
    cdef int biased = <int>((bits >> 52) & 0x7FF)
    if biased != 0:
        v.f = significand + HIDDEN_BIT
        v.e = biased - 1075
    else:
        v.f = significand
        v.e = -1074
    pl.f = (v.f << 1) + 1
    pl.e = v.e - 1
    while not (pl.f & (HIDDEN_BIT << 1)):
        pl.f <<= 1
        pl.e -= 1
    pl.f <<= 10
    pl.e -= 10
    if v.f == HIDDEN_BIT:
        mi.f = (v.f << 2) - 1
        mi.e = v.e - 2
    else:
        mi.f = (v.f << 1) - 1
        mi.e = v.e - 1
    mi.f <<= mi.e - pl.e
    mi.e = pl.e
    w[0] = v
    while not (w.f & HIDDEN_BIT):
        w.f <<= 1
        w.e -= 1
    w.f <<= 11
    w.e -= 11


cdef inline DiyFp _cached_power(int e, int* K) noexcept nogil:
    """The cached power of ten c = 10^-K that brings exponent e into [-60, -32]."""
    cdef DiyFp c
    cdef double dk = (-61 - e) * 0.30102999566398114 + 347
    cdef int k = <int>dk, index
    if k != dk:
        k += 1
    index = (k >> 3) + 1
    K[0] = -(-348 + index * 8)
    c.f = CACHED_F[index]
    c.e = CACHED_E[index]
    return c


cdef inline int _digit_gen(DiyFp W, DiyFp Wp, DiyFp Wm, char* buffer, int* K) noexcept nogil:
    """The digits of the scaled value W within (Wm, Wp) into buffer, K adjusted; their count."""
    cdef DiyFp one, wp_w
    cdef uint64_t delta = Wp.f - Wm.f, p2, tmp
    cdef uint32_t p1, dd
    cdef int kappa = 10, length = 0
    one.f = (<uint64_t>1) << (-Wp.e)
    one.e = Wp.e
    wp_w.f = Wp.f - W.f
    p1 = <uint32_t>(Wp.f >> (-one.e))
    p2 = Wp.f & (one.f - 1)
    while kappa > 1 and p1 < POW10U[kappa - 1]:
        kappa -= 1
    # the integral part's digits
    while kappa > 0:
        dd = <uint32_t>(p1 // POW10U[kappa - 1])
        p1 = <uint32_t>(p1 % POW10U[kappa - 1])
        if dd or length:
            buffer[length] = <char>(48 + dd)
            length += 1
        kappa -= 1
        tmp = ((<uint64_t>p1) << (-one.e)) + p2
        if tmp <= delta:
            K[0] += kappa
            _round_weed(buffer, length, delta, tmp, POW10U[kappa] << (-one.e), wp_w.f)
            return length
    # the fractional part's
    while True:
        p2 *= 10
        delta *= 10
        dd = <uint32_t>(p2 >> (-one.e))
        if dd or length:
            buffer[length] = <char>(48 + dd)
            length += 1
        p2 &= one.f - 1
        kappa -= 1
        if p2 < delta or length >= 20:
            K[0] += kappa
            _round_weed(buffer, length, delta, p2, one.f, wp_w.f * POW10U[-kappa if -kappa < 20 else 19])
            return length


cdef int _grisu2(double value, char* buffer, int* K) noexcept nogil:
    """Digits (no sign, value > 0) of a decimal that reads back as exactly `value` (Loitsch's
    Grisu2: always round-trips, shortest in all but rare cases); value = digits * 10^K."""
    cdef DiyFp w, pl, mi, c_mk, W, Wp, Wm
    _boundaries(value, &w, &pl, &mi)
    c_mk = _cached_power(pl.e, K)
    W = _mul(w, c_mk)
    Wp = _mul(pl, c_mk)
    Wm = _mul(mi, c_mk)
    Wm.f += 1
    Wp.f -= 1
    return _digit_gen(W, Wp, Wm, buffer, K)


cdef inline int _layout(const char* digits, int length, int K, char* out) noexcept nogil:
    """digits * 10^K as plain text: 1234000, 12.34, 0.001234, or 1.234e-7 / 1e16 where that is
    at least two bytes shorter (integers of up to 16 digits stay integers)."""
    cdef int kk = length + K, i, n, e
    cdef int exponent_length = length + (1 if length > 1 else 0) + 1 + (1 if kk - 1 < 0 else 0) \
        + (1 if -9 <= kk - 1 <= 9 else 2 if -99 <= kk - 1 <= 99 else 3)
    if length <= kk and (kk <= 16 or kk <= exponent_length + 1):   # an integer: 1234000
        memcpy(out, digits, length)
        for i in range(length, kk):
            out[i] = 48
        return kk
    if 0 < kk < length:                         # 12.34
        memcpy(out, digits, kk)
        out[kk] = 46
        memcpy(out + kk + 1, digits + kk, length - kk)
        return length + 1
    if kk <= 0 and 2 - kk + length <= exponent_length + 1:   # 0.001234
        out[0] = 48
        out[1] = 46
        for i in range(-kk):
            out[2 + i] = 48
        memcpy(out + 2 - kk, digits, length)
        return 2 - kk + length
    out[0] = digits[0]                          # 1.234e-7, 1e30
    n = 1
    if length > 1:
        out[1] = 46
        memcpy(out + 2, digits + 1, length - 1)
        n = length + 1
    out[n] = 101
    n += 1
    e = kk - 1
    if e < 0:
        out[n] = 45
        n += 1
        e = -e
    return n + _utoa(<uint64_t>e, out + n)


cdef inline int _fixed(uint64_t r, int k, bint negative, char* out) noexcept nogil:
    """The decimal r * 10^-k (trailing zeros after the point dropped) at out."""
    cdef char digits[24]
    cdef int nd = _utoa(r, digits), n = 0, i
    while k > 0 and nd > 1 and digits[nd - 1] == 48:
        nd -= 1
        k -= 1
    if k > 0 and r == 0:
        k = 0
    if negative:
        out[0] = 45
        n = 1
    if k == 0:
        memcpy(out + n, digits, nd)
        return n + nd
    if nd <= k:
        out[n] = 48
        out[n + 1] = 46
        n += 2
        for i in range(k - nd):
            out[n + i] = 48
        n += k - nd
        memcpy(out + n, digits, nd)
        return n + nd
    memcpy(out + n, digits, nd - k)
    n += nd - k
    out[n] = 46
    memcpy(out + n + 1, digits + nd - k, k)
    return n + 1 + k


cdef int _format_double(double x, int precision, char* out) noexcept nogil:
    """x as text: the shortest digits that read back as x (precision < 0), or at most `precision`
    digits after the point with trailing zeros dropped. At most 48 bytes. x must be finite."""
    cdef bint negative = signbit(x) != 0
    cdef double a = fabs(x), t
    cdef char digits[24]
    cdef int length, K, n = 0
    cdef char fmt[8]
    if a == 0.0:
        if negative:
            out[0] = 45
            out[1] = 48
            return 2
        out[0] = 48
        return 1
    if precision >= 0:
        t = a * P10[precision]
        if t < 9007199254740992.0:
            t = nearbyint(t)
            if t == 0.0:
                out[0] = 48
                return 1
            return _fixed(<uint64_t>t, precision, negative, out)
        length = _grisu2(a, digits, &K)
        if K < -precision:     # the shortest digits have too many decimals: round them
            n = snprintf(out, 48, "%.*f", precision, x)
            if n <= 0 or n >= 48:
                return 0
            while out[n - 1] == 48:
                n -= 1
            if out[n - 1] == 46:
                n -= 1
            return n
        if negative:
            out[0] = 45
            n = 1
        return n + _layout(digits, length, K, out + n)
    # small integers and short decimals directly (exact: r < 2^53 and 10^k exact, so r / 10^k is
    # the correctly rounded value of that decimal, which is what the reader computes)
    if a < 1e15:
        t = a
        if t == nearbyint(t):
            return _fixed(<uint64_t>t, 0, negative, out)
    length = _grisu2(a, digits, &K)
    if length >= 16:
        length = _shorten(a, digits, length, &K)
    if negative:
        out[0] = 45
        n = 1
    return n + _layout(digits, length, K, out + n)


cdef inline bint _reads_as(uint64_t mantissa, int64_t exp10, double a) noexcept nogil:
    """Does the decimal mantissa * 10^exp10 read back (correctly rounded) as a?"""
    cdef double value
    cdef char text[48]
    cdef char* endp
    cdef int n
    if mantissa < (<uint64_t>1 << 53) and -22 <= exp10 <= 22:
        value = <double>mantissa * P10[exp10] if exp10 >= 0 else <double>mantissa / P10[-exp10]
        return value == a
    if HAVE_EXTENDED and -27 <= exp10 <= 27 and _extended(mantissa, exp10, &value):
        return value == a
    n = _utoa(mantissa, text)
    text[n] = 101
    n += 1
    if exp10 < 0:
        text[n] = 45
        n += 1
    n += _utoa(<uint64_t>(-exp10 if exp10 < 0 else exp10), text + n)
    text[n] = 0
    return strtod(text, &endp) == a


cdef int _shorten(double a, char* digits, int length, int* K) noexcept nogil:
    """Grisu2 is not always shortest (about 0.07% of random doubles get a digit more): drop the
    last digit while one of the two shorter neighbours (nearest first) reads back as a."""
    cdef uint64_t head
    cdef uint64_t candidates[2]
    cdef int i, j
    while length > 1:
        head = 0
        for i in range(length - 1):
            head = head * 10 + <uint64_t>(digits[i] - 48)
        if digits[length - 1] >= 53:   # the dropped digit >= 5: rounding up is nearer
            candidates[0] = head + 1
            candidates[1] = head
        else:
            candidates[0] = head
            candidates[1] = head + 1
        for j in range(2):
            if _reads_as(candidates[j], K[0] + 1, a):
                break
        else:
            return length
        length = _utoa(candidates[j], digits)     # value = digits * 10^(K + 1)
        K[0] += 1
        while length > 1 and digits[length - 1] == 48:
            length -= 1
            K[0] += 1
    return length
