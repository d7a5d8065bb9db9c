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
