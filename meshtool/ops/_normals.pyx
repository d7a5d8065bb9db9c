# cython: boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native loop of split normals: the fans of corners around each vertex and their weighted sums.

Splitting the corners around a vertex into fans is a graph traversal (connected components of
corners linked across non-sharp edges), which numpy cannot express; ops/normals.py has the same
definition as whole-array numpy + scipy (`_Fans`, the reference the tests compare this to), at
several times the time and memory. Here one pass per vertex does it all, touching each corner a
few times:

    corner_fans(corner_position, face_start, n_positions, ux, uy, uz, length, degenerate, groups,
                cos_crease, use_crease, weights)
        corner_position (C,) int64   face_start (F+1,) int64
        ux, uy, uz (F,) float64 unit face normals, 0 for degenerate faces; length (F,) |Newell vector|
        degenerate (F,) uint8; groups (F,) int32, or empty for "no smoothing groups"
        cos_crease: an edge is sharp when the dot of its unit face normals is < cos_crease
        (only if use_crease); weights (C,) float64, or empty for uniform weights
      -> labels (C,) int32       fan of each corner, numbered vertex by vertex
         sums (n, 3) float64     sum of weight x unit normal over the fan's proper corners
         total (n,) float64      sum of their weights
         count (n,) int64        how many proper (non-degenerate-face) corners the fan has
         best_face (n,) int64    its largest face (first on ties), -1 when it has none
         orphan (n,) uint8       a fan of degenerate corners touching no proper fan
         stats (sharp, boundary, non-manifold edge counts)

At a vertex v every corner has two edge slots: its outgoing edge (v, next) and its incoming edge
(prev, v). Slots sorted by the other end w give the edges at v; a run of exactly two slots is a
manifold edge, linking its two corners unless it is sharp (the same face on both sides, different
smoothing groups or an `s off` face, or a dihedral angle above the crease between two proper
faces). Corners of degenerate faces link among themselves; where they meet a proper fan they
adopt its label (the lowest one) instead of joining it, so a zero-area sliver never glues two
fans together. A face repeating the vertex ((v, v) edge) links its two corners there.

