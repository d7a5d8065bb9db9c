# _format.pxi: included by _native.pyx (one compiled module, so every call is inlined);
# the writer: rows of v/vt/vn/f/l/p/o/g/usemtl/s text formatted without the
# GIL into a buffer, resumable from a cursor (whole result or 1 MiB streamed chunks).
# The shared declarations (statement kinds, error codes, ParseError, Buf) are in _native.pyx.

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
    Py_ssize_t elem_end             # elements (faces, lines, points numbered on) end here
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
    cdef Py_ssize_t total = s.elem_end, nk = s.nk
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
        if end > total - offset:    # a row range ending inside this kind
            end = total - offset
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


cdef Py_ssize_t _write_rows(write, const char* p, Py_ssize_t n) except -1:
    """p[0:n] (whole rows) given to write() as _format_streamed gives it: chunks of at most CHUNK
    bytes that end at a row's end (a row longer than CHUNK whole)."""
    cdef Py_ssize_t a = 0, b
    while a < n:
        b = n
        if n - a > CHUNK:
            b = a + CHUNK
            while b > a and p[b - 1] != 10:
                b -= 1
            if b == a:      # one row longer than a chunk: up to its end
                b = a + CHUNK
                while b < n and p[b - 1] != 10:
                    b += 1
        write(p[a:b])
        a = b
    return n
