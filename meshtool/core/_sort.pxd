# The small-array sort shared by the native op modules (cimported by ops/_uv_union.pyx and
# ops/_csg.pyx; nothing here is compiled on its own): most arrays they sort hold a handful of
# elements, where an insertion sort beats qsort's call overhead; longer ones go to qsort. And the
# lookup in a sorted array (ops/_csg.pyx, ops/_flips.pyx).
#
#     sort_small(v, n, size, cmp, small)   sorts n elements of `size` bytes at v in place, in the
#                                          order of cmp (qsort's comparator); stable up to `small`
#     sorted_contains(v, n, x)             whether the n sorted int64 at v hold x (a scan without
#                                          branches up to 16, else a binary search)
#
# Inlined with a constant size and comparator, the C compiler turns the element copies into
# plain moves and inlines cmp: the same code as an insertion sort written for the element type.

from libc.stdint cimport int64_t
from libc.stdlib cimport qsort
from libc.string cimport memcpy

ctypedef int (*compare_t)(const void*, const void*) noexcept nogil

cdef enum:
    SORT_MAX_ELEMENT = 256   # bytes: larger elements always go to qsort


cdef inline void sort_small(void* v, Py_ssize_t n, size_t size, compare_t cmp,
                            Py_ssize_t small) noexcept nogil:
    """Sort v[:n] (elements of `size` bytes) by cmp: insertion sort when n <= small, else qsort."""
    cdef char* a = <char*>v
    cdef char held[SORT_MAX_ELEMENT]
    cdef Py_ssize_t i, j
    if n > small or size > SORT_MAX_ELEMENT:
        qsort(v, n, size, cmp)
        return
    for i in range(1, n):
        # element i goes after the last of a[:i] that is not greater than it
        memcpy(held, a + i * size, size)
        j = i - 1
        while j >= 0 and cmp(a + j * size, held) > 0:
            memcpy(a + (j + 1) * size, a + j * size, size)
            j -= 1
        memcpy(a + (j + 1) * size, held, size)


cdef inline bint sorted_contains(const int64_t* v, Py_ssize_t n, int64_t x) noexcept nogil:
    cdef Py_ssize_t lo = 0, hi = n, mid, i
    cdef bint found = False
    if n <= 16:  # the usual case: a short list, scanned without branches to mispredict
        for i in range(n):
            found |= v[i] == x
        return found
    while lo < hi:
        mid = (lo + hi) >> 1
        if v[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo < n and v[lo] == x
