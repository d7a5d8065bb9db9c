# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The native OBJ tokenizer/parser and number formatter (see reference.py for the grammar).

Reading is two passes over the bytes, both without the GIL:

    pass 1 (_count)  walks every statement, counts v/vt/vn/f/l/p and their corners, checks each
                     statement's shape (token counts, 's' values, UTF-8 names) and every byte
                     (NUL / control characters), so every output array is allocated once, exactly;
    pass 2 (_fill)   parses numbers and indices straight into those arrays and records the name
                     statements (o g usemtl s mtllib, unknown) as an event table for Python.

Errors are not raised from nogil code: each pass stores an error code, the line, the byte range of
the offending token and two numbers in a ParseError struct; the Python wrapper (reader.py) words
them with the same functions the reference reader uses. Every byte access is checked against the
buffer length, so no input can read out of bounds.

Numbers: up to 19 digits with a power of ten up to 10^22 go through Clinger's exact fast path
(one correctly rounded multiply or divide); 16 to 19 digit mantissas with powers up to 10^27
through one x87 extended-precision operation with a halfway check; everything else through strtod
on a NUL-terminated copy of the token. Every result is the correctly rounded float64.

Writing (format_mesh) formats row after row without the GIL into a buffer while the next row's
worst case fits, then resumes from a cursor: into the grown result (sized from an estimate close to
the text, never from a worst case per row) or, streamed, into one reused 1 MiB chunk; integers with
a two-digits-at-a-time itoa, floats with Grisu2 (always round-trips) shortened where a digit fewer
still reads back, so the digits are the shortest.
"""

from libc.stdint cimport int32_t, int64_t, uint8_t, uint32_t, uint64_t
from libc.stdlib cimport free, malloc, realloc, strtod
from libc.string cimport memcpy
from libc.math cimport floor, fabs

import numpy as np

cimport numpy as cnp

cnp.import_array()

# ------------------------------------------------------------------------------ byte classes
cdef enum:
    C_TOKEN = 0
    C_BLANK = 1     # ' ' \t \r \v \f
    C_NEWLINE = 2
    C_BACKSLASH = 3
    C_BAD = 4       # NUL, other C0 controls, DEL

cdef uint8_t CLS[256]
# for pass 1's quick token count: 0 token byte, 1 blank, 2 line break, 3 '#', 4 '\\' or bad byte
cdef uint8_t FAST[256]
for _b in range(256):
    CLS[_b] = C_TOKEN
for _b in list(range(0, 9)) + list(range(14, 32)) + [127]:
    CLS[_b] = C_BAD
for _b in (9, 11, 12, 13, 32):
    CLS[_b] = C_BLANK
CLS[10] = C_NEWLINE
CLS[92] = C_BACKSLASH
for _b in range(256):
    FAST[_b] = (0, 1, 2, 4, 4)[CLS[_b]]
FAST[35] = 3

# exact powers of ten (10^k is exactly representable for k <= 22)
cdef double P10[23]
for _k in range(23):
    P10[_k] = float(10 ** _k)

cdef extern from "<float.h>":
    int LDBL_MANT_DIG

cdef extern from "<math.h>" nogil:
    long double frexpl(long double x, int* e)
    long double ldexpl(long double x, int e)

# x87 extended precision (64-bit significand): 10^k is exact for k <= 27 (5^27 < 2^64)
cdef long double LP10[28]
LP10[0] = 1.0
for _k in range(1, 28):
    LP10[_k] = LP10[_k - 1] * 10
cdef bint HAVE_EXTENDED = LDBL_MANT_DIG == 64

# ------------------------------------------------------------------------------ statements
cdef enum:
    K_UNKNOWN = 0
    K_V = 1
    K_VT = 2
    K_VN = 3
    K_F = 4
    K_L = 5
    K_P = 6
    K_O = 7
    K_G = 8
    K_USEMTL = 9
    K_S = 10
    K_MTLLIB = 11

# event kinds in the event table (column 0); o/g/usemtl keep their K_ numbers
cdef enum:
    EV_COLUMNS = 8   # kind, line, n_faces, n_lines, n_points, start, end, value

EVENT_COLUMNS = EV_COLUMNS

# error codes (ParseError.code)
cdef enum:
    E_NONE = 0
    E_BAD_BYTE = 1       # a = the byte
    E_CONT_EOF = 2
    E_COUNT = 3          # what = keyword kind, a = number of arguments
    E_S_NEEDS_ONE = 4
    E_S_VALUE = 5        # [start, end) the value token
    E_NAME_UTF8 = 6
    E_NUMBER = 7         # what = keyword kind, [start, end) the token
    E_CORNER = 8         # [start, end) the corner token
    E_INDEX = 9          # what = 0 position / 1 texcoord / 2 normal, [start, end) the field,
                         # a = defined so far, b = total in the file
    E_INTERNAL = 10

ERROR_NAMES = {1: "bad_byte", 2: "continuation_at_eof", 3: "count", 4: "s_needs_one", 5: "s_value",
               6: "name_utf8", 7: "number", 8: "corner", 9: "index", 10: "internal"}

cdef struct ParseError:
    int code
    int what
    Py_ssize_t line
    Py_ssize_t stmt        # byte offset of the statement's first token
    Py_ssize_t start
    Py_ssize_t end
    int64_t a
    int64_t b

cdef struct Buf:
    const uint8_t* d
    Py_ssize_t n
    Py_ssize_t line        # physical line number (1-based) of the current position


cdef inline Py_ssize_t _continuation(Buf* s, Py_ssize_t i) noexcept nogil:
    """At a '\\': the position after its line break if it ends its physical line (a continuation),
    0 if it is an ordinary byte, -1 if it continues past the end of the file."""
    cdef Py_ssize_t j = i + 1
    while j < s.n and s.d[j] == 13:
        j += 1
    if j >= s.n:
        return -1
    if s.d[j] != 10:
        return 0
    if j == s.n - 1:        # the line break is the file's last byte: nothing to continue onto
        return -1
    return j + 1


cdef inline bint _is_end(Buf* s, Py_ssize_t i) noexcept nogil:
    """True when a token ends at i (a blank, a line break, the end, or a continuation)."""
    cdef uint8_t c
    if i >= s.n:
        return True
    c = CLS[s.d[i]]
    if c == C_BLANK or c == C_NEWLINE or c == C_BAD:
        return True
    if c == C_BACKSLASH:
        return _continuation(s, i) != 0
    return False


cdef inline Py_ssize_t _skip_blanks(Buf* s, Py_ssize_t i) noexcept nogil:
    """Skip blanks and continuations; returns the next token start, line break, bad byte or end.
    Returns -1 for a continuation at the end of the file."""
    cdef uint8_t c
    cdef Py_ssize_t j
    while i < s.n:
        c = CLS[s.d[i]]
        if c == C_BLANK:
            i += 1
        elif c == C_BACKSLASH:
            j = _continuation(s, i)
            if j == 0:
                return i
            if j < 0:
                return -1
            s.line += 1
            i = j
        else:
            return i
    return i


cdef inline Py_ssize_t _token_end(Buf* s, Py_ssize_t i) noexcept nogil:
    cdef uint8_t c
    while i < s.n:
        c = CLS[s.d[i]]
        if c == C_TOKEN:
            i += 1
        elif c == C_BACKSLASH:
            if _continuation(s, i) != 0:
                return i
            i += 1
        else:
            return i
    return i


cdef inline Py_ssize_t _skip_comment(Buf* s, Py_ssize_t i, ParseError* err) noexcept nogil:
    """Skip to the line break ending this logical line (following continuations). Returns -1 and
    fills err for a bad byte or a continuation at the end of the file."""
    cdef uint8_t c
    cdef Py_ssize_t j
    while i < s.n:
        c = CLS[s.d[i]]
        if c == C_NEWLINE:
            return i
        if c == C_BAD:
            err.code = E_BAD_BYTE
            err.line = s.line
            err.a = s.d[i]
            return -1
        if c == C_BACKSLASH:
            j = _continuation(s, i)
            if j < 0:
                err.code = E_CONT_EOF
                return -1
            if j > 0:
                s.line += 1
                i = j
                continue
        i += 1
    return i


cdef inline int _keyword(const uint8_t* k, Py_ssize_t n) noexcept nogil:
    if n == 1:
        if k[0] == 118:   # v
            return K_V
        if k[0] == 102:   # f
            return K_F
        if k[0] == 108:   # l
            return K_L
        if k[0] == 112:   # p
            return K_P
        if k[0] == 111:   # o
            return K_O
        if k[0] == 103:   # g
            return K_G
        if k[0] == 115:   # s
            return K_S
        return K_UNKNOWN
    if n == 2 and k[0] == 118:
        if k[1] == 116:   # vt
            return K_VT
        if k[1] == 110:   # vn
            return K_VN
        return K_UNKNOWN
    if n == 6:
        if k[0] == 117 and k[1] == 115 and k[2] == 101 and k[3] == 109 and k[4] == 116 and k[5] == 108:
            return K_USEMTL
        if k[0] == 109 and k[1] == 116 and k[2] == 108 and k[3] == 108 and k[4] == 105 and k[5] == 98:
            return K_MTLLIB
    return K_UNKNOWN


cdef inline bint _valid_utf8(const uint8_t* p, Py_ssize_t n) noexcept nogil:
    """Strict UTF-8 (no overlong forms, no surrogates, nothing above U+10FFFF), as Python decodes."""
    cdef Py_ssize_t i = 0
    cdef uint8_t c, lo, hi
    cdef int more
    while i < n:
        c = p[i]
        if c < 0x80:
            i += 1
            continue
        lo = 0x80
        hi = 0xBF
        if 0xC2 <= c <= 0xDF:
            more = 1
        elif c == 0xE0:
            more = 2
            lo = 0xA0
        elif 0xE1 <= c <= 0xEC or c == 0xEE or c == 0xEF:
            more = 2
        elif c == 0xED:
            more = 2
            hi = 0x9F
        elif c == 0xF0:
            more = 3
            lo = 0x90
        elif 0xF1 <= c <= 0xF3:
            more = 3
        elif c == 0xF4:
            more = 3
            hi = 0x8F
        else:
            return False
        i += 1
        if i >= n or p[i] < lo or p[i] > hi:
            return False
        i += 1
        more -= 1
        while more > 0:
            if i >= n or p[i] < 0x80 or p[i] > 0xBF:
                return False
            i += 1
            more -= 1
    return True


cdef inline int64_t _smoothing_value(const uint8_t* p, Py_ssize_t n) noexcept nogil:
    """'off' -> 0, 'on' -> 1 (any case), digits -> their value; -1 if not valid or > 2^31 - 1."""
    cdef Py_ssize_t i
    cdef int64_t v = 0
    if n == 3 and (p[0] | 32) == 111 and (p[1] | 32) == 102 and (p[2] | 32) == 102:
        return 0
    if n == 2 and (p[0] | 32) == 111 and (p[1] | 32) == 110:
        return 1
    if n == 0:
        return -1
    for i in range(n):
        if p[i] < 48 or p[i] > 57:
            return -1
        v = v * 10 + (p[i] - 48)
        if v > 2147483647:
            return -1
    return v


# ------------------------------------------------------------------------------ pass 1
cdef struct Counts:
    int64_t v, vt, vn, f, l, p, corners_f, corners_l, corners_p, events
    int any_w, any_color, vt_width


cdef void _count(Buf* s, Counts* cnt, ParseError* err) noexcept nogil:
    """Pass 1. err gets the first shape error (statement order), or a bad byte / continuation at
    the end of the file, which take precedence over everything (the scan stops there)."""
    cdef Py_ssize_t i = 0, ks, ke, ts, te, stmt_line, first_arg = 0, first_arg_end = 0
    cdef int kind, ntok, shape_error = 0, in_token
    cdef bint quick
    cdef uint8_t c
    cdef int64_t sv
    cdef Py_ssize_t j
    s.line = 1
    while True:
        stmt_line = s.line     # a logical line starts here (even if it begins with a continuation)
        i = _skip_blanks(s, i)
        if i < 0:
            err.code = E_CONT_EOF
            err.line = stmt_line
            return
        if i >= s.n:
            return
        c = CLS[s.d[i]]
        if c == C_NEWLINE:
            i += 1
            s.line += 1
            continue
        if c == C_BAD:
            err.code = E_BAD_BYTE
            err.line = s.line
            err.a = s.d[i]
            return
        ks = i
        ke = _token_end(s, i)
        i = ke
        if s.d[ks] == 35:   # '#': a comment line
            i = _skip_comment(s, i, err)
            if i < 0:
                if err.code == E_CONT_EOF:
                    err.line = stmt_line
                return
            continue
        kind = _keyword(s.d + ks, ke - ks)
        ntok = 0
        if K_V <= kind <= K_P:
            # the usual line: count tokens up to the line break in one tight loop; anything
            # unusual (a continuation, a comment, a bad byte) goes back to the careful loop
            j = ke
            in_token = 0
            while j < s.n:
                c = FAST[s.d[j]]
                if c == 0:
                    ntok += 1 - in_token
                    in_token = 1
                elif c == 1:
                    in_token = 0
                elif c == 3 and in_token:
                    pass
                else:
                    break
                j += 1
            if j >= s.n or c == 2:
                i = j
                quick = True
            else:
                ntok = 0
                quick = False
        else:
            quick = False
        while not quick:
            i = _skip_blanks(s, i)
            if i < 0:
                err.code = E_CONT_EOF
                err.line = stmt_line
                return
            if i >= s.n:
                break
            c = CLS[s.d[i]]
            if c == C_NEWLINE:
                break
            if c == C_BAD:
                err.code = E_BAD_BYTE
                err.line = s.line
                err.a = s.d[i]
                return
            if s.d[i] == 35:
                i = _skip_comment(s, i, err)
                if i < 0:
                    if err.code == E_CONT_EOF:
                        err.line = stmt_line
                    return
                break
            ts = i
            te = _token_end(s, i)
            i = te
            if ntok == 0:
                first_arg = ts
                first_arg_end = te
            ntok += 1
            if (kind == K_O or kind == K_G or kind == K_USEMTL or kind == K_MTLLIB) \
                    and not shape_error and not _valid_utf8(s.d + ts, te - ts):
                shape_error = 1
                err.code = E_NAME_UTF8
                err.line = stmt_line
                err.stmt = ks
        # the statement's shape
        if kind == K_V:
            cnt.v += 1
            if ntok == 4:
                cnt.any_w = 1
            elif ntok == 6:
                cnt.any_color = 1
            elif ntok != 3 and not shape_error:
                shape_error = 1
                err.code = E_COUNT
        elif kind == K_VT:
            cnt.vt += 1
            if 1 <= ntok <= 3:
                if ntok > cnt.vt_width:
                    cnt.vt_width = ntok
            elif not shape_error:
                shape_error = 1
                err.code = E_COUNT
        elif kind == K_VN:
            cnt.vn += 1
            if ntok != 3 and not shape_error:
                shape_error = 1
                err.code = E_COUNT
        elif kind == K_F:
            cnt.f += 1
            cnt.corners_f += ntok
            if ntok < 3 and not shape_error:
                shape_error = 1
                err.code = E_COUNT
        elif kind == K_L:
            cnt.l += 1
            cnt.corners_l += ntok
            if ntok < 2 and not shape_error:
                shape_error = 1
                err.code = E_COUNT
        elif kind == K_P:
            cnt.p += 1
            cnt.corners_p += ntok
            if ntok < 1 and not shape_error:
                shape_error = 1
                err.code = E_COUNT
        else:
            cnt.events += 1
            if kind == K_S and not shape_error:
                if ntok != 1:
                    shape_error = 1
                    err.code = E_S_NEEDS_ONE
                else:
                    sv = _smoothing_value(s.d + first_arg, first_arg_end - first_arg)
                    if sv < 0:
                        shape_error = 1
                        err.code = E_S_VALUE
                        err.start = first_arg
                        err.end = first_arg_end
        if shape_error == 1:   # just recorded: locate it
            shape_error = 2
            err.what = kind
            err.line = stmt_line
            err.stmt = ks
            err.a = ntok


# ------------------------------------------------------------------------------ numbers
cdef inline bint _extended(uint64_t mantissa, int64_t exp10, double* out) noexcept nogil:
    """mantissa * 10^exp10 (mantissa < 10^19, |exp10| <= 27) correctly rounded, for up to 19
    digits: one extended-precision multiply or divide (both operands exact, so the result is within
    half an extended ulp of the true value), rounded to double. That second rounding can only go
    wrong when the extended result sits at a halfway point between two doubles (its 11 bits below
    double precision are 0x400, give or take one); then False (the caller uses strtod)."""
    cdef long double r = <long double>mantissa
    cdef long double fraction
    cdef int e
    cdef uint64_t low
    if exp10 >= 0:
        r = r * LP10[exp10]
    else:
        r = r / LP10[-exp10]
    fraction = frexpl(r, &e)
    low = (<uint64_t>ldexpl(fraction, 64)) & 0x7FF
    if 0x3FF <= low <= 0x401:
        return False
    out[0] = <double>r
    return True


cdef inline Py_ssize_t _parse_double(Buf* s, Py_ssize_t i, double* out) noexcept nogil:
    """_parse_long_double for the usual token: at most 19 digits (so the mantissa is exact in 64
    bits without tracking significance) and a short exponent."""
    cdef Py_ssize_t start = i, n = s.n, digits_start
    cdef const uint8_t* d = s.d
    cdef bint negative = False, eneg = False
    cdef uint64_t mantissa = 0
    cdef int64_t exp10 = 0, e = 0
    cdef int digits, fraction = 0, edigits = 0
    cdef uint8_t c
    cdef double value
    if i < n and (d[i] == 45 or d[i] == 43):
        negative = d[i] == 45
        i += 1
    digits_start = i
    while i < n:
        c = d[i] - 48
        if c > 9:
            break
        mantissa = mantissa * 10 + c
        i += 1
    digits = <int>(i - digits_start)
    if i < n and d[i] == 46:
        i += 1
        digits_start = i
        while i < n:
            c = d[i] - 48
            if c > 9:
                break
            mantissa = mantissa * 10 + c
            i += 1
        fraction = <int>(i - digits_start)
        digits += fraction
    if digits == 0 or digits > 19:
        return _parse_long_double(s, start, out)
    if i < n and (d[i] == 101 or d[i] == 69):
        i += 1
        if i < n and (d[i] == 45 or d[i] == 43):
            eneg = d[i] == 45
            i += 1
        while i < n:
            c = d[i] - 48
            if c > 9 or edigits >= 6:
                break
            e = e * 10 + c
            edigits += 1
            i += 1
        if edigits == 0 or edigits >= 6:
            return _parse_long_double(s, start, out)
    if not _is_end(s, i):
        return -1
    exp10 = (-e if eneg else e) - fraction
    if mantissa == 0:
        value = 0.0
    elif mantissa < (<uint64_t>1 << 53) and -22 <= exp10 <= 22:
        if exp10 >= 0:
            value = <double>mantissa * P10[exp10]
        else:
            value = <double>mantissa / P10[-exp10]
    elif HAVE_EXTENDED and -27 <= exp10 <= 27 and _extended(mantissa, exp10, &value):
        pass
    else:
        return _parse_long_double(s, start, out)
    out[0] = -value if negative else value
    return i


cdef Py_ssize_t _parse_long_double(Buf* s, Py_ssize_t i, double* out) noexcept nogil:
    """Parse [+-]digits[.digits][(e|E)[+-]digits] at i into the correctly rounded float64.

    Returns the end of the number, or -1 if the token there is not such a number (or is not
    finite). Exact fast path (Clinger): a mantissa below 2^53 and a power of ten up to 22 give the
    correctly rounded result with one IEEE multiply or divide; anything else goes to strtod on a
    NUL-terminated copy of the token.
    """
    cdef Py_ssize_t start = i, n = s.n
    cdef const uint8_t* d = s.d
    cdef bint negative = False, exact = True
    cdef uint64_t mantissa = 0
    cdef int significant = 0, digits = 0
    cdef int64_t exp10 = 0, e = 0
    cdef bint eneg = False
    cdef int edigits = 0
    cdef uint8_t c
    cdef double value
    cdef char small[64]
    cdef char* copy
    cdef char* endp
    cdef Py_ssize_t length
    if i < n and (d[i] == 45 or d[i] == 43):
        negative = d[i] == 45
        i += 1
    while i < n:
        c = d[i] - 48
        if c > 9:
            break
        digits += 1
        if mantissa == 0 and c == 0:
            pass
        elif significant < 19:
            mantissa = mantissa * 10 + c
            significant += 1
        else:
            exp10 += 1
            if c != 0:
                exact = False
        i += 1
    if i < n and d[i] == 46:
        i += 1
        while i < n:
            c = d[i] - 48
            if c > 9:
                break
            digits += 1
            if mantissa == 0 and c == 0:
                exp10 -= 1
            elif significant < 19:
                mantissa = mantissa * 10 + c
                significant += 1
                exp10 -= 1
            elif c != 0:
                exact = False
            i += 1
    if digits == 0:
        return -1
    if i < n and (d[i] == 101 or d[i] == 69):
        i += 1
        if i < n and (d[i] == 45 or d[i] == 43):
            eneg = d[i] == 45
            i += 1
        while i < n:
            c = d[i] - 48
            if c > 9:
                break
            if e < 100000000:
                e = e * 10 + c
            edigits += 1
            i += 1
        if edigits == 0:
            return -1
        exp10 += -e if eneg else e
    if not _is_end(s, i):
        return -1
    if mantissa == 0:
        value = 0.0
    elif exact and mantissa < (<uint64_t>1 << 53) and -22 <= exp10 <= 22:
        if exp10 >= 0:
            value = <double>mantissa * P10[exp10]
        else:
            value = <double>mantissa / P10[-exp10]
    elif exact and HAVE_EXTENDED and -27 <= exp10 <= 27 and _extended(mantissa, exp10, &value):
        pass
    else:
        length = i - start
        if length < 64:
            copy = small
        else:
            copy = <char*>malloc(length + 1)
            if copy == NULL:
                return -1
        memcpy(copy, d + start, length)
        copy[length] = 0
        value = strtod(copy, &endp)
        if copy != small:
            free(copy)
        if value - value != 0.0:   # inf (overflow); NaN cannot come out of a decimal
            return -1
        out[0] = value             # strtod applied the sign already
        return i
    out[0] = -value if negative else value
    return i


# ------------------------------------------------------------------------------ indices
cdef inline int _field_index(const uint8_t* d, Py_ssize_t a, Py_ssize_t b, int64_t count,
                             int64_t total, int64_t* out) noexcept nogil:
    """The slow, exact check of one index field d[a:b] (the reference's _index): 0 and the
    0-based index in out, or 1 when it is not a valid index."""
    cdef bint negative = False
    cdef int64_t v = 0
    cdef int significant = 0
    cdef Py_ssize_t i = a
    if i < b and d[i] == 45:
        negative = True
        i += 1
    if i >= b:
        return 1
    while i < b:
        if d[i] < 48 or d[i] > 57:
            return 1
        if v != 0 or d[i] != 48:
            significant += 1
            if significant > 18:
                return 1
            v = v * 10 + (d[i] - 48)
        i += 1
    if negative:
        if v == 0 or count - v < 0:
            return 1
        out[0] = count - v
        return 0
    if v == 0 or v > total:
        return 1
    out[0] = v - 1
    return 0


cdef int _corner_slow(Buf* s, Py_ssize_t ts, int max_fields, int64_t* counts, int64_t* totals,
                      int64_t* result, ParseError* err) noexcept nogil:
    """One corner token at ts, checked exactly as the reference does (field count, then each
    field in order). result gets position, texcoord, normal (-1 for none). 0 ok, 1 error."""
    cdef Py_ssize_t te = _token_end(s, ts), i, a, b
    cdef Py_ssize_t bounds[4]
    cdef int nfields = 1, k
    bounds[0] = ts
    for i in range(ts, te):
        if s.d[i] == 47:
            if nfields < 3:
                bounds[nfields] = i + 1
            nfields += 1
    if nfields > max_fields or s.d[ts] == 47:
        err.code = E_CORNER
        err.start = ts
        err.end = te
        return 1
    result[1] = -1
    result[2] = -1
    for k in range(nfields):
        a = bounds[k]
        b = bounds[k + 1] - 1 if k + 1 < nfields else te
        if k == 1 and a == b:
            continue
        if k == 2 and a == b:
            err.code = E_CORNER
            err.start = ts
            err.end = te
            return 1
        if _field_index(s.d, a, b, counts[k], totals[k], &result[k]):
            err.code = E_INDEX
            err.what = k
            err.start = a
            err.end = b
            err.a = counts[k]
            err.b = totals[k]
            return 1
    return 0


cdef inline Py_ssize_t _digits(const uint8_t* d, Py_ssize_t i, Py_ssize_t n, int64_t* out) noexcept nogil:
    """Parse -?[0-9]{1,18} at i (no leading zero trouble for the values that matter); returns the
    end or -1 (no digits / too many). out gets the signed value."""
    cdef bint negative = False
    cdef int64_t v = 0
    cdef Py_ssize_t start
    cdef uint8_t c
    if i < n and d[i] == 45:
        negative = True
        i += 1
    start = i
    while i < n:
        c = d[i] - 48
        if c > 9:
            break
        v = v * 10 + c
        i += 1
        if i - start > 18:
            return -1
    if i == start:
        return -1
    out[0] = -v if negative else v
    return i


cdef inline bint _resolve(int64_t v, int64_t count, int64_t total, int64_t* out) noexcept nogil:
    if v > 0:
        if v > total:
            return False
        out[0] = v - 1
        return True
    if v == 0 or count + v < 0:
        return False
    out[0] = count + v
    return True


cdef inline Py_ssize_t _corner(Buf* s, Py_ssize_t i, int max_fields, int64_t* counts,
                               int64_t* totals, int64_t* result, ParseError* err) noexcept nogil:
    """One corner 'p', 'p/t', 'p//n' or 'p/t/n' at i; returns the end of the token or -1 (err)."""
    cdef Py_ssize_t j
    cdef int64_t v
    cdef const uint8_t* d = s.d
    cdef Py_ssize_t n = s.n
    j = _digits(d, i, n, &v)
    if j < 0 or not _resolve(v, counts[0], totals[0], &result[0]):
        return _corner_tail(s, i, max_fields, counts, totals, result, err)
    result[1] = -1
    result[2] = -1
    if j < n and d[j] == 47 and max_fields > 1:
        j += 1
        if j < n and d[j] == 47:
            if max_fields < 3:
                return _corner_tail(s, i, max_fields, counts, totals, result, err)
            j += 1
        else:
            j = _digits(d, j, n, &v)
            if j < 0 or not _resolve(v, counts[1], totals[1], &result[1]):
                return _corner_tail(s, i, max_fields, counts, totals, result, err)
            if j < n and d[j] == 47 and max_fields > 2:
                j += 1
            elif _is_end(s, j):
                return j
            else:
                return _corner_tail(s, i, max_fields, counts, totals, result, err)
        j = _digits(d, j, n, &v)
        if j < 0 or not _resolve(v, counts[2], totals[2], &result[2]):
            return _corner_tail(s, i, max_fields, counts, totals, result, err)
    if _is_end(s, j):
        return j
    return _corner_tail(s, i, max_fields, counts, totals, result, err)


cdef Py_ssize_t _corner_tail(Buf* s, Py_ssize_t i, int max_fields, int64_t* counts, int64_t* totals,
                             int64_t* result, ParseError* err) noexcept nogil:
    if _corner_slow(s, i, max_fields, counts, totals, result, err):
        return -1
    return _token_end(s, i)


# ------------------------------------------------------------------------------ pass 2
cdef struct Out:
    double* positions
    double* w
    double* colors
    double* texcoords
    int tex_width
    double* normals
    int64_t* face_start
    int64_t* corner_position
    int64_t* corner_texcoord
    int64_t* corner_normal
    int64_t* line_start
    int64_t* line_position
    int64_t* line_texcoord
    int64_t* point_start
    int64_t* point_position
    int64_t* events
    # the optional source lines (1-based, the statement's first physical line) of each v, vt, vn,
    # f, l, p statement; NULL when not asked for (parse(lines=False)): one test per statement
    int64_t* line_v
    int64_t* line_vt
    int64_t* line_vn
    int64_t* line_f
    int64_t* line_l
    int64_t* line_p
    Counts cap


cdef int _fill(Buf* s, Out* o, Py_ssize_t stop, ParseError* err) noexcept nogil:
    """Pass 2: parse every statement that starts before byte `stop` into o. 0 ok, 1 error."""
    cdef Py_ssize_t i = 0, ks, ke, ts, te, stmt_line, first = 0, last = 0
    cdef int kind, k, ntok
    cdef int64_t nv = 0, nvt = 0, nvn = 0, nf = 0, nl = 0, npt = 0, cf = 0, cl = 0, cp = 0, ne = 0
    cdef int64_t counts[3]
    cdef int64_t totals[3]
    cdef int64_t corner[3]
    cdef double vals[6]
    cdef int64_t* ev
    cdef uint8_t c
    totals[0] = o.cap.v
    totals[1] = o.cap.vt
    totals[2] = o.cap.vn
    s.line = 1
    o.face_start[0] = 0
    o.line_start[0] = 0
    o.point_start[0] = 0
    while True:
        stmt_line = s.line
        i = _skip_blanks(s, i)
        if i < 0 or i >= s.n:
            return 0
        if s.d[i] == 10:
            i += 1
            s.line += 1
            continue
        if i >= stop:
            return 0
        ks = i
        ke = _token_end(s, i)
        i = ke
        if s.d[ks] == 35:
            i = _skip_comment(s, i, err)
            if i < 0:
                return 1
            continue
        kind = _keyword(s.d + ks, ke - ks)
        err.line = stmt_line
        err.stmt = ks
        err.what = kind
        if kind == K_V or kind == K_VT or kind == K_VN:
            ntok = 0
            while True:
                i = _skip_blanks(s, i)
                if i < 0 or i >= s.n or s.d[i] == 10:
                    break
                if s.d[i] == 35:
                    i = _skip_comment(s, i, err)
                    break
                if ntok >= 6:
                    err.code = E_INTERNAL
                    return 1
                te = _parse_double(s, i, &vals[ntok])
                if te < 0:
                    err.code = E_NUMBER
                    err.start = i
                    err.end = _token_end(s, i)
                    return 1
                i = te
                ntok += 1
            if i < 0:
                return 1
            if kind == K_V:
                if nv >= o.cap.v or ntok < 3:
                    err.code = E_INTERNAL
                    return 1
                o.positions[3 * nv] = vals[0]
                o.positions[3 * nv + 1] = vals[1]
                o.positions[3 * nv + 2] = vals[2]
                if (ntok == 4 and o.w == NULL) or (ntok == 6 and o.colors == NULL):
                    err.code = E_INTERNAL
                    return 1
                if ntok == 4:
                    o.w[nv] = vals[3]
                elif ntok == 6:
                    o.colors[3 * nv] = vals[3]
                    o.colors[3 * nv + 1] = vals[4]
                    o.colors[3 * nv + 2] = vals[5]
                if o.line_v != NULL:
                    o.line_v[nv] = stmt_line
                nv += 1
            elif kind == K_VT:
                if nvt >= o.cap.vt or ntok > o.tex_width:
                    err.code = E_INTERNAL
                    return 1
                for k in range(ntok):
                    o.texcoords[o.tex_width * nvt + k] = vals[k]
                if o.line_vt != NULL:
                    o.line_vt[nvt] = stmt_line
                nvt += 1
            else:
                if nvn >= o.cap.vn or ntok != 3:
                    err.code = E_INTERNAL
                    return 1
                o.normals[3 * nvn] = vals[0]
                o.normals[3 * nvn + 1] = vals[1]
                o.normals[3 * nvn + 2] = vals[2]
                if o.line_vn != NULL:
                    o.line_vn[nvn] = stmt_line
                nvn += 1
        elif kind == K_F or kind == K_L or kind == K_P:
            counts[0] = nv
            counts[1] = nvt
            counts[2] = nvn
            while True:
                i = _skip_blanks(s, i)
                if i < 0 or i >= s.n or s.d[i] == 10:
                    break
                if s.d[i] == 35:
                    i = _skip_comment(s, i, err)
                    break
                if kind == K_F:
                    if cf >= o.cap.corners_f:
                        err.code = E_INTERNAL
                        return 1
                    i = _corner(s, i, 3, counts, totals, corner, err)
                    if i < 0:
                        return 1
                    o.corner_position[cf] = corner[0]
                    o.corner_texcoord[cf] = corner[1]
                    o.corner_normal[cf] = corner[2]
                    cf += 1
                elif kind == K_L:
                    if cl >= o.cap.corners_l:
                        err.code = E_INTERNAL
                        return 1
                    i = _corner(s, i, 2, counts, totals, corner, err)
                    if i < 0:
                        return 1
                    o.line_position[cl] = corner[0]
                    o.line_texcoord[cl] = corner[1]
                    cl += 1
                else:
                    if cp >= o.cap.corners_p:
                        err.code = E_INTERNAL
                        return 1
                    i = _corner(s, i, 1, counts, totals, corner, err)
                    if i < 0:
                        return 1
                    o.point_position[cp] = corner[0]
                    cp += 1
            if i < 0:
                return 1
            if kind == K_F:
                if nf >= o.cap.f:
                    err.code = E_INTERNAL
                    return 1
                if o.line_f != NULL:
                    o.line_f[nf] = stmt_line
                nf += 1
                o.face_start[nf] = cf
            elif kind == K_L:
                if nl >= o.cap.l:
                    err.code = E_INTERNAL
                    return 1
                if o.line_l != NULL:
                    o.line_l[nl] = stmt_line
                nl += 1
                o.line_start[nl] = cl
            else:
                if npt >= o.cap.p:
                    err.code = E_INTERNAL
                    return 1
                if o.line_p != NULL:
                    o.line_p[npt] = stmt_line
                npt += 1
                o.point_start[npt] = cp
        else:
            # a name / smoothing / mtllib / unknown statement: one event; for the named ones the
            # byte range from the first to the last argument token (Python joins the tokens)
            ntok = 0
            first = ke
            last = ke
            while True:
                i = _skip_blanks(s, i)
                if i < 0 or i >= s.n or s.d[i] == 10:
                    break
                if s.d[i] == 35:
                    i = _skip_comment(s, i, err)
                    break
                te = _token_end(s, i)
                if ntok == 0:
                    first = i
                last = te
                ntok += 1
                i = te
            if i < 0:
                return 1
            if ne >= o.cap.events:
                err.code = E_INTERNAL
                return 1
            ev = o.events + EV_COLUMNS * ne
            ev[0] = kind
            ev[1] = stmt_line
            ev[2] = nf
            ev[3] = nl
            ev[4] = npt
            if kind == K_UNKNOWN:
                ev[5] = ks
                ev[6] = ke
            else:
                ev[5] = first
                ev[6] = last
            ev[7] = _smoothing_value(s.d + first, last - first) if kind == K_S else 0
            ne += 1


def parse(const uint8_t[::1] data not None, bint lines=False):
    """Parse OBJ bytes. Returns (arrays: dict, events: int64 (E, 8), error: dict | None).

    lines=True adds arrays["source_lines"]: a dict v, vt, vn, f, l, p -> int64 (count,), the 1-based
    line on which each of those statements starts (off by default: nothing allocated or written).
    On an error the arrays are partial and must not be used."""
    cdef Buf s
    cdef Counts cnt
    cdef ParseError err1, err2
    cdef Out o
    cdef Py_ssize_t stop
    cdef int failed = 0
    s.d = &data[0] if data.shape[0] > 0 else NULL
    s.n = data.shape[0]
    cnt = Counts(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    err1 = ParseError(0, 0, 0, 0, 0, 0, 0, 0)
    err2 = ParseError(0, 0, 0, 0, 0, 0, 0, 0)
    with nogil:
        _count(&s, &cnt, &err1)
    if err1.code == E_BAD_BYTE or err1.code == E_CONT_EOF:
        return None, None, _error_dict(&err1)
    width = max(2, cnt.vt_width) if cnt.vt else 2
    positions = np.empty((cnt.v, 3), np.float64)
    w = np.ones(cnt.v, np.float64) if cnt.any_w else None
    colors = np.ones((cnt.v, 3), np.float64) if cnt.any_color else None
    texcoords = np.zeros((cnt.vt, width), np.float64)
    normals = np.empty((cnt.vn, 3), np.float64)
    face_start = np.empty(cnt.f + 1, np.int64)
    corner_position = np.empty(cnt.corners_f, np.int64)
    corner_texcoord = np.empty(cnt.corners_f, np.int64)
    corner_normal = np.empty(cnt.corners_f, np.int64)
    line_start = np.empty(cnt.l + 1, np.int64)
    line_position = np.empty(cnt.corners_l, np.int64)
    line_texcoord = np.empty(cnt.corners_l, np.int64)
    point_start = np.empty(cnt.p + 1, np.int64)
    point_position = np.empty(cnt.corners_p, np.int64)
    events = np.empty((cnt.events, EV_COLUMNS), np.int64)
    o.positions = _f64(positions)
    o.w = _f64(w) if w is not None else NULL
    o.colors = _f64(colors) if colors is not None else NULL
    o.texcoords = _f64(texcoords)
    o.tex_width = width
    o.normals = _f64(normals)
    o.face_start = _i64(face_start)
    o.corner_position = _i64(corner_position)
    o.corner_texcoord = _i64(corner_texcoord)
    o.corner_normal = _i64(corner_normal)
    o.line_start = _i64(line_start)
    o.line_position = _i64(line_position)
    o.line_texcoord = _i64(line_texcoord)
    o.point_start = _i64(point_start)
    o.point_position = _i64(point_position)
    o.events = _i64(events)
    source_lines = None
    o.line_v = o.line_vt = o.line_vn = o.line_f = o.line_l = o.line_p = NULL
    if lines:
        source_lines = {key: np.empty(count, np.int64) for key, count in
                        (("v", cnt.v), ("vt", cnt.vt), ("vn", cnt.vn), ("f", cnt.f), ("l", cnt.l),
                         ("p", cnt.p))}
        o.line_v = _i64(source_lines["v"])
        o.line_vt = _i64(source_lines["vt"])
        o.line_vn = _i64(source_lines["vn"])
        o.line_f = _i64(source_lines["f"])
        o.line_l = _i64(source_lines["l"])
        o.line_p = _i64(source_lines["p"])
    o.cap = cnt
    stop = err1.stmt if err1.code != E_NONE else s.n + 1
    with nogil:
        failed = _fill(&s, &o, stop, &err2)
    if failed:
        return None, None, _error_dict(&err2)
    if err1.code != E_NONE:
        return None, None, _error_dict(&err1)
    arrays = dict(positions=positions, position_w=w, colors=colors, texcoords=texcoords,
                  normals=normals, face_start=face_start, corner_position=corner_position,
                  corner_texcoord=corner_texcoord, corner_normal=corner_normal,
                  line_start=line_start, line_position=line_position, line_texcoord=line_texcoord,
                  point_start=point_start, point_position=point_position)
    if source_lines is not None:
        arrays["source_lines"] = source_lines
    return arrays, events, None


cdef double* _f64(cnp.ndarray a):
    return <double*>cnp.PyArray_DATA(a)


cdef int64_t* _i64(cnp.ndarray a):
    return <int64_t*>cnp.PyArray_DATA(a)


cdef dict _error_dict(ParseError* e):
    return {"code": ERROR_NAMES.get(e.code, "internal"), "what": e.what, "line": e.line,
            "start": e.start, "end": e.end, "a": e.a, "b": e.b}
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


cdef int _grisu2(double value, char* buffer, int* K) noexcept nogil:
    """Digits (no sign, value > 0) of a decimal that reads back as exactly `value` (Loitsch's
    Grisu2: always round-trips, shortest in all but rare cases); value = digits * 10^K."""
    cdef uint64_t bits
    memcpy(&bits, &value, 8)
    cdef uint64_t significand = bits & SIG_MASK
    cdef int biased = <int>((bits >> 52) & 0x7FF)
    cdef DiyFp v, pl, mi, w, c_mk, W, Wp, Wm, one, wp_w
    cdef double dk
    cdef int k, index, kappa, length = 0
    cdef uint32_t p1, dd
    cdef uint64_t p2, delta, tmp
    if biased != 0:
        v.f = significand + HIDDEN_BIT
        v.e = biased - 1075
    else:
        v.f = significand
        v.e = -1074
    # boundaries m+ and m-, normalized to m+'s exponent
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
    # v normalized
    w = v
    while not (w.f & HIDDEN_BIT):
        w.f <<= 1
        w.e -= 1
    w.f <<= 11
    w.e -= 11
    # the cached power of ten that brings the exponent into [-60, -32]
    dk = (-61 - pl.e) * 0.30102999566398114 + 347
    k = <int>dk
    if k != dk:
        k += 1
    index = (k >> 3) + 1
    K[0] = -(-348 + index * 8)
    c_mk.f = CACHED_F[index]
    c_mk.e = CACHED_E[index]
    W = _mul(w, c_mk)
    Wp = _mul(pl, c_mk)
    Wm = _mul(mi, c_mk)
    Wm.f += 1
    Wp.f -= 1
    delta = Wp.f - Wm.f
    # digit generation
    one.f = (<uint64_t>1) << (-Wp.e)
    one.e = Wp.e
    wp_w.f = Wp.f - W.f
    p1 = <uint32_t>(Wp.f >> (-one.e))
    p2 = Wp.f & (one.f - 1)
    kappa = 10
    while kappa > 1 and p1 < POW10U[kappa - 1]:
        kappa -= 1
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


def format_double(double x, int precision=-1):
    """One float64 as the writer writes it (bytes); for tests."""
    cdef char out[64]
    cdef int n = _format_double(x, precision, out)
    return out[:n]


cdef inline Py_ssize_t _corner_text(char* p, int64_t pos, int64_t tex, int64_t nrm) noexcept nogil:
    """'p', 'p/t', 'p//n' or 'p/t/n' (1-based) at p; returns the length."""
    cdef Py_ssize_t n = _itoa(pos + 1, p)
    if nrm >= 0:
        p[n] = 47
        n += 1
        if tex >= 0:
            n += _itoa(tex + 1, p + n)
        p[n] = 47
        n += 1
        n += _itoa(nrm + 1, p + n)
    elif tex >= 0:
        p[n] = 47
        n += 1
        n += _itoa(tex + 1, p + n)
    return n


cdef inline int _itoa(int64_t v, char* out) noexcept nogil:
    if v < 0:
        out[0] = 45
        return 1 + _utoa(<uint64_t>(-v), out + 1)
    return _utoa(<uint64_t>v, out)


cdef enum:
    FLOAT_MAX = 48      # bytes of one formatted float64, at most
    INT_MAX = 21        # bytes of one int64 (sign and 19 digits), at most
    CORNER_MAX = 3 * INT_MAX + 3    # bytes of one corner ' p/t/n', at most
    CHUNK = 1 << 20     # bytes per write() call when the text is streamed
    DONE = 5            # Cursor.section after the last byte


cdef int _digit_count(int64_t v) noexcept nogil:
    cdef char tmp[24]
    return _itoa(v, tmp)


cdef void _index_range(const int64_t* a, Py_ssize_t n, int64_t* lo, int64_t* hi) noexcept nogil:
    cdef Py_ssize_t i
    lo[0] = 0
    hi[0] = -1
    if n:
        lo[0] = a[0]
        hi[0] = a[0]
    for i in range(n):
        if a[i] < lo[0]:
            lo[0] = a[i]
        elif a[i] > hi[0]:
            hi[0] = a[i]


cdef Py_ssize_t _corner_most(const int64_t* pos, const int64_t* tex, const int64_t* nrm,
                             Py_ssize_t n) noexcept nogil:
    """The most bytes one corner ' p[/t][/[t]/n]' of these arrays takes, from their index ranges
    (t and n are written only where >= 0)."""
    cdef int64_t lo, hi
    cdef Py_ssize_t most, dt = 0
    _index_range(pos, n, &lo, &hi)
    most = 1 + max(_digit_count(lo + 1), _digit_count(hi + 1))
    if tex != NULL:
        _index_range(tex, n, &lo, &hi)
        if hi >= 0:
            dt = _digit_count(hi + 1)
    if nrm != NULL:
        _index_range(nrm, n, &lo, &hi)
        if hi >= 0:
            return most + 2 + dt + _digit_count(hi + 1)
    return most + (1 + dt if dt else 0)


cdef struct Src:
    # What format_mesh writes: pointers into the caller's arrays (alive while it runs).
    const char* header
    Py_ssize_t hlen
    const double* rows[3]           # positions, texcoords, normals (NULL when empty)
    Py_ssize_t nrows[3]
    int width[3]
    const uint8_t* mode             # per position: 0 'v x y z', 1 '+ w', 2 '+ r g b' (NULL: all 0)
    const double* w
    const double* colors
    Py_ssize_t n_mode_w, n_mode_color
    const int64_t* start[3]         # faces, lines, points: CSR offsets
    const int64_t* position[3]
    const int64_t* texcoord[3]      # NULL: the kind has none (points)
    const int64_t* normal[3]        # NULL: the kind has none (lines, points)
    Py_ssize_t nelem[3]
    Py_ssize_t corner_guess[3]      # bytes of one corner of the kind if its indices are in range
    const int64_t* change_at
    const char* changes
    const int64_t* change_offsets
    Py_ssize_t nk
    int precision


cdef struct Cursor:
    # Where the text stopped, so that formatting resumes in another buffer.
    int section             # 0 header, 1 v, 2 vt, 3 vn rows, 4 elements and change lines, DONE
    Py_ssize_t row          # next row of the section (of the header: its next byte)
    Py_ssize_t k            # next change line block
    Py_ssize_t need         # when stopped early: the most bytes the next row can take
    double float_bytes      # bytes written for numbers so far (each with its blank) ...
    double floats           # ... and how many: the estimate of the rest of the text


cdef Py_ssize_t _emit_numbers(Src* s, Cursor* c, char* p, Py_ssize_t room) noexcept nogil:
    """'v'/'vt'/'vn' rows (c.section 1..3) from c.row on while the next one surely fits.
    (Everything is read into locals first: stores through p may alias any memory, so fields read
    through s and c would be reloaded after every byte written.)"""
    cdef int r = c.section - 1, width = s.width[r], klen = 1 if r == 0 else 2, k, prec = s.precision
    cdef const char* keyword = "v"
    cdef const double* a = s.rows[r]
    cdef const double* w = s.w
    cdef const double* colors = s.colors
    cdef const uint8_t* mode = s.mode if r == 0 else NULL
    cdef Py_ssize_t most = klen + 1 + (width + (3 if mode != NULL else 0)) * (FLOAT_MAX + 1)
    cdef Py_ssize_t q = 0, i = c.row, n = s.nrows[r], floats = 0, need = 0
    if r == 1:
        keyword = "vt"
    elif r == 2:
        keyword = "vn"
    while i < n:
        if room - q < most:
            need = most
            break
        memcpy(p + q, keyword, klen)
        q += klen
        for k in range(width):
            p[q] = 32
            q += 1 + _format_double(a[width * i + k], prec, p + q + 1)
        floats += width
        if mode != NULL:
            if mode[i] == 1:
                p[q] = 32
                q += 1 + _format_double(w[i], prec, p + q + 1)
                floats += 1
            elif mode[i] == 2:
                for k in range(3):
                    p[q] = 32
                    q += 1 + _format_double(colors[3 * i + k], prec, p + q + 1)
                floats += 3
        p[q] = 10
        q += 1
        i += 1
    c.float_bytes += q - (i - c.row) * (klen + 1)
    c.floats += floats
    c.row = i
    c.need = need
    return q


cdef inline int _element_kind(Src* s, Py_ssize_t e, Py_ssize_t* x) noexcept nogil:
    """Element number e (faces, then lines, then points) as (kind, index x within the kind)."""
    if e < s.nelem[0]:
        x[0] = e
        return 0
    if e < s.nelem[0] + s.nelem[1]:
        x[0] = e - s.nelem[0]
        return 1
    x[0] = e - s.nelem[0] - s.nelem[1]
    return 2


cdef Py_ssize_t _emit_elements(Src* s, Cursor* c, char* p, Py_ssize_t room) noexcept nogil:
    """'f'/'l'/'p' rows from element c.row on, each after the change lines (o/g/usemtl/s) due
    before it, then the change lines after the last element; while the next row (or block of
    change lines) surely fits."""
    cdef Py_ssize_t total = s.nelem[0] + s.nelem[1] + s.nelem[2], nk = s.nk
    cdef Py_ssize_t q = 0, e = c.row, k = c.k, most = 0, x = 0, end, offset, cc, c0, c1
    cdef const int64_t* at = s.change_at
    cdef const int64_t* off = s.change_offsets
    cdef const char* chg = s.changes
    cdef const int64_t* st
    cdef const int64_t* pos
    cdef const int64_t* tex
    cdef const int64_t* nrm
    cdef int kind
    cdef char letter
    cdef bint stopped = False
    while not stopped:
        if e >= total:
            while k < nk:
                most = off[k + 1] - off[k]
                if room - q < most:
                    stopped = True
                    break
                memcpy(p + q, chg + off[k], most)
                q += most
                k += 1
            break
        kind = _element_kind(s, e, &x)
        offset = e - x
        end = s.nelem[kind]
        st = s.start[kind]
        pos = s.position[kind]
        tex = s.texcoord[kind]
        nrm = s.normal[kind]
        letter = 102 if kind == 0 else 108 if kind == 1 else 112
        while x < end:
            while k < nk and at[k] <= offset + x:
                most = off[k + 1] - off[k]
                if room - q < most:
                    stopped = True
                    break
                memcpy(p + q, chg + off[k], most)
                q += most
                k += 1
            if stopped:
                break
            c0 = st[x]
            c1 = st[x + 1]
            most = 2 + (c1 - c0) * CORNER_MAX
            if c1 - c0 > 64 and room - q < most:    # a long row: bound it by its own indices
                most = 2 + (c1 - c0) * _corner_most(pos + c0, tex + c0 if tex != NULL else NULL,
                                                    nrm + c0 if nrm != NULL else NULL, c1 - c0)
            if room - q < most:
                stopped = True
                break
            p[q] = letter
            for cc in range(c0, c1):
                p[q + 1] = 32
                q += 2 + _corner_text(p + q + 2, pos[cc], tex[cc] if tex != NULL else -1,
                                      nrm[cc] if nrm != NULL else -1) - 1
            p[q + 1] = 10
            q += 2
            x += 1
        e = offset + x
    c.need = most if stopped else 0
    c.row = e
    c.k = k
    return q


cdef Py_ssize_t _emit(Src* s, Cursor* c, char* p, Py_ssize_t room) noexcept nogil:
    """The text from the cursor on, whole rows into p[0:room] while the next one surely fits (the
    header byte by byte); returns the bytes written. Ends with c.section == DONE, or with c.need =
    the most bytes the next row can take (given that much room, the next call goes on)."""
    cdef Py_ssize_t q = 0, n
    while c.section < DONE:
        if c.section == 0:
            n = s.hlen - c.row
            if n > room - q:
                n = room - q
            memcpy(p + q, s.header + c.row, n)
            q += n
            c.row += n
            if c.row < s.hlen:
                c.need = 1
                return q
        elif c.section <= 3:
            q += _emit_numbers(s, c, p + q, room - q)
            if c.need:
                return q
        else:
            q += _emit_elements(s, c, p + q, room - q)
            if c.need:
                return q
        c.section += 1
        c.row = 0
    c.need = 0
    return q


cdef Py_ssize_t _rest_estimate(Src* s, Cursor* c) noexcept nogil:
    """About how many bytes the text has after the cursor: integers at their digit-count bound,
    numbers at the average length written so far (2 bytes, ' 0', before the first)."""
    cdef double per_float = c.float_bytes / c.floats if c.floats > 0 else 2.0
    cdef double est = 0.0, left, extra
    cdef Py_ssize_t r, kind, e0, x = 0, n, i
    cdef int klen
    if c.section == 0:
        est += s.hlen - c.row
    for r in range(3):
        if c.section > r + 1:
            continue
        n = s.nrows[r]
        left = n - (c.row if c.section == r + 1 else 0)
        klen = 1 if r == 0 else 2
        extra = 0.0
        if r == 0 and n:
            extra = (s.n_mode_w + 3.0 * s.n_mode_color) * left / n
        est += left * (klen + 1) + (left * s.width[r] + extra) * per_float
    if c.section <= 4:
        e0 = c.row if c.section == 4 else 0
        kind = _element_kind(s, e0, &x)
        for i in range(kind, 3):
            n = s.nelem[i]
            if i > kind:
                x = 0
            if x < n:
                est += 2.0 * (n - x) + <double>(s.start[i][n] - s.start[i][x]) * s.corner_guess[i]
        if s.nk:
            est += s.change_offsets[s.nk] - s.change_offsets[c.k]
    return <Py_ssize_t>est


cdef object _format_whole(Src* s, Cursor* c):
    """The whole text as one bytes object. It starts at the estimated size and grows (realloc:
    large blocks are remapped, not copied) to what is written plus a re-estimate of the rest from
    the numbers so far, by at least an eighth; so it holds at most about 1.15 times the text."""
    cdef Py_ssize_t cap, q = 0, more, grown
    cdef PyObject* out
    cdef char* p
    with nogil:
        cap = _rest_estimate(s, c) + 64
    out = PyBytes_FromStringAndSize(NULL, cap)
    if out == NULL:
        raise MemoryError()
    while True:
        p = PyBytes_AS_STRING(out)
        with nogil:
            q += _emit(s, c, p + q, cap - q)
            more = _rest_estimate(s, c)
        if c.section == DONE:
            break
        more += more // 64 + 64
        grown = q + (more if more > c.need else c.need)
        if grown < cap + cap // 8:
            grown = cap + cap // 8
        if _PyBytes_Resize(&out, grown) < 0:
            raise MemoryError()
        cap = grown
    if _PyBytes_Resize(&out, q) < 0:
        raise MemoryError()
    result = <object>out
    Py_DECREF(out)
    return result


cdef Py_ssize_t _format_streamed(Src* s, Cursor* c, write) except -1:
    """The text given to write() in bytes chunks of at most CHUNK (or one row, if longer)."""
    cdef Py_ssize_t cap = CHUNK, q, total = 0
    cdef char* buf = <char*>malloc(cap)
    cdef char* grown
    if buf == NULL:
        raise MemoryError()
    try:
        while True:
            with nogil:
                q = _emit(s, c, buf, cap)
            if q:
                write(buf[:q])
                total += q
            if c.section == DONE:
                return total
            if q == 0:                      # one row needs more than the whole buffer
                grown = <char*>realloc(buf, c.need)
                if grown == NULL:
                    raise MemoryError()
                buf = grown
                cap = c.need
    finally:
        free(buf)


def format_mesh(bytes header not None,
                const double[:, ::1] positions not None, const uint8_t[::1] vertex_mode,
                const double[::1] position_w, const double[:, ::1] colors,
                const double[:, ::1] texcoords not None, const double[:, ::1] normals not None,
                const int64_t[::1] face_start not None, const int64_t[::1] corner_position not None,
                const int64_t[::1] corner_texcoord not None, const int64_t[::1] corner_normal not None,
                const int64_t[::1] line_start not None, const int64_t[::1] line_position not None,
                const int64_t[::1] line_texcoord not None,
                const int64_t[::1] point_start not None, const int64_t[::1] point_position not None,
                const int64_t[::1] change_at not None, bytes changes not None,
                const int64_t[::1] change_offsets not None, int precision=-1, write=None):
    """The OBJ text, formatted without the GIL in bounded pieces.

    header: mtllib (and name-table) lines; vertex_mode (V,) uint8 0 'v x y z', 1 '+ w', 2 '+ r g b'
    (None: all 0); change_at (K,) sorted element numbers (faces, then lines, then points) before
    which changes[change_offsets[k]:change_offsets[k+1]] (o/g/usemtl/s lines) are written.
    write None: returns the whole text (bytes), held in a buffer sized from an estimate that is
    close to the text (integers by their digit counts, numbers by what was written so far), never
    from a worst case. write a callable: it is given the text in order, as bytes chunks of at most
    1 MiB (a row longer than that in one chunk), and the number of bytes written is returned; the
    text is then never held whole."""
    cdef Py_ssize_t nv = positions.shape[0], nt = texcoords.shape[0], nn = normals.shape[0]
    cdef int tw = texcoords.shape[1]
    cdef Py_ssize_t nf = face_start.shape[0] - 1, nl = line_start.shape[0] - 1
    cdef Py_ssize_t npt = point_start.shape[0] - 1
    cdef Py_ssize_t nc = corner_position.shape[0], nlc = line_position.shape[0]
    cdef Py_ssize_t npc = point_position.shape[0], nk = change_at.shape[0]
    cdef Py_ssize_t e
    cdef Src s
    cdef Cursor c
    cdef bint bad = False
    if nf < 0 or nl < 0 or npt < 0:
        raise ValueError("element start arrays need at least one entry")
    if corner_texcoord.shape[0] != nc or corner_normal.shape[0] != nc or line_texcoord.shape[0] != nlc:
        raise ValueError("corner arrays of different lengths")
    if change_offsets.shape[0] != nk + 1 or (nk and change_offsets[nk] > len(changes)):
        raise ValueError("bad change table")
    s.mode = NULL
    s.w = NULL
    s.colors = NULL
    s.n_mode_w = 0
    s.n_mode_color = 0
    if vertex_mode is not None:
        if vertex_mode.shape[0] != nv:
            raise ValueError("vertex_mode length")
        s.mode = &vertex_mode[0] if nv else NULL
        if position_w is not None and position_w.shape[0] == nv and nv:
            s.w = &position_w[0]
        if colors is not None and colors.shape[0] == nv and colors.shape[1] == 3 and nv:
            s.colors = &colors[0, 0]
        for e in range(nv):
            if (vertex_mode[e] == 1 and s.w == NULL) or (vertex_mode[e] == 2 and s.colors == NULL) \
                    or vertex_mode[e] > 2:
                raise ValueError("vertex_mode names a missing w/colors array")
            s.n_mode_w += vertex_mode[e] == 1
            s.n_mode_color += vertex_mode[e] == 2
    if positions.shape[1] != 3 or normals.shape[1] != 3 or tw > 3:
        raise ValueError("bad array widths")
    for e in range(nf):
        if face_start[e] > face_start[e + 1]:
            bad = True
    for e in range(nl):
        if line_start[e] > line_start[e + 1]:
            bad = True
    for e in range(npt):
        if point_start[e] > point_start[e + 1]:
            bad = True
    if bad or face_start[0] != 0 or face_start[nf] != nc or line_start[0] != 0 \
            or line_start[nl] != nlc or point_start[0] != 0 or point_start[npt] != npc:
        raise ValueError("element start arrays do not match the corner arrays")
    for e in range(nk):
        if change_offsets[e] > change_offsets[e + 1] or change_offsets[e] < 0 \
                or (e and change_at[e] < change_at[e - 1]):
            raise ValueError("bad change table")
    s.header = header
    s.hlen = len(header)
    s.rows[0] = &positions[0, 0] if nv else NULL
    s.rows[1] = &texcoords[0, 0] if nt and tw else NULL
    s.rows[2] = &normals[0, 0] if nn else NULL
    s.nrows[0] = nv
    s.nrows[1] = nt
    s.nrows[2] = nn
    s.width[0] = 3
    s.width[1] = tw
    s.width[2] = 3
    s.start[0] = &face_start[0]
    s.start[1] = &line_start[0]
    s.start[2] = &point_start[0]
    s.position[0] = &corner_position[0] if nc else NULL
    s.position[1] = &line_position[0] if nlc else NULL
    s.position[2] = &point_position[0] if npc else NULL
    s.texcoord[0] = &corner_texcoord[0] if nc else NULL
    s.texcoord[1] = &line_texcoord[0] if nlc else NULL
    s.texcoord[2] = NULL
    s.normal[0] = &corner_normal[0] if nc else NULL
    s.normal[1] = NULL
    s.normal[2] = NULL
    s.nelem[0] = nf
    s.nelem[1] = nl
    s.nelem[2] = npt
    s.change_at = &change_at[0] if nk else NULL
    s.changes = changes
    s.change_offsets = &change_offsets[0]
    s.nk = nk
    s.precision = precision
    # one corner at most: ' ' + position [+ '/' texcoord] [+ '/' [texcoord] '/' normal] (1-based)
    s.corner_guess[0] = 1 + _digit_count(nv) + ((2 + _digit_count(nn) + (_digit_count(nt) if nt else 0))
                                               if nn else (1 + _digit_count(nt) if nt else 0))
    s.corner_guess[1] = 1 + _digit_count(nv) + (1 + _digit_count(nt) if nt else 0)
    s.corner_guess[2] = 1 + _digit_count(nv)
    c = Cursor(0, 0, 0, 0, 0.0, 0.0)
    if write is None:
        return _format_whole(&s, &c)
    return _format_streamed(&s, &c, write)
