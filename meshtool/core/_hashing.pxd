# Hash helpers shared by the native op modules (cimported; nothing here is compiled on its own).

from libc.stdint cimport uint64_t


cdef inline uint64_t mix64(uint64_t h) noexcept nogil:
    # splitmix64 finalizer: every input bit affects every output bit
    h ^= h >> 30
    h *= <uint64_t>0xBF58476D1CE4E5B9
    h ^= h >> 27
    h *= <uint64_t>0x94D049BB133111EB
    h ^= h >> 31
    return h


# ---- exact rows of three doubles (bit for bit, -0.0 as +0.0), e.g. normals stored once -------------
from libc.stdlib cimport free, malloc
from libc.string cimport memcpy, memset
from libc.stdint cimport int64_t


cdef extern from *:
    """
    #if defined(__GNUC__)
    #define MESHTOOL_PREFETCH(p) __builtin_prefetch(p)
    #else
    #define MESHTOOL_PREFETCH(p) ((void)0)
    #endif
    """
    void MESHTOOL_PREFETCH(const void* p) noexcept nogil


cdef inline uint64_t bits64(double x) noexcept nogil:
    # + 0.0 turns -0.0 into +0.0, so the two zeros (equal as numbers) hash and compare alike
    cdef double y = x + 0.0
    cdef uint64_t b
    memcpy(&b, &y, sizeof(double))  # not a pointer cast: that breaks strict aliasing under -O3
    return b


cdef inline uint64_t row_hash3(double x, double y, double z) noexcept nogil:
    # the row hash of core/_rows.pyx (mix64 chained over the components' bits) for k = 3
    cdef uint64_t h = <uint64_t>0x9E3779B97F4A7C15
    h = mix64(h ^ bits64(x))
    h = mix64(h ^ bits64(y))
    return mix64(h ^ bits64(z))


cdef struct RowTable3:
    # open addressing, linear probing; an entry is (31 hash bits << 32 | row), -1 when empty, so a
    # probe reads a row only when the hash bits match (almost always a true duplicate). The caller
    # allocates `slot` (a power of two of int64, all -1; mask = size - 1, shift = 64 - log2 size)
    # and `rows` (room for every row it inserts); a grown table's slots are malloc'ed (owned).
    int64_t* slot
    uint64_t mask
    int shift               # slot of hash h: h >> shift
    double* rows            # n rows of 3 (owned by the caller)
    Py_ssize_t n
    bint owned              # slot was malloc'ed by row_table3_grow (free it when done)


cdef inline void row_table3_prefetch(RowTable3* t, uint64_t h) noexcept nogil:
    MESHTOOL_PREFETCH(t.slot + (h >> t.shift))


cdef inline int row_table3_grow(RowTable3* t) noexcept nogil:
    """Double the capacity (rehash the rows); 0 on success, -1 out of memory."""
    cdef uint64_t cap = (t.mask + 1) << 1, h, i
    cdef int64_t* slot = <int64_t*>malloc(cap * sizeof(int64_t))
    cdef Py_ssize_t r
    cdef double* row
    if slot == NULL:
        return -1
    memset(slot, 0xFF, cap * sizeof(int64_t))
    if t.owned:
        free(t.slot)
    t.slot = slot
    t.owned = 1
    t.mask = cap - 1
    t.shift -= 1
    for r in range(t.n):
        row = t.rows + 3 * r
        h = row_hash3(row[0], row[1], row[2])
        i = h >> t.shift
        while t.slot[i] >= 0:
            i = (i + 1) & t.mask
        t.slot[i] = <int64_t>((h & <uint64_t>0x7FFFFFFF) << 32) | r
    return 0


cdef inline Py_ssize_t row_table3_insert(RowTable3* t, double x, double y, double z,
                                         uint64_t h) noexcept nogil:
    """Index of row (x, y, z) with hash h = row_hash3(x, y, z), appended (with -0.0 as +0.0) if
    new; -1 when out of memory."""
    cdef uint64_t i = h >> t.shift
    cdef int64_t e, tag = <int64_t>(h & <uint64_t>0x7FFFFFFF)
    cdef double* row
    while True:
        e = t.slot[i]
        if e < 0:
            break
        if (e >> 32) == tag:
            row = t.rows + 3 * (e & <int64_t>0xFFFFFFFF)
            if bits64(row[0]) == bits64(x) and bits64(row[1]) == bits64(y) \
                    and bits64(row[2]) == bits64(z):
                return e & <int64_t>0xFFFFFFFF
        i = (i + 1) & t.mask
    row = t.rows + 3 * t.n
    row[0] = x + 0.0
    row[1] = y + 0.0
    row[2] = z + 0.0
    t.slot[i] = (tag << 32) | t.n
    t.n += 1
    if <uint64_t>(2 * t.n) > t.mask + 1:
        if row_table3_grow(t) < 0:
            return -1
    return t.n - 1
