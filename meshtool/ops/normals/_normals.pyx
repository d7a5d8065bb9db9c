# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loops of normal estimation: fused face geometry + vertex sums, split-normal fans, dedup.

ops/normals/ (geometry.py, fans.py) holds the same definitions as whole-array numpy on
core.geometry.FaceGeometry and core.topology's wedge links; the tests compare the two (backend=
"native" vs "numpy"). The face geometry itself is core/_face_geometry.pxd's (cimported: the same
expressions as FaceGeometry), the distinct-normal table core/_hashing.pxd's RowTable3:

    vertex_normals(corner_position, face_start, positions, weight)
        -> (normals (V, 3), only_degenerate (V,) uint8, cancelled, degenerate faces): face
           geometry and the weighted sums fused in one pass over the faces, no per-face array
    corner_fans(corner_position, face_start, positions, record, degenerate, angles, groups,
                cos_crease, use_crease, weight, dedup, threads=0, corner_rows=False)
        -> (index (C,) int64, normals (n, 3), stats dict): the fan split and the fan normals;
           with dedup, normals holds each distinct normal once and index points into it; the
           face geometry (record: core/_geometry.pyx's columns) is computed here unless given;
           large meshes use two threads

Exported constants (the Python side reads them, never copies them): WEIGHT_UNIFORM, WEIGHT_AREA,
WEIGHT_ANGLE (the weight codes) and STATS (the keys of corner_fans' stats).

Threads: plain Python threads running nogil loops over disjoint outputs (each with its own
scratch on its own cache lines), always joined before anything they use is freed; the result is
the same bits whatever the number of threads.

The rules (degenerate faces, cancelled sums, the face alone in a fan, orphan corners of
degenerate faces) are those of ops/normals/__init__.py's and fans.py's module docstrings.

Bounds safety: every function checks first that positions index [0, V), that face_start rises
strictly from 0 to C and that per-face / per-corner arrays have F / C rows; every other index
comes from loop counters or tables built here.
"""

import threading as _threading_module

import numpy as np

cimport numpy as cnp
from libc.math cimport atan2, sqrt

from libc.stdint cimport int32_t, int64_t, uint8_t, uint64_t
from libc.stdlib cimport calloc, free, malloc
from libc.string cimport memmove, memset

from meshtool.core._face_geometry cimport Face, check_connectivity, face_of, triangle_corner_angle
from meshtool.core._hashing cimport RowTable3, row_hash3, row_table3_insert, row_table3_prefetch
from meshtool.core._union_find cimport uf_find, uf_union

cnp.import_array()

cdef double CANCEL_TOLERANCE = 1e-12
cdef int FAST_MAX = 1000  # corners at a vertex up to which the O(k) edge matching is tried
cdef double _no_positions[3]
cdef int32_t NEXT3[3]
cdef int32_t PREV3[3]
NEXT3[:] = [1, 2, 0]
PREV3[:] = [2, 0, 1]

cdef enum:
    UNIFORM = 0
    AREA = 1
    ANGLE = 2

# the weight codes the kernels take, for ops/normals/backends.py (it maps its names to these)
WEIGHT_UNIFORM = UNIFORM
WEIGHT_AREA = AREA
WEIGHT_ANGLE = ANGLE
# the face record (F, 4) corner_fans takes: core/_geometry.pyx's columns (asserted below)
from meshtool.core._geometry import RECORD_LENGTH, RECORD_UX, RECORD_UY, RECORD_UZ
assert (RECORD_UX, RECORD_UY, RECORD_UZ, RECORD_LENGTH) == (0, 1, 2, 3)
STATS = ("fans", "cancelled", "fallback", "sharp_edges", "boundary_edges", "nonmanifold_edges",
         "degenerate_faces")


# Scratch memory is reused between calls: fresh memory costs a page fault and the kernel's
# zeroing per page, about a third of the time of a call on a 1M-triangle mesh. A call takes its
# buffers out of the pool (so concurrent calls never share one) and gives them back at its end;
# the pool keeps at most SCRATCH_KEEP bytes.
_scratch = []
_scratch_lock = _threading_module.Lock()
SCRATCH_KEEP = 1 << 29


cdef void* _buffer(list keep, Py_ssize_t nbytes, bint zero=False) except NULL:
    """Scratch memory owned by a numpy array (from the pool, or new: numpy asks for transparent
    huge pages on large blocks) recorded in `keep`, to go back to the pool by _release(keep)."""
    cdef Py_ssize_t n = max(nbytes, 8), i, best = -1
    cdef void* data
    arr = None
    with _scratch_lock:
        for i in range(len(_scratch)):
            if _scratch[i].nbytes >= n and (best < 0 or _scratch[i].nbytes < _scratch[best].nbytes):
                best = i
        if best >= 0 and _scratch[best].nbytes <= 2 * n + (1 << 20):
            arr = _scratch.pop(best)
    if arr is None:
        arr = np.empty(n, dtype=np.uint8)
    keep.append(arr)
    data = cnp.PyArray_DATA(arr)
    if zero:
        memset(data, 0, n)
    return data


def _release(list keep):
    """Give a call's scratch arrays back to the pool (the largest first, up to SCRATCH_KEEP)."""
    with _scratch_lock:
        pool = sorted(_scratch + keep, key=lambda a: a.nbytes, reverse=True)
        _scratch.clear()
        total = 0
        for arr in pool:
            if total + arr.nbytes <= SCRATCH_KEEP:
                _scratch.append(arr)
                total += arr.nbytes
    keep.clear()


cdef const double* _positions(const double[:, ::1] positions) except NULL:
    if positions.shape[1] != 3:
        raise ValueError("positions must be (V, 3)")
    if positions.shape[0] == 0:
        return _no_positions  # never read: no corner can index an empty table (checked)
    return &positions[0, 0]


# ---------------------------------------------------------------------------------------------
# vertex normals: one pass over the faces, weighted unit normals scattered into vertex sums
# ---------------------------------------------------------------------------------------------
cdef struct VertexSum:
    double sx, sy, sz       # sum of weight x unit normal (area: the Newell vectors)
    double total            # sum of the weights
    double best_length      # |Newell vector| of the largest face so far
    int32_t count           # proper (non-degenerate) corners
    int32_t best            # that largest face (first on ties)
    int32_t used            # some face (also a degenerate one) uses the position


cdef inline void _add_face(VertexSum* acc, const int64_t* corners, Py_ssize_t k, const Face* g,
                           int weight, const double* ang, Py_ssize_t f) noexcept nogil:
    """Face f (its k corners' positions at `corners`, its geometry g) into the sums of its
    positions: its weighted unit normal, the weight, and whether it is the largest face."""
    cdef Py_ssize_t j
    cdef VertexSum* a
    cdef double w
    for j in range(k):
        a = &acc[corners[j]]
        a.used = 1
        if g.degenerate:
            continue  # contributes nothing
        if weight == UNIFORM:
            a.sx += g.ux
            a.sy += g.uy
            a.sz += g.uz
            a.total += 1.0
        elif weight == AREA:
            # area x unit normal is half the Newell vector: sum the vectors themselves
            # with |N| as the weight (a common factor 2 changes no direction)
            a.sx += g.vx
            a.sy += g.vy
            a.sz += g.vz
            a.total += g.length
        else:
            w = ang[j]
            a.sx += g.ux * w
            a.sy += g.uy * w
            a.sz += g.uz * w
            a.total += w
        a.count += 1
        if a.count == 1 or g.length > a.best_length:
            a.best_length = g.length
            a.best = <int32_t>f


cdef Py_ssize_t _vertex_sums(const double* P, const int64_t* cp, const int64_t* fs, Py_ssize_t nf,
                             bint tri, int weight, double* angle, VertexSum* acc) noexcept nogil:
    """Every face's geometry (corner angles into `angle` for polygons) added into the sums of
    its positions; the number of degenerate faces."""
    cdef Py_ssize_t f, n_degenerate = 0
    cdef double tri_angle[3]
    cdef double* ang = &tri_angle[0] if tri else angle
    cdef Face g
    for f in range(nf):
        face_of(P, cp, fs, f, tri, &g, ang if weight == ANGLE else NULL)
        n_degenerate += g.degenerate
        _add_face(acc, cp + fs[f], fs[f + 1] - fs[f], &g, weight, ang, f)
    return n_degenerate


cdef Py_ssize_t _vertex_results(const double* P, const int64_t* cp, const int64_t* fs, bint tri,
                                const VertexSum* acc, Py_ssize_t nv, double* out,
                                uint8_t* only_degenerate) noexcept nogil:
    """Each position's normal from its sums (see ops/normals/__init__.py): the normalized sum;
    one face alone: its unit normal exactly; cancelled: the largest face's; no proper face:
    FALLBACK_NORMAL (+Z) if some face uses it, else (0, 0, 0). The number cancelled."""
    cdef Py_ssize_t v, cancelled = 0
    cdef const VertexSum* a
    cdef double length
    cdef bint good
    cdef Face g
    for v in range(nv):
        a = &acc[v]
        if a.count == 0:
            out[3 * v] = 0.0
            out[3 * v + 1] = 0.0
            out[3 * v + 2] = 1.0 if a.used else 0.0
            only_degenerate[v] = a.used != 0
            continue
        length = sqrt(a.sx * a.sx + a.sy * a.sy + a.sz * a.sz)
        good = a.total > 0 and length > CANCEL_TOLERANCE * a.total
        if a.count == 1 or not good:
            cancelled += not good
            face_of(P, cp, fs, a.best, tri, &g, NULL)
            out[3 * v] = g.ux
            out[3 * v + 1] = g.uy
            out[3 * v + 2] = g.uz
        else:
            out[3 * v] = a.sx / length
            out[3 * v + 1] = a.sy / length
            out[3 * v + 2] = a.sz / length
    return cancelled


def vertex_normals(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                   const double[:, ::1] positions, int weight):
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1, nv
    cdef bint tri
    cdef const double* P = _positions(positions)
    nv = positions.shape[0]
    if weight < 0 or weight > 2:
        raise ValueError("weight must be 0 (uniform), 1 (area) or 2 (angle)")
    check_connectivity(corner_position, face_start, nv, &tri)
    if nf >= 2147483647:
        raise ValueError("more than 2**31 - 1 faces")
    out_arr = np.empty((nv, 3), dtype=np.float64)
    only_degenerate_arr = np.zeros(nv, dtype=np.uint8)
    cdef double* out = <double*>cnp.PyArray_DATA(out_arr)
    cdef uint8_t* only_degenerate = <uint8_t*>cnp.PyArray_DATA(only_degenerate_arr)
    cdef const int64_t* cp = &corner_position[0] if nc else NULL
    cdef const int64_t* fs = &face_start[0]
    cdef list keep = []
    cdef VertexSum* acc = <VertexSum*>_buffer(keep, (nv + 1) * sizeof(VertexSum), True)
    cdef double* angle = <double*>_buffer(keep, (nc + 3) * sizeof(double)) if not tri else NULL
    cdef Py_ssize_t cancelled = 0, n_degenerate = 0
    try:
        with nogil:
            n_degenerate = _vertex_sums(P, cp, fs, nf, tri, weight, angle, acc)
            cancelled = _vertex_results(P, cp, fs, tri, acc, nv, out, only_degenerate)
    finally:
        _release(keep)
    return out_arr, only_degenerate_arr, int(cancelled), int(n_degenerate)


# ---------------------------------------------------------------------------------------------
# exact row dedup of the fan normals: core/_hashing.pxd's RowTable3 (its slots from the pool)
# ---------------------------------------------------------------------------------------------
cdef int _table_init(RowTable3* t, Py_ssize_t expected, double* rows, list keep=None) except -1:
    """An empty table for about `expected` rows (its slots from the scratch pool with keep)."""
    cdef uint64_t cap = 64
    cdef int bits = 6
    while cap < <uint64_t>(2 * expected):
        cap <<= 1
        bits += 1
    if keep is not None:
        t.slot = <int64_t*>_buffer(keep, cap * sizeof(int64_t))
        t.owned = 0
    else:
        t.slot = <int64_t*>malloc(cap * sizeof(int64_t))
        t.owned = 1
    if t.slot == NULL:
        raise MemoryError()
    memset(t.slot, 0xFF, cap * sizeof(int64_t))
    t.mask = cap - 1
    t.shift = 64 - bits
    t.rows = rows
    t.n = 0
    return 0


# ---------------------------------------------------------------------------------------------
# split normals: the corners around each vertex split into fans at sharp edges
# ---------------------------------------------------------------------------------------------
cdef inline void _sort_slots(int64_t* key, int32_t* val, Py_ssize_t n) noexcept nogil:
    """Sort (key, val) pairs by key: insertion sort when short, heap sort otherwise."""
    cdef Py_ssize_t i, j, root, child, end
    cdef int64_t k
    cdef int32_t v
    if n <= 24:
        for i in range(1, n):
            k = key[i]
            v = val[i]
            j = i - 1
            while j >= 0 and key[j] > k:
                key[j + 1] = key[j]
                val[j + 1] = val[j]
                j -= 1
            key[j + 1] = k
            val[j + 1] = v
        return
    # heap sort: O(n log n) even for a vertex shared by a million faces
    i = n // 2
    while i > 0:
        i -= 1
        root = i
        while True:
            child = 2 * root + 1
            if child >= n:
                break
            if child + 1 < n and key[child + 1] > key[child]:
                child += 1
            if key[root] >= key[child]:
                break
            key[root], key[child] = key[child], key[root]
            val[root], val[child] = val[child], val[root]
            root = child
    end = n - 1
    while end > 0:
        key[0], key[end] = key[end], key[0]
        val[0], val[end] = val[end], val[0]
        root = 0
        while True:
            child = 2 * root + 1
            if child >= end:
                break
            if child + 1 < end and key[child + 1] > key[child]:
                child += 1
            if key[root] >= key[child]:
                break
            key[root], key[child] = key[child], key[root]
            val[root], val[child] = val[child], val[root]
            root = child
        end -= 1


cdef struct Seen:
    # what the corners at the current vertex v say about the edge (v, w), stored at w
    int32_t stamp           # v + 1 when the fields are about v, else stale
    int32_t count           # bits 0-9: corners whose next position is w, 10-19: those whose
                            # prev is w, 20-29: the (last) corner coming in from w (k <= 1000)


cdef struct Work:
    # per-vertex scratch, kmax entries each (fan: 4 per fan)
    int32_t* corner         # the corners at the vertex, in corner order
    int32_t* face
    int32_t* nxt            # position after / before the corner in its face
    int32_t* prv
    int32_t* parent         # union-find over the corners
    int32_t* mixd           # edges between a degenerate corner (mixd) and a proper one (mixp)
    int32_t* mixp           # at this vertex: the degenerate side adopts a fan through them
    Py_ssize_t nmix
    int32_t* rootlab
    int32_t* adopt
    int32_t* label          # fan of each corner (local: 0, 1, ... at this vertex)
    int32_t* succ           # fast path: the corner across the outgoing edge (-1: none, sharp)
    int32_t* pred           # and across the incoming edge
    uint8_t* proper
    uint8_t* proper_root
    int64_t* key            # 2 kmax: edge slots sorted by their other end (general path)
    int32_t* val
    double* fan             # sum x, y, z, total weight -> the fan's normal
    double* best_length
    double* wgt             # each corner's weight (1, |N| or its angle)
    int32_t* count
    int32_t* best
    uint8_t* orphan
    void* block             # the allocation all of the above live in


cdef inline void* _carve(char** at, Py_ssize_t nbytes) noexcept nogil:
    cdef void* p = at[0]
    at[0] += (nbytes + 63) & ~63
    return p


cdef int _work_alloc(Work* w, Py_ssize_t kmax) except -1:
    """All of a Work's arrays in one block, each on its own cache lines: two threads' scratch
    never shares a line (false sharing would bounce it between the cores on every write)."""
    cdef Py_ssize_t n4 = ((kmax * 4 + 63) & ~63), n8 = ((kmax * 8 + 63) & ~63)
    cdef Py_ssize_t n1 = ((kmax + 63) & ~63)
    cdef Py_ssize_t total = 14 * n4 + 3 * n1 + 11 * n8 + 64
    cdef char* at
    w.block = malloc(total + 64)
    if w.block == NULL:
        raise MemoryError()
    at = <char*>((<size_t>w.block + 63) & ~(<size_t>63))
    w.corner = <int32_t*>_carve(&at, kmax * 4)
    w.face = <int32_t*>_carve(&at, kmax * 4)
    w.nxt = <int32_t*>_carve(&at, kmax * 4)
    w.prv = <int32_t*>_carve(&at, kmax * 4)
    w.parent = <int32_t*>_carve(&at, kmax * 4)
    w.mixd = <int32_t*>_carve(&at, kmax * 4)
    w.mixp = <int32_t*>_carve(&at, kmax * 4)
    w.rootlab = <int32_t*>_carve(&at, kmax * 4)
    w.adopt = <int32_t*>_carve(&at, kmax * 4)
    w.label = <int32_t*>_carve(&at, kmax * 4)
    w.succ = <int32_t*>_carve(&at, kmax * 4)
    w.pred = <int32_t*>_carve(&at, kmax * 4)
    w.count = <int32_t*>_carve(&at, kmax * 4)
    w.best = <int32_t*>_carve(&at, kmax * 4)
    w.proper = <uint8_t*>_carve(&at, kmax)
    w.proper_root = <uint8_t*>_carve(&at, kmax)
    w.orphan = <uint8_t*>_carve(&at, kmax)
    w.key = <int64_t*>_carve(&at, 2 * kmax * 8)
    w.val = <int32_t*>_carve(&at, 2 * kmax * 4)
    w.fan = <double*>_carve(&at, 4 * kmax * 8)
    w.best_length = <double*>_carve(&at, kmax * 8)
    w.wgt = <double*>_carve(&at, kmax * 8)
    return 0


cdef void _work_free(Work* w) noexcept:
    free(w.block)
    w.block = NULL


cdef inline bint _sharp(int64_t f1, int64_t f2, const double* rec, const int32_t* groups,
                        bint has_groups, bint use_crease, double cos_crease) noexcept nogil:
    """Whether the manifold edge between (proper or not) faces f1 and f2 is sharp; the crease
    test is the caller's to skip for degenerate faces (their normal is 0: never sharp by angle)."""
    cdef const double* a
    cdef const double* b
    if f1 == f2:
        return 1  # a face meeting itself along an edge folds back
    if has_groups and (groups[f1] != groups[f2] or groups[f1] == 0):
        return 1
    if use_crease:
        a = rec + 4 * f1
        b = rec + 4 * f2
        return (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) < cos_crease
    return 0


cdef inline bint _edge(Work* w, int32_t i1, int32_t i2, const double* rec, const int32_t* groups,
                       bint has_groups, bint use_crease, double cos_crease) noexcept nogil:
    """The manifold edge between corners i1 and i2 of this vertex: sharp (True), or linked."""
    cdef bint d1 = not w.proper[i1], d2 = not w.proper[i2]
    if _sharp(w.face[i1], w.face[i2], rec, groups, has_groups, use_crease and not d1 and not d2,
              cos_crease):
        return 1
    if d1 == d2:
        uf_union(w.parent, i1, i2)
    else:
        # a degenerate corner adopts a fan it touches (the lowest-numbered) instead of joining it:
        # recorded here, decided once the fans are known (the fan of the lowest corner touched
        # need not be the lowest fan). At most one record per edge side: fewer than k in all.
        w.mixd[w.nmix] = i1 if d1 else i2
        w.mixp[w.nmix] = i2 if d1 else i1
        w.nmix += 1
    return 0


cdef inline void _accumulate(Work* w, Py_ssize_t i, int32_t L, const double* rec, int weight,
                             const double* ang) noexcept nogil:
    """Add proper corner i of this vertex to fan L: weight x unit normal, weight, count, best."""
    cdef int32_t f = w.face[i]
    cdef const double* q = rec + 4 * f
    cdef double* fan = w.fan + 4 * L
    cdef double wgt = w.wgt[i]
    cdef bint better
    fan[0] += wgt * q[0]
    fan[1] += wgt * q[1]
    fan[2] += wgt * q[2]
    fan[3] += wgt
    # the largest face, the first on ties (branch-free: the comparison is unpredictable)
    better = w.count[L] == 0 or q[3] > w.best_length[L]
    w.best_length[L] = q[3] if better else w.best_length[L]
    w.best[L] = f if better else w.best[L]
    w.count[L] += 1


cdef inline void _new_fan(Work* w, int32_t L, bint orphan) noexcept nogil:
    cdef double* fan = w.fan + 4 * L
    fan[0] = fan[1] = fan[2] = fan[3] = 0.0
    w.count[L] = 0
    w.best[L] = -1
    w.best_length[L] = 0.0
    w.orphan[L] = orphan


cdef struct FanCounts:
    # what a vertex range's pass counts (edges once each, at their smaller end)
    int64_t sharp, boundary, nonmanifold, cancelled, fallback


cdef struct Fans:
    # what the vertex pass reads (shared, read-only) ...
    const double* P
    const int64_t* cp
    const int64_t* fs
    const int32_t* corner_face     # polygons only (tri: c // 3)
    const int32_t* slot            # corners sorted by position
    const int32_t* vend            # end of each position's run in slot
    const int32_t* where           # each corner's place among its position's (faces repeating one)
    const double* rec
    const uint8_t* deg
    const double* ang
    const int32_t* grp
    bint tri, has_groups, use_crease
    double cos_crease
    int weight
    # ... and where it writes (disjoint between vertex ranges)
    int64_t* idx                   # each corner's fan row
    double* rows                   # or (corner_rows) each corner's normal, not idx and out
    double* out                    # fan rows; a range starting at position v0 writes from row
                                   # vend[v0 - 1] on (it has at most one fan per corner)


cdef struct Range:
    # one vertex range [v0, v1) of the pass: its own scratch and counts
    Py_ssize_t v0, v1
    Seen* seen
    Work w
    int64_t row0, n_out, gap
    FanCounts n


cdef inline bint _gather(const Fans* F, Work* w, Py_ssize_t v, Py_ssize_t base,
                         Py_ssize_t k) noexcept nogil:
    """The k corners at v (slot[base:base + k]) into w: their face, the positions after and
    before them, whether the face is proper, their weight; labels and links reset. True when
    some corner's face is degenerate."""
    cdef const int64_t* cp = F.cp
    cdef const int64_t* fs = F.fs
    cdef const double* rec = F.rec
    cdef const double* ang = F.ang
    cdef int weight = F.weight
    cdef Py_ssize_t i, j, c, f, first, last
    cdef bint any_degenerate = 0
    for i in range(k):
        c = F.slot[base + i]
        w.corner[i] = <int32_t>c
        if F.tri:
            f = c // 3
            first = 3 * f
            j = c - first
            w.nxt[i] = <int32_t>cp[first + NEXT3[j]]
            w.prv[i] = <int32_t>cp[first + PREV3[j]]
        else:
            f = F.corner_face[c]
            first = fs[f]
            last = fs[f + 1] - 1
            w.nxt[i] = <int32_t>cp[c + 1 if c < last else first]
            w.prv[i] = <int32_t>cp[c - 1 if c > first else last]
        w.face[i] = <int32_t>f
        w.proper[i] = F.deg[f] == 0
        any_degenerate |= F.deg[f] != 0
        if weight == UNIFORM:
            w.wgt[i] = 1.0
        elif weight == AREA:
            w.wgt[i] = rec[4 * f + 3]
        elif ang != NULL:
            w.wgt[i] = ang[c]
        elif w.proper[i]:
            # a triangle's interior angle here, by triangle_geometry's expressions (equal
            # bits); polygons have theirs from the face pass (ang)
            w.wgt[i] = triangle_corner_angle(F.P, v, w.nxt[i], w.prv[i], rec[4 * f + 3])
        w.label[i] = -1
        w.succ[i] = -1
        w.pred[i] = -1
    return any_degenerate


cdef inline bint _link_fast(const Fans* F, Work* w, Seen* seen, Py_ssize_t v, Py_ssize_t k,
                            FanCounts* n) noexcept nogil:
    """The fast path (no degenerate corner at v, every edge manifold and consistently oriented):
    each edge (v, x) is seen through a table stamped with v, and the corners across non-sharp
    edges are linked (w.succ, w.pred) into paths or cycles, the fans. False (nothing counted)
    when v is not that case."""
    cdef Py_ssize_t i, j
    cdef int64_t ww, u, lsharp = 0, lbound = 0
    cdef int32_t mask, cnt, stamp = <int32_t>(v + 1)  # the table starts zeroed: no entry is
    cdef Seen* s                                      # about any vertex
    for i in range(k):
        ww = w.nxt[i]
        u = w.prv[i]
        if ww == v or u == v:
            return 0
        # branch-free: whether an entry is fresh is a coin toss to the predictor
        s = &seen[ww]
        mask = -<int32_t>(s.stamp == stamp)
        s.count = (s.count & mask) + 1
        s.stamp = stamp
        s = &seen[u]
        mask = -<int32_t>(s.stamp == stamp) & 0xFFFFF
        s.count = (((s.count & mask) + 1024) & 0xFFFFF) | (<int32_t>i << 20)
        s.stamp = stamp
    for i in range(k):
        ww = w.nxt[i]
        cnt = seen[ww].count & 0xFFFFF
        if cnt == 1025:    # one side out to ww, one in from it: manifold
            j = seen[ww].count >> 20
            if _sharp(w.face[i], w.face[j], F.rec, F.grp, F.has_groups, F.use_crease,
                      F.cos_crease):
                lsharp += ww > v
            else:
                w.succ[i] = <int32_t>j
                w.pred[j] = <int32_t>i
        elif cnt == 1:     # only this side: a boundary edge
            lbound += ww > v
        else:              # non-manifold or inconsistently oriented
            return 0
        u = w.prv[i]
        cnt = seen[u].count & 0xFFFFF
        if cnt == 1024:
            lbound += u > v
        elif cnt != 1025:
            return 0
    n.sharp += lsharp
    n.boundary += lbound
    return 1


cdef inline int32_t _label_walks(Work* w, Py_ssize_t k) noexcept nogil:
    """Fast path: each fan labelled by walking its links both ways from its first corner (fans
    numbered by their first corner, as _label_roots numbers them); the number of fans."""
    cdef Py_ssize_t i, j
    cdef int32_t nl = 0
    for i in range(k):
        if w.label[i] >= 0:
            continue
        _new_fan(w, nl, 0)
        j = i
        while j >= 0 and w.label[j] < 0:
            w.label[j] = nl
            j = w.succ[j]
        j = w.pred[i]
        while j >= 0 and w.label[j] < 0:
            w.label[j] = nl
            j = w.pred[j]
        nl += 1
    return nl


cdef inline void _link_general(const Fans* F, Work* w, Py_ssize_t v, Py_ssize_t k,
                               FanCounts* n) noexcept nogil:
    """General path: the edge slots sorted by their other end; each manifold edge that is not
    sharp joins its two corners in the union-find (w.parent), or is recorded for adoption."""
    cdef Py_ssize_t i, j, r, ns = 0, c, f
    cdef int64_t ww, u
    cdef bint counted
    for i in range(k):
        w.parent[i] = <int32_t>i
    for i in range(k):
        ww = w.nxt[i]
        u = w.prv[i]
        if ww != v:
            w.key[ns] = ww
            w.val[ns] = <int32_t>(2 * i)
            ns += 1
        if u != v:
            w.key[ns] = u
            w.val[ns] = <int32_t>(2 * i + 1)
            ns += 1
        if ww == v:
            # the face repeats v: its two corners here are one wedge
            c = w.corner[i]
            f = w.face[i]
            c = c + 1 if c + 1 < F.fs[f + 1] else F.fs[f]
            uf_union(w.parent, <int32_t>i, F.where[c])
    _sort_slots(w.key, w.val, ns)
    w.nmix = 0
    j = 0
    while j < ns:
        r = j + 1
        while r < ns and w.key[r] == w.key[j]:
            r += 1
        counted = w.key[j] > v  # each edge is met at both ends: count it once
        if r - j == 1:
            n.boundary += counted
        elif r - j > 2:
            n.nonmanifold += counted
        elif _edge(w, w.val[j] >> 1, w.val[j + 1] >> 1, F.rec, F.grp, F.has_groups,
                   F.use_crease, F.cos_crease):
            n.sharp += counted
        j = r


cdef inline int32_t _label_roots(Work* w, Py_ssize_t k) noexcept nogil:
    """General path: one fan per union-find component, proper ones numbered first (in corner
    order), then degenerate ones, which adopt the lowest proper fan they touch (w.mixd, w.mixp)
    or else become orphan fans; the number of fans."""
    cdef Py_ssize_t i, j
    cdef int32_t root, L, nl = 0
    for i in range(k):
        w.rootlab[i] = -1
        w.adopt[i] = -1
        w.proper_root[i] = 0
    for i in range(k):
        if w.proper[i]:
            w.proper_root[uf_find(w.parent, <int32_t>i)] = 1
    for i in range(k):
        root = uf_find(w.parent, <int32_t>i)
        if w.proper_root[root] and w.rootlab[root] < 0:
            w.rootlab[root] = nl
            _new_fan(w, nl, 0)
            nl += 1
    for j in range(w.nmix):
        root = uf_find(w.parent, w.mixd[j])
        if not w.proper_root[root]:
            L = w.rootlab[uf_find(w.parent, w.mixp[j])]
            if w.adopt[root] < 0 or L < w.adopt[root]:
                w.adopt[root] = L
    for i in range(k):
        root = uf_find(w.parent, <int32_t>i)
        if w.proper_root[root]:
            L = w.rootlab[root]
        elif w.adopt[root] >= 0:
            L = w.adopt[root]
        else:
            if w.rootlab[root] < 0:
                w.rootlab[root] = nl
                _new_fan(w, nl, 1)
                nl += 1
            L = w.rootlab[root]
        w.label[i] = L
    return nl


cdef inline bint _vertex_normal(Work* w, Py_ssize_t k, const double* rec,
                                double* out) noexcept nogil:
    """The normal of the vertex as a whole (for its orphan fans, degenerate corners touching no
    proper fan) into out[0:3]: the weighted sum of its proper corners, the largest face's when
    it cancels or there is one; +Z (FALLBACK_NORMAL, True returned) when there is none."""
    cdef Py_ssize_t i
    cdef int32_t cnt = 0, i1 = -1
    cdef double vx = 0.0, vy = 0.0, vz = 0.0, wgt = 0.0, length
    cdef const double* q
    for i in range(k):
        if not w.proper[i]:
            continue
        q = rec + 4 * w.face[i]
        length = w.wgt[i]
        vx += length * q[0]
        vy += length * q[1]
        vz += length * q[2]
        wgt += length
        cnt += 1
        if cnt == 1 or q[3] > (rec + 4 * w.face[i1])[3]:
            i1 = <int32_t>i
    if cnt == 0:  # only degenerate faces: FALLBACK_NORMAL (+Z)
        out[0], out[1], out[2] = 0.0, 0.0, 1.0
        return 1
    length = sqrt(vx * vx + vy * vy + vz * vz)
    if cnt == 1 or not (wgt > 0 and length > CANCEL_TOLERANCE * wgt):
        q = rec + 4 * w.face[i1]
        out[0], out[1], out[2] = q[0], q[1], q[2]
    else:
        out[0], out[1], out[2] = vx / length, vy / length, vz / length
    return 0


cdef inline void _fan_normals(const Fans* F, Work* w, Py_ssize_t k, int32_t nl, int64_t n_out,
                              FanCounts* n) noexcept nogil:
    """One normal per fan (its weighted sum normalized; a face alone: its unit normal exactly;
    cancelled: the largest face's; orphan: the vertex's) into w.fan, and (unless corner_rows)
    into output rows n_out, n_out + 1, ..."""
    cdef int32_t L
    cdef bint have_vertex = 0, cancelled
    cdef double length
    cdef double vertex[3]
    cdef const double* q
    cdef double* fan
    cdef double* o
    vertex[0] = vertex[1] = 0.0  # set by _vertex_normal before any use (the compiler cannot tell)
    vertex[2] = 1.0
    for L in range(nl):
        fan = w.fan + 4 * L
        if w.orphan[L]:
            if not have_vertex:
                have_vertex = 1
                n.fallback += _vertex_normal(w, k, F.rec, vertex)
            fan[0], fan[1], fan[2] = vertex[0], vertex[1], vertex[2]
        else:
            length = sqrt(fan[0] * fan[0] + fan[1] * fan[1] + fan[2] * fan[2])
            cancelled = not (fan[3] > 0 and length > CANCEL_TOLERANCE * fan[3])
            if w.count[L] == 1 or cancelled:
                n.cancelled += cancelled
                q = F.rec + 4 * w.best[L]
                fan[0], fan[1], fan[2] = q[0], q[1], q[2]
            else:
                fan[0] /= length
                fan[1] /= length
                fan[2] /= length
        if F.rows == NULL:
            o = F.out + 3 * (n_out + L)
            o[0], o[1], o[2] = fan[0], fan[1], fan[2]


cdef inline void _store_corners(const Fans* F, Work* w, Py_ssize_t k, int64_t n_out) noexcept nogil:
    """Each corner at the vertex gets its fan: its row (idx) or, corner_rows, its normal."""
    cdef Py_ssize_t i
    cdef double* fan
    cdef double* o
    if F.rows == NULL:
        for i in range(k):
            F.idx[w.corner[i]] = n_out + w.label[i]
    else:
        for i in range(k):
            fan = w.fan + 4 * w.label[i]
            o = F.rows + 3 * w.corner[i]
            o[0], o[1], o[2] = fan[0], fan[1], fan[2]


cdef void _fan_range(const Fans* F, Range* R) noexcept nogil:
    """The fans of the corners at positions [R.v0, R.v1), their normals into rows R.row0, ...
    Vertex by vertex: the corners (_gather), their links across the edges (the fast path, else
    the general one), the fans labelled, their weighted sums in corner order, one normal each."""
    # everything the loop touches is local: the Range structs of two threads share cache
    # lines, and a counter written there on every vertex would bounce them between the cores
    cdef Work work = R.w
    cdef Work* w = &work
    cdef Seen* seen = R.seen
    cdef FanCounts n
    cdef Py_ssize_t v, i, k, base
    cdef int64_t n_out = R.row0
    cdef int32_t nl
    cdef bint fast
    memset(&n, 0, sizeof(FanCounts))
    base = F.vend[R.v0 - 1] if R.v0 > 0 else 0
    for v in range(R.v0, R.v1):
        k = F.vend[v] - base
        if k == 0:
            continue
        fast = not _gather(F, w, v, base, k) and k <= FAST_MAX
        base += k
        if fast and _link_fast(F, w, seen, v, k, &n):
            nl = _label_walks(w, k)
        else:
            _link_general(F, w, v, k, &n)
            nl = _label_roots(w, k)
        # weighted sums per fan over its proper corners, in corner order
        for i in range(k):
            if w.proper[i]:
                _accumulate(w, i, w.label[i], F.rec, F.weight, F.ang)
        _fan_normals(F, w, k, nl, n_out, &n)
        _store_corners(F, w, k, n_out)
        n_out += nl
    R.n_out = n_out - R.row0
    R.n = n


cdef struct GeometryJob:
    # the face geometry of faces [f0, f1): unit normal, |N| into rec, degeneracy, corner angles
    const double* P
    const int64_t* cp
    const int64_t* fs
    bint tri
    int weight
    double* rec
    uint8_t* deg
    double* ang
    Py_ssize_t f0, f1, nv
    int64_t n_degenerate
    bint failed             # a corner's position outside [0, V)
    char pad[64]            # two jobs side by side: the counts never share a cache line


cdef void _geometry_range(GeometryJob* J) noexcept nogil:
    cdef Py_ssize_t f, c
    cdef Face g
    cdef double* o
    cdef int64_t n = 0, p
    for f in range(J.f0, J.f1):
        for c in range(J.fs[f], J.fs[f + 1]):  # face_start is checked; the positions not yet
            p = J.cp[c]
            if p < 0 or p >= J.nv:
                J.failed = 1
                return
        face_of(J.P, J.cp, J.fs, f, J.tri, &g, J.ang + J.fs[f] if J.weight == ANGLE else NULL)
        o = J.rec + 4 * f
        o[0], o[1], o[2], o[3] = g.ux, g.uy, g.uz, g.length
        J.deg[f] = g.degenerate
        n += g.degenerate
    J.n_degenerate = n


cdef class _GeometryTask:
    cdef GeometryJob* job

    def __call__(self):
        with nogil:
            _geometry_range(self.job)


cdef class _RangeTask:
    """Runs _fan_range on one range without the GIL (the body of a worker thread)."""
    cdef const Fans* fans
    cdef Range* range

    def __call__(self):
        with nogil:
            _fan_range(self.fans, self.range)


cdef bint _dedup_rows(RowTable3* table, double* out, int32_t* fan_row, Py_ssize_t r0,
                      Py_ssize_t r1) noexcept nogil:
    """Fan rows [r0, r1) into the table (each distinct normal once, in order of first
    appearance; the table is compacted in place: row m of it comes from fan row >= m), their
    table rows into fan_row; True when out of memory. A pass of its own, not one insert per
    vertex: independent lookups let the table's cache misses overlap (prefetched 8 rows ahead)."""
    cdef Py_ssize_t f
    cdef const double* q
    cdef double x, y, z
    for f in range(r0, r1):
        if f + 8 < r1:
            q = out + 3 * (f + 8)
            row_table3_prefetch(table, row_hash3(q[0], q[1], q[2]))
        q = out + 3 * f
        x, y, z = q[0], q[1], q[2]
        fan_row[f] = <int32_t>row_table3_insert(table, x, y, z, row_hash3(x, y, z))
        if fan_row[f] < 0:
            return 1
    return 0


cdef struct RemapJob:
    int64_t* idx
    const int32_t* first
    Py_ssize_t c0, c1
    char pad[64]


cdef void _remap(RemapJob* J) noexcept nogil:
    cdef Py_ssize_t c
    for c in range(J.c0, J.c1):
        J.idx[c] = J.first[J.idx[c]]


cdef class _RemapTask:
    cdef RemapJob* job

    def __call__(self):
        with nogil:
            _remap(self.job)


cdef int _run_pair(object worker_task, bint use_worker, void (*fn)(void*) noexcept nogil,
                   void* main_arg) except -1:
    """Run worker_task in a thread (when use_worker) while fn(main_arg) runs here; join."""
    worker = None
    try:
        if use_worker:
            worker = _threading().Thread(target=worker_task, daemon=True)
            worker.start()
        with nogil:
            fn(main_arg)
    finally:
        _join([worker])
    return 0


cdef void _remap_void(void* J) noexcept nogil:
    _remap(<RemapJob*>J)


def _worker_count(Py_ssize_t nc, int threads):
    if threads > 0:
        return min(threads, 2)
    from meshtool.core.native import thread_count
    n = thread_count()
    # a thread costs ~0.1 ms to start: worth it from ~100k corners on
    return max(1, min(2, n)) if nc >= 300000 else 1


cdef bint _check_face_start(const int64_t* fs, Py_ssize_t nf, Py_ssize_t nc,
                            bint* tri) noexcept nogil:
    """True unless face_start rises strictly from 0 to C (so every corner index below is in
    range); tri cleared when some face is not a triangle."""
    cdef Py_ssize_t f
    if fs[0] != 0 or fs[nf] != nc:
        return 1
    for f in range(nf):
        if fs[f + 1] <= fs[f] or fs[f + 1] > nc:
            return 1
        if fs[f + 1] - fs[f] != 3:
            tri[0] = 0
    return 0


cdef struct FirstPass:
    # this thread's share of the first pass (a worker computes the first faces' geometry)
    const Fans* F
    GeometryJob* job        # the geometry of the other faces, done here after the sort
    int32_t* vend           # out: the end of each position's run in slot
    int32_t* slot           # out: the corners sorted by position
    int32_t* corner_face    # out (polygons): each corner's face
    Py_ssize_t nc, nf, nv
    bint given              # the face geometry was given: count its degenerate faces
    bint bad                # out: a corner's position outside [0, V)
    Py_ssize_t kmax         # out: the most corners at one position
    int64_t repeats         # out: face sides joining a position to itself
    int64_t n_degenerate    # out (given)


cdef inline bint _count_triangles(FirstPass* p) noexcept nogil:
    """Corners per position into vend, and the sides repeating a position, for a triangle mesh;
    True when a position is out of range."""
    cdef const int64_t* cp = p.F.cp
    cdef Py_ssize_t f
    cdef int64_t a, b, c
    for f in range(p.nf):
        a = cp[3 * f]
        b = cp[3 * f + 1]
        c = cp[3 * f + 2]
        if a < 0 or a >= p.nv or b < 0 or b >= p.nv or c < 0 or c >= p.nv:
            return 1
        p.vend[a] += 1
        p.vend[b] += 1
        p.vend[c] += 1
        p.repeats += (a == b) + (b == c) + (c == a)
    return 0


cdef inline bint _count_polygons(FirstPass* p) noexcept nogil:
    """_count_triangles for polygons, also recording each corner's face in corner_face."""
    cdef const int64_t* cp = p.F.cp
    cdef const int64_t* fs = p.F.fs
    cdef Py_ssize_t f, c, first, last
    cdef int64_t a
    for f in range(p.nf):
        first = fs[f]
        last = fs[f + 1] - 1
        for c in range(first, last + 1):
            a = cp[c]
            if a < 0 or a >= p.nv:
                return 1
            p.vend[a] += 1
            p.corner_face[c] = <int32_t>f
            p.repeats += a == cp[c + 1 if c < last else first]
    return 0


cdef inline Py_ssize_t _sort_by_position(const int64_t* cp, Py_ssize_t nc, Py_ssize_t nv,
                                         int32_t* vend, int32_t* slot) noexcept nogil:
    """The corners sorted by position into slot (a stable counting sort over the counts in
    vend): vend[v] becomes the start of v, and after the fill its end (the start of v + 1).
    Returns the most corners at one position."""
    cdef Py_ssize_t v, c, k, kmax = 0, base = 0
    for v in range(nv):
        k = vend[v]
        if k > kmax:
            kmax = k
        vend[v] = <int32_t>base
        base += k
    for c in range(nc):
        v = cp[c]
        slot[vend[v]] = <int32_t>c
        vend[v] += 1
    return kmax


cdef void _first_pass(void* arg) noexcept nogil:
    """Checks, corners per position, faces repeating a position, the sort by position, then
    the rest of the faces' geometry: one pass."""
    cdef FirstPass* p = <FirstPass*>arg
    cdef Py_ssize_t f
    p.bad = _count_triangles(p) if p.F.tri else _count_polygons(p)
    if p.bad:
        return
    if p.given:
        for f in range(p.nf):
            p.n_degenerate += p.F.deg[f] != 0
    p.kmax = _sort_by_position(p.F.cp, p.nc, p.nv, p.vend, p.slot)
    _geometry_range(p.job)


cdef void _corner_places(const int32_t* slot, const int32_t* vend, Py_ssize_t nv,
                         int32_t* where) noexcept nogil:
    """Each corner's place among the corners at its position (for faces repeating one)."""
    cdef Py_ssize_t v, i, base
    for v in range(nv):
        base = vend[v - 1] if v > 0 else 0
        for i in range(vend[v] - base):
            where[slot[base + i]] = <int32_t>i


cdef int _split_ranges(Range* ranges, Py_ssize_t n_ranges, const int32_t* vend, Py_ssize_t nv,
                       Py_ssize_t nc, Py_ssize_t kmax, bint dedup, list keep) except -1:
    """The vertex pass in ranges of about equal corner counts (one per thread), each with its
    scratch for vertices of up to kmax corners."""
    cdef Py_ssize_t t
    for t in range(n_ranges):
        ranges[t].v0 = ranges[t - 1].v1 if t else 0
        if t == n_ranges - 1:
            ranges[t].v1 = nv
        else:
            # the first position past t+1 / n of the corners (this thread's range is a little
            # smaller when it goes on to dedup its rows while the worker still runs)
            ranges[t].v1 = ranges[t].v0
            while ranges[t].v1 < nv and vend[ranges[t].v1] < <Py_ssize_t>(
                    nc * (0.46 if dedup else 0.5)):
                ranges[t].v1 += 1
        ranges[t].row0 = vend[ranges[t].v0 - 1] if ranges[t].v0 > 0 else 0
        ranges[t].seen = <Seen*>_buffer(keep, (nv + 1) * sizeof(Seen), True)
        _work_alloc(&ranges[t].w, kmax)
    return 0


cdef struct MainRange:
    # this thread's share of the vertex pass: the first range, then (dedup) its rows
    const Fans* F
    Range* R
    RowTable3* table        # NULL: no dedup
    int32_t* fan_row
    bint failed             # out: out of memory in the table


cdef void _main_range(void* arg) noexcept nogil:
    cdef MainRange* m = <MainRange*>arg
    _fan_range(m.F, m.R)
    if m.table != NULL:
        m.failed = _dedup_rows(m.table, m.F.out, m.fan_row, m.R.row0, m.R.row0 + m.R.n_out)


cdef int _remap_rows(int64_t* idx, const int32_t* fan_row, Py_ssize_t nc,
                     bint two_threads) except -1:
    """Each corner's fan row renumbered to its table row (the corners split in two halves, in
    two threads when there are two)."""
    cdef RemapJob jobs[2]
    cdef Py_ssize_t t
    for t in range(2):
        jobs[t].idx, jobs[t].first = idx, fan_row
    jobs[0].c0, jobs[0].c1 = 0, nc // 2
    jobs[1].c0, jobs[1].c1 = nc // 2, nc
    rtask = _RemapTask()
    rtask.job = &jobs[1]
    if two_threads:
        _run_pair(rtask, True, _remap_void, &jobs[0])
    else:
        with nogil:
            _remap(&jobs[0])
            _remap(&jobs[1])
    return 0


cdef int _check_shapes(Py_ssize_t nc, Py_ssize_t nf, Py_ssize_t nv, const double[:, ::1] record,
                       const uint8_t[::1] degenerate, const double[::1] angles,
                       const int32_t[::1] groups, int weight, bint given) except -1:
    """corner_fans' argument checks (ValueError)."""
    if weight < 0 or weight > 2:
        raise ValueError("corner_fans: weight must be 0 (uniform), 1 (area) or 2 (angle)")
    if nf < 0 or record.shape[1] != 4 or groups.shape[0] not in (0, nf) or (given and (
            record.shape[0] != nf or degenerate.shape[0] != nf
            or angles.shape[0] != (nc if weight == ANGLE else 0))):
        raise ValueError("corner_fans: per-face arrays need F rows (record F x 4), angles C (or none)")
    if nc >= 2147483647 or nv >= 2147483647 or nf >= 2147483647:
        raise ValueError("corner_fans: more than 2**31 - 1 corners, faces or positions")
    return 0


cdef int64_t _total(const Range* ranges, Py_ssize_t n_ranges, FanCounts* n) noexcept:
    """The ranges' counts added into n; their number of fans."""
    cdef Py_ssize_t t
    cdef int64_t n_fans = 0
    for t in range(n_ranges):
        n_fans += ranges[t].n_out
        n.sharp += ranges[t].n.sharp
        n.boundary += ranges[t].n.boundary
        n.nonmanifold += ranges[t].n.nonmanifold
        n.cancelled += ranges[t].n.cancelled
        n.fallback += ranges[t].n.fallback
    return n_fans


cdef Py_ssize_t _dedup_rest(MainRange* main, const Range* ranges, Py_ssize_t n_ranges,
                            int64_t n_fans, int64_t* idx, Py_ssize_t nc) except -1:
    """The other ranges' rows into the table (the first range's are in: _main_range), the
    corners renumbered to its rows; the number of distinct normals."""
    cdef Py_ssize_t t
    with nogil:
        for t in range(1, n_ranges):
            main.failed = main.failed or _dedup_rows(
                main.table, main.F.out, main.fan_row, ranges[t].row0,
                ranges[t].row0 + ranges[t].n_out)
    if main.failed:
        raise MemoryError()
    if n_fans and (main.table.n < n_fans or n_ranges > 1):
        _remap_rows(idx, main.fan_row, nc, n_ranges > 1)
    return main.table.n


cdef Py_ssize_t _close_gaps(double* out, int64_t* idx, Range* ranges, Py_ssize_t n_ranges,
                            Py_ssize_t nc) noexcept nogil:
    """The ranges' fan rows moved together (range t moves down by its gap, and so do the
    corners' rows into it); the number of rows."""
    cdef Py_ssize_t t, c, n_out = ranges[0].n_out, gap = 0
    for t in range(1, n_ranges):
        ranges[t].gap = ranges[t].row0 - n_out
        gap += ranges[t].gap
        memmove(out + 3 * n_out, out + 3 * ranges[t].row0, 3 * ranges[t].n_out * sizeof(double))
        n_out += ranges[t].n_out
    if gap:
        for c in range(nc):
            for t in range(n_ranges - 1, 0, -1):
                if idx[c] >= ranges[t].row0:
                    idx[c] -= ranges[t].gap
                    break
    return n_out


cdef int _own_geometry(Fans* F, GeometryJob* jobs, Py_ssize_t nc, Py_ssize_t nf, Py_ssize_t nv,
                       int weight, bint bad, Py_ssize_t n_ranges, list keep) except -1:
    """Scratch for the face geometry computed here, and the two jobs that compute it: a worker
    takes the first faces while this thread counts and sorts the corners, then takes the rest
    (the split evens out the two)."""
    cdef double* own_ang = NULL
    if not F.tri and weight == ANGLE:
        # a polygon's corner is reflex when it turns against the face's Newell vector, which
        # the record does not hold (its rounded unit normal can flip the sign of a turn that is
        # exactly 0): the face pass stores polygon_geometry's angles. A triangle's are computed
        # in the vertex pass where they are needed.
        own_ang = <double*>_buffer(keep, nc * sizeof(double))
    F.rec = <double*>_buffer(keep, 4 * nf * sizeof(double))
    F.deg = <uint8_t*>_buffer(keep, nf * sizeof(uint8_t))
    F.ang = own_ang
    jobs[0].weight = ANGLE if own_ang != NULL else UNIFORM
    jobs[0].rec, jobs[0].deg, jobs[0].ang = <double*>F.rec, <uint8_t*>F.deg, own_ang
    jobs[1] = jobs[0]
    if not bad:
        jobs[1].f1 = nf
        if n_ranges > 1:
            jobs[0].f1 = jobs[1].f0 = <Py_ssize_t>(nf * 0.6)
    return 0


cdef int _face_pass(Fans* F, FirstPass* first, GeometryJob* jobs, const double[:, ::1] record,
                    const uint8_t[::1] degenerate, const double[::1] angles, Py_ssize_t nc,
                    Py_ssize_t nf, Py_ssize_t nv, bint given, Py_ssize_t n_ranges,
                    list keep) except -1:
    """The first pass: face_start checked, the corners counted and sorted by position (and
    placed, where faces repeat a position) into F, the face geometry computed unless given."""
    cdef bint tri = nf > 0 and nc == 3 * nf, bad
    first.F, first.job, first.given = F, &jobs[1], given
    first.nc, first.nf, first.nv = nc, nf, nv
    first.vend = <int32_t*>_buffer(keep, (nv + 1) * sizeof(int32_t), True)
    first.slot = <int32_t*>_buffer(keep, (nc + 1) * sizeof(int32_t))
    with nogil:
        bad = _check_face_start(F.fs, nf, nc, &tri)
    F.tri = tri
    if not bad and not tri and nf:
        first.corner_face = <int32_t*>_buffer(keep, (nc + 1) * sizeof(int32_t))
    jobs[0].P, jobs[0].cp, jobs[0].fs, jobs[0].tri, jobs[0].nv = F.P, F.cp, F.fs, tri, nv
    if given:
        F.rec = &record[0, 0] if nf else NULL
        F.deg = &degenerate[0] if nf else NULL
        F.ang = &angles[0] if F.weight == ANGLE and nc else NULL
        jobs[1] = jobs[0]
    else:
        _own_geometry(F, jobs, nc, nf, nv, F.weight, bad, n_ranges, keep)
    if not bad:
        gtask = _GeometryTask()
        gtask.job = &jobs[0]
        _run_pair(gtask, jobs[0].f1 > jobs[0].f0, _first_pass, first)
    if bad or first.bad or jobs[0].failed:
        raise ValueError("corner_fans: face_start must rise from 0 to C, positions lie in [0, V)")
    if first.repeats:
        F.where = <int32_t*>_buffer(keep, (nc + 1) * sizeof(int32_t))
        _corner_places(first.slot, first.vend, nv, <int32_t*>F.where)
    F.corner_face, F.slot, F.vend = first.corner_face, first.slot, first.vend
    return 0


cdef int _vertex_pass(Fans* F, const FirstPass* first, Range* ranges, Py_ssize_t n_ranges,
                      MainRange* main, RowTable3* table, bint dedup, list keep) except -1:
    """The vertex pass over the ranges (one per thread); this thread then dedups its rows (into
    table) while the worker still runs."""
    _split_ranges(ranges, n_ranges, F.vend, first.nv, first.nc, first.kmax + 1, dedup, keep)
    main.F, main.R = F, &ranges[0]
    if dedup:
        main.fan_row = <int32_t*>_buffer(keep, (first.nc + 1) * sizeof(int32_t))
        _table_init(table, first.nv, F.out, keep)
        main.table = table
    task = _RangeTask()
    task.fans = F
    task.range = &ranges[1]
    _run_pair(task, n_ranges > 1, _main_range, main)
    return 0


def corner_fans(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                const double[:, ::1] positions, const double[:, ::1] record,
                const uint8_t[::1] degenerate, const double[::1] angles,
                const int32_t[::1] groups, double cos_crease, bint use_crease, int weight,
                bint dedup, int threads=0, bint corner_rows=False):
    """Split normals of each corner.

        corner_position (C,) int64, face_start (F+1,) int64, positions (V, 3) float64
        record (F, 4) float64, degenerate (F,) uint8, angles (C,) float64: the face geometry of
        face_geometry (angles only for angle weights); empty: computed here, in the first pass
        groups (F,) int32 smoothing groups, or empty for none
        cos_crease: an edge is sharp when the dot of its unit face normals is < cos_crease (only
        if use_crease); weight 0 uniform, 1 area, 2 angle
        dedup: store each distinct normal once
        threads: how many threads the vertex pass uses (0: 2 on a large mesh when 2 cores are
        there, else 1); the result does not depend on it
        corner_rows: return each corner's normal (C, 3) as normals, and an empty index
      -> index (C,) int64        each corner's row in normals
         normals (n, 3) float64  one row per fan (dedup: per distinct normal, -0 as 0)
         stats dict with the keys STATS: fans, cancelled, fallback, sharp_edges,
               boundary_edges, nonmanifold_edges, degenerate_faces

    At a vertex v every corner has an outgoing edge (v, next) and an incoming one (prev, v).
    A manifold edge (exactly two such sides) links its two corners unless it is sharp (the same
    face on both sides, different smoothing groups or an `s off` face, or a dihedral angle above
    the crease between two proper faces). The usual case (no degenerate face at v, every edge
    manifold and consistently oriented) is matched in O(k) through a per-position table stamped
    with v, and the fans are walked along; anything else falls back to sorting the vertex's edge
    slots by their other end and a union-find. Corners of degenerate faces link among
    themselves; where they meet a proper fan they adopt its label (the lowest) instead of joining
    it, so a zero-area sliver never glues two fans together. Fans are numbered vertex by vertex,
    proper ones first; each fan's weighted sum runs over its corners in corner order.
    """
    cdef Py_ssize_t nc = corner_position.shape[0], nf = face_start.shape[0] - 1
    cdef Py_ssize_t nv = positions.shape[0]
    cdef bint has_groups = groups.shape[0] > 0
    cdef bint given = record.shape[0] > 0 or nf == 0
    cdef const double* P = _positions(positions)
    _check_shapes(nc, nf, nv, record, degenerate, angles, groups, weight, given)

    index_arr = np.empty(0 if corner_rows else nc, dtype=np.int64)
    # at most one row per corner; np.empty leaves the pages untouched until a row is written
    normals_arr = np.empty((max(nc, 1), 3), dtype=np.float64)
    if corner_rows:
        dedup = 0
    cdef int64_t[::1] index = index_arr
    cdef double[:, ::1] normals_view = normals_arr
    cdef double* out = &normals_view[0, 0]
    cdef int64_t* idx = &index[0] if nc and not corner_rows else NULL
    cdef Fans F
    cdef FirstPass first
    cdef MainRange main
    cdef Range* ranges = NULL
    cdef GeometryJob jobs[2]
    cdef Py_ssize_t n_out = 0, n_ranges, t
    cdef int64_t n_fans = 0
    cdef FanCounts n
    cdef RowTable3 table
    cdef list keep = []
    table.slot = NULL
    table.owned = 0
    memset(&F, 0, sizeof(Fans))
    memset(&first, 0, sizeof(FirstPass))
    memset(&main, 0, sizeof(MainRange))
    memset(&n, 0, sizeof(FanCounts))
    memset(jobs, 0, sizeof(jobs))
    F.P, F.cp, F.fs = P, &corner_position[0] if nc else NULL, &face_start[0]
    F.grp = &groups[0] if has_groups else NULL
    F.has_groups, F.use_crease, F.cos_crease, F.weight = has_groups, use_crease, cos_crease, weight
    F.idx, F.out = idx, out
    F.rows = out if corner_rows else NULL
    ranges = <Range*>calloc(2, sizeof(Range))
    if ranges == NULL:
        raise MemoryError()
    try:
        n_ranges = _worker_count(nc, threads)
        _face_pass(&F, &first, jobs, record, degenerate, angles, nc, nf, nv, given, n_ranges, keep)
        _vertex_pass(&F, &first, ranges, n_ranges, &main, &table, dedup, keep)
        n_fans = _total(ranges, n_ranges, &n)
        if dedup:
            n_out = _dedup_rest(&main, ranges, n_ranges, n_fans, idx, nc)
        elif corner_rows:
            n_out = nc
        else:
            with nogil:
                n_out = _close_gaps(out, idx, ranges, n_ranges, nc)
    finally:
        if table.owned:
            free(table.slot)
        _release(keep)  # every worker has been joined: nothing uses the scratch any more
        for t in range(2):
            _work_free(&ranges[t].w)
        free(ranges)
    n_degenerate = first.n_degenerate + jobs[0].n_degenerate + jobs[1].n_degenerate
    return (index_arr, normals_arr[:n_out],
            dict(zip(STATS, (int(n_fans), int(n.cancelled), int(n.fallback), int(n.sharp),
                             int(n.boundary), int(n.nonmanifold), int(n_degenerate)))))


def _join(workers):
    """Wait for every started worker, even through an exception (Ctrl-C) in this thread: the
    workers write into memory this function's caller frees once they are done."""
    pending = None
    for worker in workers:
        while worker is not None and worker.ident is not None:
            try:
                worker.join()
                break
            except BaseException as exc:  # noqa: BLE001 - re-raised below, after the joins
                pending = exc
    if pending is not None:
        raise pending


def _threading():
    import threading
    return threading