Bounds safety: corner_fans checks first that positions index [0, n_positions), that face_start
rises from 0 to C (every face at least one corner) and that the per-face arrays have F rows;
every other index comes from the loop counters or tables built here.
"""

import numpy as np

cimport numpy as cnp
from libc.stdint cimport int32_t, int64_t, uint8_t

cnp.import_array()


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


cdef inline int32_t _find(int32_t* parent, int32_t i) noexcept nogil:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


cdef inline void _union(int32_t* parent, int32_t a, int32_t b) noexcept nogil:
    a = _find(parent, a)
    b = _find(parent, b)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b


def corner_fans(const int64_t[::1] corner_position, const int64_t[::1] face_start,
                Py_ssize_t n_positions, const double[::1] ux, const double[::1] uy,
                const double[::1] uz, const double[::1] length,
                const uint8_t[::1] degenerate, const int32_t[::1] groups, double cos_crease,
                bint use_crease, const double[::1] weights):
    cdef Py_ssize_t nc = corner_position.shape[0]
    cdef Py_ssize_t nf = face_start.shape[0] - 1
    cdef Py_ssize_t nv = n_positions
    cdef bint has_groups = groups.shape[0] > 0
    cdef bint has_weights = weights.shape[0] > 0
    if nc >= 2147483647 or nv >= 2147483647:
        raise ValueError("more than 2**31 - 1 corners or positions: too many for one fan table")
    # everything indexed below is checked here, so no input can reach outside an array
    if nf < 0 or ux.shape[0] != nf or uy.shape[0] != nf or uz.shape[0] != nf or length.shape[0] != nf \
            or degenerate.shape[0] != nf or groups.shape[0] not in (0, nf) \
            or weights.shape[0] not in (0, nc):
        raise ValueError("corner_fans: per-face arrays need F rows, weights C (or none)")
    cdef Py_ssize_t bad = 0, ff, cc
    with nogil:
        if face_start[0] != 0 or face_start[nf] != nc:
            bad = 1
        for ff in range(nf):
            if face_start[ff + 1] <= face_start[ff]:
                bad = 1
        for cc in range(nc):
            if corner_position[cc] < 0 or corner_position[cc] >= nv:
                bad = 1
    if bad:
        raise ValueError("corner_fans: face_start must rise from 0 to C, positions lie in [0, V)")

    # corners sorted by position (a stable counting sort), each with what the vertex pass needs
    # packed beside it: its face, the positions before and after it in the face. The pass over a
    # vertex then reads consecutive memory instead of chasing each corner through the face arrays.
    vstart_arr = np.zeros(nv + 1, dtype=np.int64)
    vcorner_arr = np.empty(nc, dtype=np.int32)
    vface_arr = np.empty(nc, dtype=np.int32)
    vnext_arr = np.empty(nc, dtype=np.int32)
    vprev_arr = np.empty(nc, dtype=np.int32)
    labels_arr = np.empty(nc, dtype=np.int32)  # int32 everywhere: half the pages to touch
    # per-label outputs sized for the worst case (one fan per corner); np.empty leaves the pages
    # untouched until a label is created, so only the rows used cost memory
    sums_arr = np.empty((nc, 3), dtype=np.float64)
    total_arr = np.empty(nc, dtype=np.float64)
    count_arr = np.empty(nc, dtype=np.int64)
    best_arr = np.empty(nc, dtype=np.int64)
    orphan_arr = np.empty(nc, dtype=np.uint8)
    cdef int64_t[::1] vstart = vstart_arr
    cdef int32_t[::1] vcorner = vcorner_arr
    cdef int32_t[::1] vface = vface_arr
    cdef int32_t[::1] vnext = vnext_arr
    cdef int32_t[::1] vprev = vprev_arr
    cdef int32_t[::1] labels = labels_arr
    cdef double[:, ::1] sums = sums_arr
    cdef double[::1] total = total_arr
    cdef int64_t[::1] count = count_arr
    cdef int64_t[::1] best = best_arr
    cdef uint8_t[::1] orphan = orphan_arr

    cdef Py_ssize_t f, c, v, i, j, r, k, kmax = 0, base, ns, first, last
    cdef int64_t w, u, label, n_labels = 0, sharp_edges = 0, boundary_edges = 0
    cdef int64_t nonmanifold_edges = 0, adopted, at
    cdef int64_t f1, f2
    cdef int32_t i1, i2, root
    cdef bint sharp, d1, d2, counted
    cdef double wgt
    cdef Py_ssize_t repeats = 0

    with nogil:
        for c in range(nc):
            vstart[corner_position[c] + 1] += 1
        for f in range(nf):
            first = face_start[f]
            last = face_start[f + 1] - 1
            for c in range(first, last + 1):
                if corner_position[c] == corner_position[c + 1 if c < last else first]:
                    repeats += 1
        for v in range(nv):
            if vstart[v + 1] > kmax:
                kmax = vstart[v + 1]
            vstart[v + 1] += vstart[v]
    key_arr = np.empty(2 * kmax + 1, dtype=np.int64)
    val_arr = np.empty(2 * kmax + 1, dtype=np.int32)
    parent_arr = np.empty(kmax + 1, dtype=np.int32)
    cand_arr = np.empty(kmax + 1, dtype=np.int32)
    rootlab_arr = np.empty(kmax + 1, dtype=np.int64)
    adopt_arr = np.empty(kmax + 1, dtype=np.int64)
    proper_root_arr = np.empty(kmax + 1, dtype=np.uint8)
    proper_arr = np.empty(kmax + 1, dtype=np.uint8)
    fill_arr = vstart_arr[:nv].copy()
    # where each corner went (its slot in the sorted order): only needed to link the two corners
    # of a face that repeats a position, so only allocated when some face does
    slot_arr = np.empty(nc if repeats else 1, dtype=np.int64)
    cdef int64_t[::1] slot = slot_arr
    cdef int64_t[::1] key = key_arr
    cdef int32_t[::1] val = val_arr
    cdef int32_t[::1] parent = parent_arr
    cdef int32_t[::1] cand = cand_arr
    cdef int64_t[::1] rootlab = rootlab_arr
    cdef int64_t[::1] adopt = adopt_arr
    cdef uint8_t[::1] proper_root = proper_root_arr
    cdef uint8_t[::1] proper = proper_arr
    cdef int64_t[::1] fill = fill_arr

    with nogil:
        for f in range(nf):
            first = face_start[f]
            last = face_start[f + 1] - 1
            for c in range(first, last + 1):
                v = corner_position[c]
                at = fill[v]
                fill[v] += 1
                if repeats:
                    slot[c] = at
                vcorner[at] = <int32_t>c
                vface[at] = <int32_t>f
                vnext[at] = <int32_t>corner_position[c + 1 if c < last else first]
                vprev[at] = <int32_t>corner_position[c - 1 if c > first else last]

        for v in range(nv):
            base = vstart[v]
            k = vstart[v + 1] - base
            if k == 0:
                continue
            ns = 0
            for i in range(k):
                parent[i] = <int32_t>i
                cand[i] = -1
                proper[i] = degenerate[vface[base + i]] == 0
                w = vnext[base + i]
                u = vprev[base + i]
                if w != v:
                    key[ns] = w
                    val[ns] = <int32_t>(2 * i)
                    ns += 1
                if u != v:
                    key[ns] = u
                    val[ns] = <int32_t>(2 * i + 1)
                    ns += 1
            for i in range(k):
                if vnext[base + i] == v:
                    # the face repeats v: its two corners here are one wedge
                    c = vcorner[base + i]
                    f = vface[base + i]
                    c = c + 1 if c + 1 < face_start[f + 1] else face_start[f]
                    _union(&parent[0], <int32_t>i, <int32_t>(slot[c] - base))
            _sort_slots(&key[0], &val[0], ns)

            j = 0
            while j < ns:
                r = j + 1
                while r < ns and key[r] == key[j]:
                    r += 1
                counted = key[j] > v  # each undirected edge is met at both ends: count it once
                if r - j == 1:
                    if counted:
                        boundary_edges += 1
                elif r - j > 2:
                    if counted:
                        nonmanifold_edges += 1
                else:
                    i1 = val[j] >> 1
                    i2 = val[j + 1] >> 1
                    f1 = vface[base + i1]
                    f2 = vface[base + i2]
                    d1 = not proper[i1]
                    d2 = not proper[i2]
                    sharp = f1 == f2
                    if not sharp and has_groups:
                        sharp = groups[f1] != groups[f2] or groups[f1] == 0
                    if not sharp and use_crease and not d1 and not d2:
                        sharp = (ux[f1] * ux[f2] + uy[f1] * uy[f2] + uz[f1] * uz[f2]) < cos_crease
                    if sharp:
                        if counted:
                            sharp_edges += 1
                    elif d1 == d2:
                        _union(&parent[0], i1, i2)
                    elif d1:
                        if cand[i1] < 0 or i2 < cand[i1]:
                            cand[i1] = i2
                    else:
                        if cand[i2] < 0 or i1 < cand[i2]:
                            cand[i2] = i1
                j = r

            # labels: fans with a proper corner first (in corner order), then degenerate ones
            for i in range(k):
                rootlab[i] = -1
                adopt[i] = -1
                proper_root[i] = 0
            for i in range(k):
                if proper[i]:
                    proper_root[_find(&parent[0], <int32_t>i)] = 1
            for i in range(k):
                root = _find(&parent[0], <int32_t>i)
                if proper_root[root] and rootlab[root] < 0:
                    rootlab[root] = n_labels
                    sums[n_labels, 0] = 0.0
                    sums[n_labels, 1] = 0.0
                    sums[n_labels, 2] = 0.0
                    total[n_labels] = 0.0
                    count[n_labels] = 0
                    best[n_labels] = -1
                    orphan[n_labels] = 0
                    n_labels += 1
            for i in range(k):
                root = _find(&parent[0], <int32_t>i)
                if not proper_root[root] and cand[i] >= 0:
                    adopted = rootlab[_find(&parent[0], cand[i])]
                    if adopt[root] < 0 or adopted < adopt[root]:
                        adopt[root] = adopted
            for i in range(k):
                c = vcorner[base + i]
                root = _find(&parent[0], <int32_t>i)
                if proper_root[root]:
                    label = rootlab[root]
                elif adopt[root] >= 0:
                    label = adopt[root]
                else:
                    if rootlab[root] < 0:
                        rootlab[root] = n_labels
                        sums[n_labels, 0] = 0.0
                        sums[n_labels, 1] = 0.0
                        sums[n_labels, 2] = 0.0
                        total[n_labels] = 0.0
                        count[n_labels] = 0
                        best[n_labels] = -1
                        orphan[n_labels] = 1
                        n_labels += 1
                    label = rootlab[root]
                labels[c] = <int32_t>label
                if not proper[i]:
                    continue
                f = vface[base + i]
                wgt = weights[c] if has_weights else 1.0
                sums[label, 0] += wgt * ux[f]
                sums[label, 1] += wgt * uy[f]
                sums[label, 2] += wgt * uz[f]
                total[label] += wgt
                count[label] += 1
                if best[label] < 0 or length[f] > length[best[label]]:
                    best[label] = f

    n = n_labels
    return (labels_arr, sums_arr[:n].copy(), total_arr[:n].copy(), count_arr[:n].copy(),
            best_arr[:n].copy(), orphan_arr[:n].copy(),
            (int(sharp_edges), int(boundary_edges), int(nonmanifold_edges)))
