# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native single pass of uv-check's UV topology: half-edges of the UV faces grouped by welded 3D
edge and by UV pair (UV borders, seams), and islands by union-find over shared wedges.

    uv_edge_topology(corner_position, pos_id, corner_texcoord, uv_id, face_start, face_uv)
        corner_position, corner_texcoord  (C,) int64 the mesh's corner indices
        pos_id (P,), uv_id (T,)  int64 welded id of each position / texcoord (compact: < P, < T)
        face_start (F + 1,) int64 the faces' first corners (the mesh's; a face's next corner
                   wraps around);  face_uv (F,) uint8 1 for UV faces (the others are ignored)
        -> he_corner (H,) int64 or None   corners owning a half-edge (a UV face's corner whose
                                welded position differs from the next corner's), in corner order;
                                None when that is every corner (he_corner = arange(C))
           he_interior (H,) bool  another half-edge has the same 3D edge and the same UV pair
           seam_he (Hs,) int64    the half-edges (index into he_*) whose 3D edge is a seam, in order
           seam_of (Hs,) int64    the seam number of each (seams numbered by first half-edge)
           seam_first (S,) int64  the first half-edge of each seam edge
           n_islands, face_island (F,) int64  faces joined through shared wedges (a corner's
                                welded position with its welded UV), numbered by their lowest
                                face; -1 for faces without UV corners
        A 3D edge is a seam when its half-edges carry two or more distinct UV pairs.

Layout: every table is int32 (C < 2**31 - 1 checked; the caller falls back to numpy beyond) and
grows in creation order, so the passes follow the mesh's index order instead of a hash table's.
The UV groups of a vertex's edges form one short chain from the edge's smaller welded position
(a record per group: hi, its UV pair, count, next, edge); the wedges of a position a chain of
(uv, first face, next). A position with more than CHAIN_LIMIT corners (a fan's centre) keeps its
groups and wedges in hash tables instead, allocated only when such a position exists.

Bounds safety: every index read from the inputs is checked against its array before use
(ValueError otherwise); everything else indexes the tables allocated here.
"""

import numpy as np

cimport numpy as cnp
from libc.stdint cimport int32_t, int64_t, uint64_t

from meshtool.core._hashing cimport mix64
from meshtool.core._union_find cimport uf_find, uf_union

cnp.import_array()

cdef int32_t CHAIN_LIMIT = 64
# group record fields (int32 each): the larger welded position, the UV ids at the smaller / larger
# end, how many half-edges, the next record in the chain, the edge
DEF G_HI = 0
DEF G_ULO = 1
DEF G_UHI = 2
DEF G_COUNT = 3
DEF G_NEXT = 4
DEF G_EDGE = 5
DEF G_SIZE = 6
# wedge record: the welded UV, the first face, the next wedge of the position
DEF W_UV = 0
DEF W_FACE = 1
DEF W_NEXT = 2
DEF W_SIZE = 3
# per position: half-edges leaving it as the smaller end, corners at it
DEF P_DEG = 0
DEF P_AT = 1


cdef Py_ssize_t _pow2_above(Py_ssize_t n):
    cdef Py_ssize_t size = 16
    while size < n + n // 4 + 1:
        size *= 2
    return size


cdef int _check_inputs(const int64_t[::1] cp, const int64_t[::1] pos_id, const int64_t[::1] ct,
                       const int64_t[::1] uv_id, const int64_t[::1] fs, const unsigned char[::1] face_uv) except -1:
    cdef Py_ssize_t n = cp.shape[0], n_pos = pos_id.shape[0], n_uv = uv_id.shape[0], n_faces = face_uv.shape[0]
    cdef Py_ssize_t c, f
    if ct.shape[0] != n or fs.shape[0] != n_faces + 1:
        raise ValueError("corner_texcoord must have one entry per corner, face_start one per face + 1")
    if n >= 2147483647 or n_pos >= 2147483647 or n_uv >= 2147483647:
        raise ValueError("more than 2**31 - 1 corners: too many for the int32 tables")
    if fs[0] != 0 or fs[n_faces] != n:
        raise ValueError("face_start must run from 0 to the number of corners")
    for f in range(n_faces):
        if fs[f + 1] < fs[f]:
            raise ValueError("face_start must not decrease")
    for c in range(n_pos):
        if pos_id[c] < 0 or pos_id[c] >= n_pos:
            raise ValueError("pos_id must be compact welded ids")
    for c in range(n_uv):
        if uv_id[c] < 0 or uv_id[c] >= n_uv:
            raise ValueError("uv_id must be compact welded ids")
    for c in range(n):
        if cp[c] < 0 or cp[c] >= n_pos:
            raise ValueError("corner_position index out of range")
    for f in range(n_faces):
        if face_uv[f]:
            for c in range(fs[f], fs[f + 1]):
                if ct[c] < 0 or ct[c] >= n_uv:
                    raise ValueError("corner_texcoord of a UV face's corner out of range")
    return 0


def uv_edge_topology(const int64_t[::1] corner_position, const int64_t[::1] pos_id,
                     const int64_t[::1] corner_texcoord, const int64_t[::1] uv_id,
                     const int64_t[::1] face_start, const unsigned char[::1] face_uv):
    _check_inputs(corner_position, pos_id, corner_texcoord, uv_id, face_start, face_uv)
    cdef Py_ssize_t n_faces = face_uv.shape[0], n_pos = max(pos_id.shape[0], 1)
    cdef Py_ssize_t f, c, s, e
    cdef int32_t a, b, lo
    cdef bint need_table = False
    per_pos_arr = np.zeros((n_pos, 2), dtype=np.int32)
    cdef int32_t[:, ::1] per_pos = per_pos_arr
    with nogil:
        for f in range(n_faces):
            if not face_uv[f]:
                continue
            s = face_start[f]
            e = face_start[f + 1]
            for c in range(s, e):
                a = <int32_t>pos_id[corner_position[c]]
                b = <int32_t>pos_id[corner_position[c + 1 if c + 1 < e else s]]
                per_pos[a, P_AT] += 1
                if per_pos[a, P_AT] > CHAIN_LIMIT:
                    need_table = True
                if a != b:
                    lo = a if a < b else b
                    per_pos[lo, P_DEG] += 1
                    if per_pos[lo, P_DEG] > CHAIN_LIMIT:
                        need_table = True
    return _topology(corner_position, pos_id, corner_texcoord, uv_id, face_start, face_uv, per_pos_arr,
                     need_table)



cdef inline int32_t _new_group(int32_t[:, ::1] grp, int32_t hi, int32_t ulo, int32_t uhi, int32_t nxt,
                               int32_t e, int32_t* n_groups) noexcept nogil:
    # a new group (its low vertex is the caller's to record): edge e, next nxt in its chain
    cdef int32_t g = n_groups[0]
    n_groups[0] += 1
    grp[g, G_HI] = hi
    grp[g, G_ULO] = ulo
    grp[g, G_UHI] = uhi
    grp[g, G_COUNT] = 0
    grp[g, G_NEXT] = nxt
    grp[g, G_EDGE] = e
    return g

cdef inline int32_t _hashed_group(int32_t[:, ::1] grp, int32_t[::1] grp_lo, int32_t[::1] table,
                                  uint64_t mask, int32_t lo, int32_t hi, int32_t ulo, int32_t uhi,
                                  int32_t* n_groups, int32_t* n_edges) noexcept nogil:
    # the group of (lo, hi, ulo, uhi) for a position of huge degree: the table maps (lo, hi) to the
    # edge's first group; the edge's groups are chained by G_NEXT
    cdef uint64_t slot = mix64(mix64(<uint64_t>lo ^ <uint64_t>0x9E3779B97F4A7C15) ^ <uint64_t>hi) & mask
    cdef int32_t g, last = -1, e
    while True:
        g = table[slot]
        if g < 0 or (grp_lo[g] == lo and grp[g, G_HI] == hi):
            break
        slot = (slot + 1) & mask
    if g >= 0:
        e = grp[g, G_EDGE]
        while g >= 0:
            if grp[g, G_ULO] == ulo and grp[g, G_UHI] == uhi:
                return g
            last = g
            g = grp[g, G_NEXT]
    else:
        e = n_edges[0]
        n_edges[0] += 1
    g = _new_group(grp, hi, ulo, uhi, -1, e, n_groups)
    grp_lo[g] = lo
    if last < 0:
        table[slot] = g
    else:
        grp[last, G_NEXT] = g
    return g


cdef inline int32_t _chained_group(int32_t[:, ::1] grp, int32_t[::1] vhead, int32_t lo, int32_t hi,
                                   int32_t ulo, int32_t uhi, int32_t* n_groups, int32_t* n_edges) noexcept nogil:
    # the group of (lo, hi, ulo, uhi) in the chain of lo's groups (all its edges' groups)
    cdef int32_t g = vhead[lo], e = -1
    while g >= 0:
        if grp[g, G_HI] == hi:
            e = grp[g, G_EDGE]
            if grp[g, G_ULO] == ulo and grp[g, G_UHI] == uhi:
                return g
        g = grp[g, G_NEXT]
    if e < 0:
        e = n_edges[0]
        n_edges[0] += 1
    g = _new_group(grp, hi, ulo, uhi, vhead[lo], e, n_groups)
    vhead[lo] = g
    return g


cdef inline int32_t _wedge(int32_t[:, ::1] wed, int32_t[::1] whead, int32_t[::1] wpos, int32_t[::1] wtable,
                           uint64_t wmask, bint hashed, int32_t a, int32_t ua, int32_t f,
                           int32_t* n_wedges) noexcept nogil:
    # the first face of the wedge (a, ua), or -1 after creating it with face f
    cdef int32_t w
    cdef uint64_t slot = 0
    if not hashed:
        w = whead[a]
        while w >= 0 and wed[w, W_UV] != ua:
            w = wed[w, W_NEXT]
    else:
        slot = mix64(mix64(<uint64_t>a ^ <uint64_t>0x2545F4914F6CDD1D) ^ <uint64_t>ua) & wmask
        while True:
            w = wtable[slot]
            if w < 0 or (wpos[w] == a and wed[w, W_UV] == ua):
                break
            slot = (slot + 1) & wmask
    if w >= 0:
        return wed[w, W_FACE]
    w = n_wedges[0]
    n_wedges[0] += 1
    wed[w, W_UV] = ua
    wed[w, W_FACE] = f
    if hashed:
        wpos[w] = a
        wtable[slot] = w
    else:
        wed[w, W_NEXT] = whead[a]
        whead[a] = w
    return -1


cdef object _topology(const int64_t[::1] corner_position, const int64_t[::1] pos_id,
                      const int64_t[::1] corner_texcoord, const int64_t[::1] uv_id,
                      const int64_t[::1] face_start, const unsigned char[::1] face_uv, object per_pos_arr,
                      bint need_table):
    cdef Py_ssize_t n = corner_position.shape[0], n_pos = per_pos_arr.shape[0], n_faces = face_uv.shape[0]
    cdef Py_ssize_t size = _pow2_above(n) if need_table else 1
    cdef int32_t[:, ::1] per_pos = per_pos_arr
    # np.empty: a table's pages are touched only as far as it is filled
    grp_arr = np.empty((max(n, 1), G_SIZE), dtype=np.int32)
    grp_lo_arr = np.empty(max(n, 1) if need_table else 1, dtype=np.int32)
    table_arr = np.full(size, -1, dtype=np.int32)
    wtable_arr = np.full(size, -1, dtype=np.int32)
    wpos_arr = np.empty(max(n, 1) if need_table else 1, dtype=np.int32)
    vhead_arr = np.full(n_pos, -1, dtype=np.int32)
    whead_arr = np.full(n_pos, -1, dtype=np.int32)
    wed_arr = np.empty((max(n, 1), W_SIZE), dtype=np.int32)
    he_group_arr = np.empty(max(n, 1), dtype=np.int32)
    he_corner_arr = np.empty(max(n, 1), dtype=np.int64)
    parent_arr = np.arange(max(n_faces, 1), dtype=np.int32)
    cdef int32_t[:, ::1] grp = grp_arr
    cdef int32_t[::1] grp_lo = grp_lo_arr
    cdef int32_t[::1] table = table_arr
    cdef int32_t[::1] wtable = wtable_arr
    cdef int32_t[::1] wpos = wpos_arr
    cdef int32_t[::1] vhead = vhead_arr
    cdef int32_t[::1] whead = whead_arr
    cdef int32_t[:, ::1] wed = wed_arr
    cdef int32_t[::1] he_group = he_group_arr
    cdef int64_t[::1] he_corner = he_corner_arr
    cdef int32_t* pp = <int32_t*>cnp.PyArray_DATA(parent_arr)
    cdef uint64_t mask = <uint64_t>(size - 1)
    cdef int32_t a, b, ua, ub, lo, hi, ulo, uhi, g, other
    cdef int32_t n_groups = 0, n_edges = 0, n_wedges = 0
    cdef Py_ssize_t f, c, s, e, nx
    cdef Py_ssize_t n_he = 0, dense = 0  # half-edges h < dense are corner h
    with nogil:
        for f in range(n_faces):
            if not face_uv[f]:
                continue
            s = face_start[f]
            e = face_start[f + 1]
            for c in range(s, e):
                nx = c + 1 if c + 1 < e else s
                a = <int32_t>pos_id[corner_position[c]]
                b = <int32_t>pos_id[corner_position[nx]]
                ua = <int32_t>uv_id[corner_texcoord[c]]
                # islands: the faces of a wedge (welded position, welded UV) join its first face
                other = _wedge(wed, whead, wpos, wtable, mask, per_pos[a, P_AT] > CHAIN_LIMIT, a, ua,
                               <int32_t>f, &n_wedges)
                if other >= 0:
                    uf_union(pp, <int32_t>f, other)
                if a == b:  # a repeated position in one face is no edge
                    continue
                ub = <int32_t>uv_id[corner_texcoord[nx]]
                if a < b:
                    lo, hi, ulo, uhi = a, b, ua, ub
                else:
                    lo, hi, ulo, uhi = b, a, ub, ua
                if per_pos[lo, P_DEG] <= CHAIN_LIMIT:
                    g = _chained_group(grp, vhead, lo, hi, ulo, uhi, &n_groups, &n_edges)
                else:
                    g = _hashed_group(grp, grp_lo, table, mask, lo, hi, ulo, uhi, &n_groups, &n_edges)
                grp[g, G_COUNT] += 1
                he_group[n_he] = g
                if n_he != c or dense < n_he:  # he_corner[:dense] is the identity, written at the end
                    he_corner[n_he] = c
                else:
                    dense += 1
                n_he += 1
        for c in range(dense if dense < n_he else 0):
            he_corner[c] = c
    islands = _islands(pp, face_start, face_uv)
    seams = _seams(grp, he_group, n_he, n_groups, n_edges)
    if n_he == n and dense == n:
        he_corner_out = None  # every corner owns a half-edge: nothing was written
    elif dense == n_he:
        he_corner_out = np.arange(n_he, dtype=np.int64)
    else:
        he_corner_out = he_corner_arr[:n_he].copy()
    return (he_corner_out,) + seams + islands


cdef object _islands(int32_t* pp, const int64_t[::1] face_start, const unsigned char[::1] face_uv):
    # islands numbered by their lowest face (each root is its component's smallest face); faces
    # without corners have none
    cdef Py_ssize_t n_faces = face_uv.shape[0], f
    face_island_arr = np.full(n_faces, -1, dtype=np.int64)
    cdef int64_t[::1] face_island = face_island_arr
    cdef int32_t r
    cdef int64_t n_islands = 0
    with nogil:
        for f in range(n_faces):
            if not face_uv[f] or face_start[f + 1] == face_start[f]:
                continue
            r = uf_find(pp, <int32_t>f)
            if r == f:
                face_island[f] = n_islands
                n_islands += 1
            else:
                face_island[f] = face_island[r]
    return int(n_islands), face_island_arr


cdef object _seams(const int32_t[:, ::1] grp, const int32_t[::1] he_group, Py_ssize_t n_he,
                   int32_t n_groups, int32_t n_edges):
    # edge state: -1 no UV group seen, -3 one, -2 two or more (a seam) not numbered yet, >= 0 its seam number
    edge_state_arr = np.full(max(n_edges, 1), -1, dtype=np.int32)
    cdef int32_t[::1] edge_state = edge_state_arr
    he_interior_arr = np.empty(n_he, dtype=bool)
    cdef unsigned char[::1] he_interior = he_interior_arr.view(np.uint8)
    cdef Py_ssize_t h, n_seam_he = 0, n_seams = 0
    cdef int32_t g, e
    with nogil:
        for g in range(n_groups):
            e = grp[g, G_EDGE]
            edge_state[e] = -3 if edge_state[e] == -1 else -2
        for h in range(n_he):
            g = he_group[h]
            he_interior[h] = grp[g, G_COUNT] >= 2
            if edge_state[grp[g, G_EDGE]] != -3:
                n_seam_he += 1
    seam_he_arr = np.empty(n_seam_he, dtype=np.int64)
    seam_of_arr = np.empty(n_seam_he, dtype=np.int64)
    seam_first_arr = np.empty(n_seam_he, dtype=np.int64)
    cdef int64_t[::1] seam_he = seam_he_arr
    cdef int64_t[::1] seam_of = seam_of_arr
    cdef int64_t[::1] seam_first = seam_first_arr
    n_seam_he = 0
    with nogil:
        for h in range(n_he):
            e = grp[he_group[h], G_EDGE]
            if edge_state[e] == -3:
                continue
            if edge_state[e] == -2:
                edge_state[e] = <int32_t>n_seams
                seam_first[n_seams] = h
                n_seams += 1
            seam_he[n_seam_he] = h
            seam_of[n_seam_he] = edge_state[e]
            n_seam_he += 1
    return he_interior_arr, seam_he_arr, seam_of_arr, seam_first_arr[:n_seams].copy()
