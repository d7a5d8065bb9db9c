# Union-find over an array of parents (cimported by the native modules that join things into
# components: core/_graph.pyx, core/_topology.pyx, ops/normals/_normals.pyx, ops/_uv_topology.pyx; nothing
# here is compiled on its own). parent[x] == x marks a root; uf_union makes the smaller root the
# parent, so every component's root is its smallest element and parent[i] <= i throughout.

from libc.stdint cimport int32_t, int64_t

ctypedef fused label_t:
    int32_t
    int64_t


cdef inline label_t uf_find(label_t* parent, label_t x) noexcept nogil:
    # the root of x, with path halving
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


cdef inline void uf_union(label_t* parent, label_t a, label_t b) noexcept nogil:
    a = uf_find(parent, a)
    b = uf_find(parent, b)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b
