# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Native ear cutting of many 2D polygons in one call (the loop numpy cannot express), and the
diagonal choice of many quads in one pass (numpy's version is slower than VTK on 1M quads).

    earcut_batch(xy, poly_start, quality=False, site=None) -> (triangles, flags)
    split_quads(positions, corner_position, quad_corner, slot, out, quality=False) -> not_simple
    diagonal_clashes(corner_position, face_start, tri_start, corners, n_positions) -> uses

    xy          float64 (C, 2)   corner coordinates of all polygons, polygon i owning rows
                                 poly_start[i]:poly_start[i+1], counter-clockwise (positive area)
    poly_start  int64   (P + 1,) CSR offsets, poly_start[0] = 0, every polygon >= 3 corners
    quality     bool             among the ears, cut the one with the largest minimum angle first
    site        int64   (C,)     or None: each row's first row with the same coordinates in its
                                 polygon (validated); None: every row its own
    triangles   int64   (C - 2P, 3) rows of xy; polygon i's n_i - 2 triangles are consecutive and
                                 in polygon order
    flags       int8    (P,)     0 simple, 1 a corner had to be cut with a relaxed test (the polygon
                                 touches itself), 2 a corner had to be forced (the polygon is not
                                 simple: self-intersecting or inverted; triangles may overlap), or
                                 the last triangle came out inverted (the polygon crossed itself)

Ear cutting (course notes: "Polygonecke ist Ohr, wenn Innenwinkel kleiner 180 Grad und kein Knoten
im Dreieck liegt"): a strictly convex corner b (neighbours a, c) is an ear when no *non-convex*
corner lies in the closed triangle (a, b, c) (in a simple polygon, a triangle that holds any corner
holds a reflex one). Cut it, reclassify a and c, repeat until three corners remain.

Which corners are tested: first every corner in ring order, then (a FIFO) only the two
neighbours of each cut, since in a simple polygon a cut changes no other corner's ear status; the
corner right after a cut waits one round (cutting it at once fans slivers from the cut's previous
corner). With --quality a max-heap on the ear's minimum angle replaces the FIFO.

Speed for huge polygons: the non-convex corners sit, as obstacle sites (corners at one place are one
site: `site`, from the caller), in a uniform grid over the polygon's bounding box (about one per
cell, rebuilt when the sites outgrow it) and in a doubly linked list; an ear test visits the cells under the
triangle's bounding box, or the list when that is shorter. Corners leave the grid lazily (when a
query meets a dead or now-convex one). Convex corners never need testing, so a polygon's test cost
falls as its reflex corners are used up.

Defined answers for hard input:
  * zero-area corners that are spikes or repeated points (a == b, b == c, a == c, or b past a and c
    on their line) are cut at once as zero-area triangles: they change neither area nor shape;
  * straight corners (b strictly between a and c) are never ears but count as obstacles, so
    collinear runs do not produce zero-area triangles when a proper triangulation exists;
  * a corner at the same place as a or c is not an obstacle (polygons that touch themselves);
  * when no candidate is an ear (the queue of corners to test runs dry), every corner is retested;
    if none is an ear, a relaxed ear (no obstacle strictly inside; flag 1), else the most convex
    corner is forced (flag 2). Once such retests have cost more than ~32 n obstacle visits (a badly
    self-intersecting polygon), each dry spell instead cuts every convex corner in one walk around
    the ring (flag 2), so garbage input stays near-linear. Either way: n - 2 triangles.
Every index is bounded by its polygon's rows; poly_start is validated before the nogil loop.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport atan2, fabs, frexp, ldexp, sqrt
from libc.stdint cimport uint64_t
from libc.stdlib cimport free, malloc

from meshtool.core._hashing cimport mix64

cnp.import_array()

ctypedef cnp.int64_t i64

cdef double DEGENERATE_KEY = 10.0   # quality mode: zero-area cuts first (angles are <= pi/3)


cdef struct Work:
    const double* xy        # (C, 2) row-major
    i64* prv
    i64* nxt
    char* alive
    char* reflex            # 1 = not strictly convex: an obstacle for ear tests
    const i64* site         # the first row with the same coordinates (obstacles are sites)
    i64* scount             # per site: its alive reflex corners (an obstacle while > 0)
    char* in_grid           # per site
    i64* rprev              # doubly linked list of the obstacle sites
    i64* rnext
    i64 rhead
    i64 nreflex             # obstacle sites
    i64 ps                  # the polygon's rows ps .. ps + pn - 1, and its bounding box
    i64 pn
    double bminx
    double bminy
    double bmaxx
    double bmaxy
    i64 gcells              # cells of the grid (0: none)
    bint building           # classifying the first time: no grid rebuilds
    bint no_memory
    i64 visits              # obstacle candidates examined (bounds the work spent when stuck)
    i64* cell_next          # singly linked cell lists
    i64* cell_head          # per polygon (size ncell) or NULL: no grid
    i64 gx
    i64 gy
    double gminx
    double gminy
    double ginvx
    double ginvy
    # quality mode heap (max-heap on key)
    double* hkey
    i64* hv
    i64* hver
    i64 hsize
    i64 hcap
    i64* ver


cdef inline double X(Work* w, i64 v) noexcept nogil:
    return w.xy[2 * v]


cdef inline double Y(Work* w, i64 v) noexcept nogil:
    return w.xy[2 * v + 1]


cdef inline double orient(double ax, double ay, double bx, double by, double cx, double cy) noexcept nogil:
    # twice the signed area of (a, b, c): > 0 for a left turn at b
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


cdef inline double corner_cross(Work* w, i64 b) noexcept nogil:
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    return orient(X(w, a), Y(w, a), X(w, b), Y(w, b), X(w, c), Y(w, c))


cdef inline bint is_degenerate(Work* w, i64 b) noexcept nogil:
    """A zero-area corner whose cut changes nothing: repeated point or a spike (b not between a, c)."""
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    cdef double ax = X(w, a), ay = Y(w, a), bx = X(w, b), by = Y(w, b), cx = X(w, c), cy = Y(w, c)
    if orient(ax, ay, bx, by, cx, cy) != 0.0:
        return False
    return (bx - ax) * (cx - bx) + (by - ay) * (cy - by) <= 0.0


cdef inline void reflex_add(Work* w, i64 v) noexcept nogil:
    # corners at one place form one obstacle (a site), so that ear tests near a point the polygon
    # visits many times (f 1 2 3 1 2 3 ..., a flower of loops through one centre) stay O(1)
    cdef i64 s = w.site[v]
    w.reflex[v] = 1
    w.scount[s] += 1
    if w.scount[s] > 1:
        return
    w.rprev[s] = -1
    w.rnext[s] = w.rhead
    if w.rhead >= 0:
        w.rprev[w.rhead] = s
    w.rhead = s
    w.nreflex += 1
    if w.building:
        return
    if w.nreflex > 4 * w.gcells and w.nreflex >= 24:
        # more obstacles than the grid was made for (a polygon that is not simple turns corners
        # reflex as it is cut): a new grid; its size grows geometrically, so O(n) in all
        if setup_grid(w) < 0:
            w.no_memory = True
    else:
        grid_insert(w, s)


cdef inline void reflex_remove(Work* w, i64 v) noexcept nogil:
    cdef i64 s = w.site[v]
    w.reflex[v] = 0
    w.scount[s] -= 1
    if w.scount[s] > 0:
        return
    if w.rprev[s] >= 0:
        w.rnext[w.rprev[s]] = w.rnext[s]
    else:
        w.rhead = w.rnext[s]
    if w.rnext[s] >= 0:
        w.rprev[w.rnext[s]] = w.rprev[s]
    w.nreflex -= 1


cdef inline i64 cell_coord(double t, double lo, double inv, i64 count) noexcept nogil:
    cdef double f = (t - lo) * inv
    if not (f >= 0.0):      # also catches NaN
        return 0
    if f >= <double>(count - 1):
        return count - 1
    return <i64>f


cdef inline void grid_insert(Work* w, i64 v) noexcept nogil:
    cdef i64 cx, cy, cell
    if w.cell_head == NULL or w.in_grid[v]:
        return
    cx = cell_coord(X(w, v), w.gminx, w.ginvx, w.gx)
    cy = cell_coord(Y(w, v), w.gminy, w.ginvy, w.gy)
    cell = cy * w.gx + cx
    w.cell_next[v] = w.cell_head[cell]
    w.cell_head[cell] = v
    w.in_grid[v] = 1


cdef inline void classify(Work* w, i64 v) noexcept nogil:
    cdef bint now_reflex = corner_cross(w, v) <= 0.0
    if now_reflex and not w.reflex[v]:
        reflex_add(w, v)
        grid_insert(w, v)
    elif not now_reflex and w.reflex[v]:
        reflex_remove(w, v)


cdef inline bint blocks(Work* w, i64 p, double ax, double ay, double bx,
                        double by, double cx, double cy, double x0, double y0, double x1, double y1,
                        bint strict) noexcept nogil:
    """True when obstacle site p lies in triangle (a, b, c) (closed, or open when strict). Its
    corners are reflex, so b (convex) is none of them; a and c are excluded by their place."""
    cdef double px, py
    px = X(w, p)
    py = Y(w, p)
    if px < x0 or px > x1 or py < y0 or py > y1:
        return False
    # a corner at the same place as a or c belongs to a touching of the polygon, not to the ear
    if (px == ax and py == ay) or (px == cx and py == cy):
        return False
    if strict:
        return (orient(ax, ay, bx, by, px, py) > 0.0 and orient(bx, by, cx, cy, px, py) > 0.0
                and orient(cx, cy, ax, ay, px, py) > 0.0)
    return (orient(ax, ay, bx, by, px, py) >= 0.0 and orient(bx, by, cx, cy, px, py) >= 0.0
            and orient(cx, cy, ax, ay, px, py) >= 0.0)


cdef bint is_ear(Work* w, i64 b, bint strict) noexcept nogil:
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    cdef double ax = X(w, a), ay = Y(w, a), bx = X(w, b), by = Y(w, b), cx = X(w, c), cy = Y(w, c)
    cdef double x0, y0, x1, y1
    cdef i64 p, q, prev_p, i0, i1, j0, j1, i, j, cell
    if orient(ax, ay, bx, by, cx, cy) <= 0.0:
        return False
    if w.nreflex == 0:
        return True
    x0 = min(ax, min(bx, cx))
    x1 = max(ax, max(bx, cx))
    y0 = min(ay, min(by, cy))
    y1 = max(ay, max(by, cy))
    if w.cell_head != NULL:
        i0 = cell_coord(x0, w.gminx, w.ginvx, w.gx)
        i1 = cell_coord(x1, w.gminx, w.ginvx, w.gx)
        j0 = cell_coord(y0, w.gminy, w.ginvy, w.gy)
        j1 = cell_coord(y1, w.gminy, w.ginvy, w.gy)
        if (i1 - i0 + 1) * (j1 - j0 + 1) < w.nreflex:
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    cell = j * w.gx + i
                    prev_p = -1
                    p = w.cell_head[cell]
                    while p >= 0:
                        q = w.cell_next[p]
                        if w.scount[p] == 0:
                            # lazy removal: unlink the corner that left the obstacle set
                            if prev_p >= 0:
                                w.cell_next[prev_p] = q
                            else:
                                w.cell_head[cell] = q
                            w.in_grid[p] = 0
                        else:
                            w.visits += 1
                            if blocks(w, p, ax, ay, bx, by, cx, cy, x0, y0, x1, y1, strict):
                                return False
                            prev_p = p
                        p = q
            return True
    p = w.rhead
    while p >= 0:
        w.visits += 1
        if blocks(w, p, ax, ay, bx, by, cx, cy, x0, y0, x1, y1, strict):
            return False
        p = w.rnext[p]
    return True


cdef inline double tri_angle(double ax, double ay, double bx, double by, double cx, double cy) noexcept nogil:
    # the angle at a of triangle (a, b, c)
    cdef double ux = bx - ax, uy = by - ay, vx = cx - ax, vy = cy - ay
    return atan2(fabs(ux * vy - uy * vx), ux * vx + uy * vy)


cdef double min_angle(Work* w, i64 b) noexcept nogil:
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    cdef double ax = X(w, a), ay = Y(w, a), bx = X(w, b), by = Y(w, b), cx = X(w, c), cy = Y(w, c)
    cdef double t0 = tri_angle(ax, ay, bx, by, cx, cy)
    cdef double t1 = tri_angle(bx, by, cx, cy, ax, ay)
    cdef double t2 = tri_angle(cx, cy, ax, ay, bx, by)
    return min(t0, min(t1, t2))


cdef inline void heap_push(Work* w, double key, i64 v) noexcept nogil:
    cdef i64 i, parent
    if w.hsize >= w.hcap:
        return      # cannot happen (capacity 4n, rebuilt when empty); never write out of bounds
    i = w.hsize
    w.hsize += 1
    while i > 0:
        parent = (i - 1) >> 1
        if w.hkey[parent] >= key:
            break
        w.hkey[i] = w.hkey[parent]
        w.hv[i] = w.hv[parent]
        w.hver[i] = w.hver[parent]
        i = parent
    w.hkey[i] = key
    w.hv[i] = v
    w.hver[i] = w.ver[v]


cdef inline i64 heap_pop(Work* w) noexcept nogil:
    """The vertex with the largest key whose entry is still current, or -1."""
    cdef i64 top, top_ver, i, child, n
    cdef double key
    cdef i64 v, vv
    while w.hsize > 0:
        top = w.hv[0]
        top_ver = w.hver[0]
        w.hsize -= 1
        n = w.hsize
        key = w.hkey[n]
        v = w.hv[n]
        vv = w.hver[n]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= n:
                break
            if child + 1 < n and w.hkey[child + 1] > w.hkey[child]:
                child += 1
            if w.hkey[child] <= key:
                break
            w.hkey[i] = w.hkey[child]
            w.hv[i] = w.hv[child]
            w.hver[i] = w.hver[child]
            i = child
        if n > 0:
            w.hkey[i] = key
            w.hv[i] = v
            w.hver[i] = vv
        if w.alive[top] and w.ver[top] == top_ver:
            return top
    return -1


cdef inline void push_candidate(Work* w, i64 v) noexcept nogil:
    w.ver[v] += 1
    if is_degenerate(w, v):
        heap_push(w, DEGENERATE_KEY, v)
    elif is_ear(w, v, False):
        heap_push(w, min_angle(w, v), v)


cdef inline i64 cut(Work* w, i64 b, i64* out) noexcept nogil:
    """Emit triangle (a, b, c), unlink b, reclassify a and c. Returns c."""
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    out[0] = a
    out[1] = b
    out[2] = c
    w.nxt[a] = c
    w.prv[c] = a
    w.alive[b] = 0
    if w.reflex[b]:
        reflex_remove(w, b)
    classify(w, a)
    classify(w, c)
    return c


cdef i64 most_convex(Work* w, i64 start, i64 rem) noexcept nogil:
    cdef i64 v = start, best = start, k
    cdef double cr, best_cr = -1e308
    for k in range(rem):
        cr = corner_cross(w, v)
        if cr > best_cr:
            best_cr = cr
            best = v
        v = w.nxt[v]
    return best


cdef i64 stuck_pick(Work* w, i64 start, i64 rem, char* flag) noexcept nogil:
    """No ear in a whole pass: a relaxed ear (flag 1), else the most convex corner (flag 2)."""
    cdef i64 v = start, k
    for k in range(rem):
        if is_ear(w, v, True):
            flag[0] |= 1
            return v
        v = w.nxt[v]
    flag[0] |= 2
    return most_convex(w, start, rem)


cdef bint final_inverted(Work* w, i64 b) noexcept nogil:
    cdef i64 a = w.prv[b]
    cdef i64 c = w.nxt[b]
    cdef double ax = X(w, a), ay = Y(w, a), bx = X(w, b), by = Y(w, b), cx = X(w, c), cy = Y(w, c)
    cdef double size2 = ((bx - ax) * (bx - ax) + (by - ay) * (by - ay)
                         + (cx - bx) * (cx - bx) + (cy - by) * (cy - by))
    return orient(ax, ay, bx, by, cx, cy) < -1e-12 * size2


cdef void polygon_box(Work* w) noexcept nogil:
    cdef double t
    cdef i64 v
    w.bminx = w.bminy = 1e308
    w.bmaxx = w.bmaxy = -1e308
    for v in range(w.ps, w.ps + w.pn):
        t = X(w, v)
        w.bminx = min(w.bminx, t)
        w.bmaxx = max(w.bmaxx, t)
        t = Y(w, v)
        w.bminy = min(w.bminy, t)
        w.bmaxy = max(w.bmaxy, t)


cdef int setup_grid(Work* w) noexcept nogil:
    """A grid of about one obstacle site per cell over the polygon's bounding box (big polygons),
    replacing any grid before (every site is inserted anew). Returns -1 when out of memory."""
    cdef double width = w.bmaxx - w.bminx, height = w.bmaxy - w.bminy, t
    cdef i64 v, cells, gx, gy
    if w.cell_head != NULL:
        free(w.cell_head)
        w.cell_head = NULL
        for v in range(w.ps, w.ps + w.pn):
            w.in_grid[v] = 0
    if not (width > 0.0 and height > 0.0):
        w.gcells = w.pn + 1     # no grid for a polygon on a line: never try again
        return 0
    w.gcells = 0
    if w.nreflex < 24:
        return 0                # made once there are 24 obstacle sites
    cells = w.nreflex
    # gx / gy = width / height, gx * gy = cells
    t = sqrt(cells * width / height)
    if not (t >= 1.0):
        t = 1.0
    if t > cells:
        t = <double>cells
    gx = <i64>t
    gy = cells // gx
    if gy < 1:
        gy = 1
    w.gx = gx
    w.gy = gy
    w.gminx = w.bminx
    w.gminy = w.bminy
    w.ginvx = gx / width
    w.ginvy = gy / height
    w.cell_head = <i64*>malloc(gx * gy * sizeof(i64))
    if w.cell_head == NULL:
        return -1
    w.gcells = gx * gy
    for v in range(gx * gy):
        w.cell_head[v] = -1
    v = w.rhead
    while v >= 0:
        grid_insert(w, v)
        v = w.rnext[v]
    return 0


cdef inline void enqueue(Work* w, i64 v, i64* qtail, i64 qcap) noexcept nogil:
    if not w.ver[v]:
        w.hv[qtail[0] % qcap] = v
        w.ver[v] = 1
        qtail[0] += 1


cdef i64 bulk_cut(Work* w, i64 last, i64* rem, i64* t, i64* out, bint quality, i64* qtail,
                  i64 qcap, char* flag) noexcept nogil:
    """Stuck too often (a badly self-intersecting polygon): one walk around the ring cutting every
    corner that is convex or of zero area (skipping each cut's next); when that cuts less than a
    quarter of the ring, a second walk cuts every other corner whatever its turn. So each call
    removes a fixed share of the ring for one walk's work, and the fallback stays linear in all
    (corners on few places, which leave mostly zero-area and reflex corners, included). Returns
    an alive corner."""
    cdef i64 v = last, k, steps = rem[0], cuts = 0, walk
    flag[0] |= 2
    for walk in range(2):
        if walk == 1:
            if 4 * cuts >= steps:
                break
            steps = rem[0]
        for k in range(steps):
            if rem[0] <= 3:
                break
            if walk == 1 or corner_cross(w, v) >= 0.0:
                last = cut(w, v, out + 3 * t[0])
                t[0] += 1
                rem[0] -= 1
                cuts += 1
                if quality:
                    push_candidate(w, w.prv[last])
                    push_candidate(w, last)
                else:
                    enqueue(w, w.prv[last], qtail, qcap)
                    enqueue(w, last, qtail, qcap)
                v = w.nxt[last]
            else:
                v = w.nxt[v]
    if cuts == 0 and rem[0] > 3:
        last = cut(w, most_convex(w, last, rem[0]), out + 3 * t[0])
        t[0] += 1
        rem[0] -= 1
        if quality:
            push_candidate(w, w.prv[last])
            push_candidate(w, last)
        else:
            enqueue(w, w.prv[last], qtail, qcap)
            enqueue(w, last, qtail, qcap)
    return last


cdef inline int ring_init(Work* w, i64 s, i64 n) noexcept nogil:
    """The ring of the polygon on rows s:s+n (every corner alive, none queued), its reflex
    corners and the grid over them. Returns -1 when out of memory."""
    cdef i64 v
    for v in range(s, s + n):
        w.prv[v] = v - 1
        w.nxt[v] = v + 1
        w.alive[v] = 1
        w.reflex[v] = 0
        w.in_grid[v] = 0
        w.scount[v] = 0
        w.ver[v] = 0
    w.prv[s] = s + n - 1
    w.nxt[s + n - 1] = s
    w.rhead = -1
    w.nreflex = 0
    w.ps = s
    w.pn = n
    w.gcells = 0
    w.no_memory = False
    w.building = True
    for v in range(s, s + n):
        if corner_cross(w, v) <= 0.0:
            reflex_add(w, v)
    w.building = False
    polygon_box(w)
    return setup_grid(w)


cdef inline i64 cut_best_first(Work* w, i64 s, i64 n, i64* out, i64* t, i64 visits0,
                               char* flag) noexcept nogil:
    """Quality mode: the ears cut best first (a heap keyed by their smallest angle, zero-area
    cuts before all), down to three corners; returns an alive corner of those three."""
    cdef i64 v, ear, k, rem = n, last = s, before, qtail = 0
    # work allowed for careful retests when stuck (a simple polygon needs none)
    cdef i64 stuck_visits = 0, budget = 32 * n + 1000000
    w.hsize = 0
    while rem > 3:
        if flag[0] & 2 and w.visits - visits0 > 2 * budget:
            # known not simple, and its ear tests cost more than a simple polygon's would
            # (a random point soup: every ear spans the polygon): the linear fallback
            last = bulk_cut(w, last, &rem, t, out, True, &qtail, 0, flag)
            continue
        ear = heap_pop(w)
        if ear < 0:
            if stuck_visits > budget:
                last = bulk_cut(w, last, &rem, t, out, True, &qtail, 0, flag)
                continue
            # (re)build the heap from every current ear and zero-area cut
            before = w.visits
            w.hsize = 0
            v = last
            for k in range(rem):
                push_candidate(w, v)
                v = w.nxt[v]
            ear = heap_pop(w)
            if ear < 0:
                ear = stuck_pick(w, last, rem, flag)
            stuck_visits += w.visits - before + rem
        elif not (is_degenerate(w, ear) or is_ear(w, ear, False)):
            # stale: only possible when the polygon is not simple (an obstacle appeared)
            continue
        last = cut(w, ear, out + 3 * t[0])
        t[0] += 1
        rem -= 1
        push_candidate(w, w.prv[last])
        push_candidate(w, last)
    return last


cdef inline i64 retest_all(Work* w, i64 last, i64 rem, char* flag) noexcept nogil:
    """The queue ran dry with more than three corners (not simple, or rounding): the first ear
    (or zero-area cut) of the whole ring from `last`, or else a forced cut (stuck_pick)."""
    cdef i64 k, v = last
    for k in range(rem):
        if is_degenerate(w, v) or is_ear(w, v, False):
            return v
        v = w.nxt[v]
    return stuck_pick(w, last, rem, flag)


cdef inline i64 cut_in_order(Work* w, i64 s, i64 n, i64* out, i64* t, i64 visits0,
                             char* flag) noexcept nogil:
    """Fast mode: the ears cut in the order a FIFO of candidate corners (each at most once)
    offers them, down to three corners; returns an alive corner of those three. The FIFO holds
    every corner first, in ring order; then only the two neighbours of each cut, the only
    corners whose ear status a cut changes in a simple polygon (a failed corner is not retested
    until its neighbourhood changes)."""
    cdef i64 v, ear, rem = n, last = s, before, qhead = 0, qtail = 0, qcap = w.hcap, skip = -1
    cdef i64 stuck_visits = 0, budget = 32 * n + 1000000
    for v in range(s, s + n):
        w.hv[qtail] = v
        w.ver[v] = 1            # ver: 1 = queued
        qtail += 1
    while rem > 3:
        if flag[0] & 2 and w.visits - visits0 > 2 * budget:
            last = bulk_cut(w, last, &rem, t, out, False, &qtail, qcap, flag)
            continue
        if qhead == qtail:
            # retest all, and when that finds nothing either, force a cut; past the work budget,
            # cut in bulk
            if stuck_visits > budget:
                last = bulk_cut(w, last, &rem, t, out, False, &qtail, qcap, flag)
                continue
            before = w.visits
            ear = retest_all(w, last, rem, flag)
            stuck_visits += w.visits - before + rem
        else:
            ear = w.hv[qhead % qcap]
            qhead += 1
            if ear == skip:
                # the corner right after a cut waits for a later round: cutting it at once
                # would fan from the cut's previous corner (slivers), as mapbox earcut notes
                skip = -1
                w.hv[qtail % qcap] = ear
                qtail += 1
                continue
            w.ver[ear] = 0
            if not w.alive[ear] or not (is_degenerate(w, ear) or is_ear(w, ear, False)):
                continue
        # the corner after a cut waits, unless it was the corner after the cut before too: then
        # the cuts fan from it (a sawtooth's far corner over a straight side: long slivers,
        # each ear test sweeping the whole side), and cutting it next breaks the fan
        last = cut(w, ear, out + 3 * t[0])
        t[0] += 1
        rem -= 1
        skip = last
        enqueue(w, w.prv[last], &qtail, qcap)
        enqueue(w, last, &qtail, qcap)
    return last


cdef int cut_polygon(Work* w, i64 s, i64 n, i64* out, bint quality, char* flag) noexcept nogil:
    """Ear-cut the polygon on rows s:s+n into out[0 : 3(n-2)]. Returns -1 when out of memory."""
    cdef i64 v, t = 0, visits0 = w.visits
    flag[0] = 0
    if n < 3:
        return 0
    if ring_init(w, s, n) < 0:
        return -1
    if quality:
        v = cut_best_first(w, s, n, out, &t, visits0, flag)
    else:
        v = cut_in_order(w, s, n, out, &t, visits0, flag)
    # the last three corners
    out[3 * t] = w.prv[v]
    out[3 * t + 1] = v
    out[3 * t + 2] = w.nxt[v]
    # the last triangle is never tested: inverted (beyond rounding) means the polygon crossed itself
    if final_inverted(w, v):
        flag[0] |= 2
    if w.cell_head != NULL:
        free(w.cell_head)
        w.cell_head = NULL
    return -1 if w.no_memory else 0


def _check_sites(coords, start, counts, sites):
    """A given `site` must name, for every row, a row of the same polygon with the same
    coordinates that is its own site (ValueError)."""
    total, npoly = coords.shape[0], len(counts)
    first_row = np.zeros(total, dtype=np.int64)
    first_row[:start[npoly]] = np.repeat(start[:npoly], counts)
    end_row = np.full(total, -1, dtype=np.int64)
    end_row[:start[npoly]] = np.repeat(start[1:npoly + 1], counts)
    inside = (sites >= first_row) & (sites < end_row)
    if not inside[:start[npoly]].all():
        raise ValueError("site must name a row of the same polygon")
    used = sites[:start[npoly]]
    if not ((sites[used] == used).all() and (coords[used] == coords[:start[npoly]]).all()):
        raise ValueError("site must name a row with the same coordinates that is its own site")


cdef int work_alloc(Work* w, i64 total, i64 maxn) except -1:
    """A Work's arrays for `total` rows and polygons of up to maxn corners (MemoryError; what
    was allocated is work_free's to free either way)."""
    w.cell_head = NULL
    w.visits = 0
    w.prv = <i64*>malloc(total * sizeof(i64))
    w.nxt = <i64*>malloc(total * sizeof(i64))
    w.rprev = <i64*>malloc(total * sizeof(i64))
    w.rnext = <i64*>malloc(total * sizeof(i64))
    w.cell_next = <i64*>malloc(total * sizeof(i64))
    w.ver = <i64*>malloc(total * sizeof(i64))
    w.alive = <char*>malloc(total)
    w.reflex = <char*>malloc(total)
    w.in_grid = <char*>malloc(total)
    w.scount = <i64*>malloc(total * sizeof(i64))
    w.hcap = 4 * maxn + 16
    w.hkey = <double*>malloc(w.hcap * sizeof(double))
    w.hv = <i64*>malloc(w.hcap * sizeof(i64))
    w.hver = <i64*>malloc(w.hcap * sizeof(i64))
    if (w.prv == NULL or w.nxt == NULL or w.rprev == NULL or w.rnext == NULL or w.cell_next == NULL
            or w.ver == NULL or w.alive == NULL or w.reflex == NULL or w.in_grid == NULL
            or w.scount == NULL or w.hkey == NULL or w.hv == NULL or w.hver == NULL):
        raise MemoryError()
    return 0


cdef void work_free(Work* w) noexcept:
    free(w.prv)
    free(w.nxt)
    free(w.rprev)
    free(w.rnext)
    free(w.cell_next)
    free(w.ver)
    free(w.alive)
    free(w.reflex)
    free(w.in_grid)
    free(w.scount)
    free(w.hkey)
    free(w.hv)
    free(w.hver)


def earcut_batch(xy, poly_start, bint quality=False, site=None):
    """Ear-cut every polygon; see the module docstring for shapes and flags."""
    cdef cnp.ndarray[cnp.float64_t, ndim=2, mode="c"] coords = np.ascontiguousarray(xy, dtype=np.float64)
    cdef cnp.ndarray[cnp.int64_t, ndim=1, mode="c"] start = np.ascontiguousarray(poly_start, dtype=np.int64)
    if coords.ndim != 2 or coords.shape[1] != 2:
        raise ValueError("xy must have shape (C, 2)")
    if start.shape[0] < 1 or start[0] != 0:
        raise ValueError("poly_start must begin with 0")
    cdef i64 npoly = start.shape[0] - 1
    cdef i64 total = coords.shape[0]
    counts = np.diff(start)
    if npoly and (counts.min() < 3 or start[npoly] > total):
        raise ValueError("every polygon needs >= 3 corners inside xy")
    if not np.isfinite(coords).all():
        raise ValueError("xy contains a non-finite value")
    cdef cnp.ndarray[cnp.int64_t, ndim=1, mode="c"] sites = np.ascontiguousarray(
        np.arange(total, dtype=np.int64) if site is None else site, dtype=np.int64)
    if sites.shape[0] != total:
        raise ValueError("site must have one entry per row of xy")
    if site is not None and npoly and total:
        _check_sites(coords, start, counts, sites)
    cdef i64 ntri = int(start[npoly]) - 2 * npoly
    tri = np.zeros((max(ntri, 0), 3), dtype=np.int64)
    flags = np.zeros(npoly, dtype=np.int8)
    if npoly == 0:
        return tri, flags
    cdef cnp.int64_t[:, ::1] tri_view = tri
    cdef cnp.int8_t[::1] flag_view = flags
    cdef const i64* sp = &start[0]
    cdef i64* outp = &tri_view[0, 0]
    cdef char* fp = <char*>&flag_view[0]
    cdef i64 maxn = int(counts.max())
    cdef Work w
    cdef i64 i, s, n, tpos = 0
    cdef int failed = 0
    w.xy = &coords[0, 0]
    w.site = &sites[0]
    try:
        work_alloc(&w, total, maxn)
        with nogil:
            for i in range(npoly):
                s = sp[i]
                n = sp[i + 1] - s
                if cut_polygon(&w, s, n, outp + 3 * tpos, quality, fp + i) < 0:
                    failed = 1
                    break
                tpos += n - 2
        if failed:
            raise MemoryError()
    finally:
        work_free(&w)
    return tri, flags


# ------------------------------------------------------------------------------------ quads
cdef inline double turn3(const double* a, const double* b, const double* c, const double* n) noexcept nogil:
    # ((b - a) x (c - b)) . n: the turn at b, seen from the normal n (> 0: convex)
    cdef double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2]
    cdef double vx = c[0] - b[0], vy = c[1] - b[1], vz = c[2] - b[2]
    return (uy * vz - uz * vy) * n[0] + (uz * vx - ux * vz) * n[1] + (ux * vy - uy * vx) * n[2]


cdef inline double angle3(const double* a, const double* b, const double* c) noexcept nogil:
    # the angle at a of triangle (a, b, c) in 3D
    cdef double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2]
    cdef double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2]
    cdef double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), ux * vx + uy * vy + uz * vz)


cdef inline double min_angle3(const double* a, const double* b, const double* c) noexcept nogil:
    return min(angle3(a, b, c), min(angle3(b, c, a), angle3(c, a, b)))


cdef inline bint collinear4(const double** p) noexcept nogil:
    """All four corners within 1e-10 x size of the line through p0 and the corner farthest from it."""
    cdef int k, far = 0
    cdef double d2, best = -1.0, dx, dy, dz, rx, ry, rz, ox, oy, oz
    for k in range(1, 4):
        dx = p[k][0] - p[0][0]
        dy = p[k][1] - p[0][1]
        dz = p[k][2] - p[0][2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 > best:
            best = d2
            far = k
    dx = p[far][0] - p[0][0]
    dy = p[far][1] - p[0][1]
    dz = p[far][2] - p[0][2]
    for k in range(1, 4):
        rx = p[k][0] - p[0][0]
        ry = p[k][1] - p[0][1]
        rz = p[k][2] - p[0][2]
        ox = ry * dz - rz * dy
        oy = rz * dx - rx * dz
        oz = rx * dy - ry * dx
        if ox * ox + oy * oy + oz * oz > 1e-20 * best * best:
            return False
    return True


# a quad whose sides (relative to its first corner) are within [2^-200, 2^200] is computed as it is:
# its fourth-order turn tests neither overflow nor underflow, and they equal those of the quad
# scaled by a power of two exactly, so every scale gives the same diagonals
cdef double RANGE_LO = 6.223015277861142e-61    # 2^-200
cdef double RANGE_HI = 1.6069380442589903e+60   # 2^200


cdef inline bint in_range(const double** p) noexcept nogil:
    cdef double m = 0.0
    cdef int k, j
    for k in range(1, 4):
        for j in range(3):
            m = max(m, fabs(p[k][j] - p[0][j]))
    return m >= RANGE_LO and m <= RANGE_HI


cdef double unit_scale(double extent) noexcept nogil:
    # the power of two that brings extent into [0.5, 1) (1 for 0)
    cdef int e
    if not (extent > 0.0):
        return 1.0
    frexp(extent, &e)
    return ldexp(1.0, -e)


cdef void unit_quad(const double** p, double* out) noexcept nogil:
    """out (4 x 3): the corners relative to the first, scaled by a power of two to extent ~1 (the
    absolute coordinates are scaled first, so no difference overflows)."""
    cdef double m = 0.0, scale
    cdef int k, j
    for k in range(4):
        for j in range(3):
            m = max(m, fabs(p[k][j]))
    scale = unit_scale(m)
    m = 0.0
    for k in range(4):
        for j in range(3):
            out[3 * k + j] = p[k][j] * scale - p[0][j] * scale
            m = max(m, fabs(out[3 * k + j]))
    scale = unit_scale(m)
    for k in range(12):
        out[k] *= scale


cdef inline bint choose_diagonal(const double** p, bint quality, cnp.uint8_t* bad) noexcept nogil:
    """split_quads' rule for the quad p[0..3]: True for diagonal 1-3, False for 0-2; bad[0] set
    when the quad is not simple (see split_quads)."""
    cdef double n[3]
    cdef double d02x, d02y, d02z, d13x, d13y, d13z, s0, s1, s2, s3, nlen2, size2
    cdef bint ok02, ok13, w02, w13, use13
    d02x = p[2][0] - p[0][0]
    d02y = p[2][1] - p[0][1]
    d02z = p[2][2] - p[0][2]
    d13x = p[3][0] - p[1][0]
    d13y = p[3][1] - p[1][1]
    d13z = p[3][2] - p[1][2]
    n[0] = d02y * d13z - d02z * d13y
    n[1] = d02z * d13x - d02x * d13z
    n[2] = d02x * d13y - d02y * d13x
    s0 = turn3(p[3], p[0], p[1], n)
    s1 = turn3(p[0], p[1], p[2], n)
    s2 = turn3(p[1], p[2], p[3], n)
    s3 = turn3(p[2], p[3], p[0], n)
    ok02 = s1 > 0.0 and s3 > 0.0
    ok13 = s0 > 0.0 and s2 > 0.0
    if ok02 and ok13:
        return quality and (min(min_angle3(p[1], p[2], p[3]), min_angle3(p[1], p[3], p[0]))
                            > min(min_angle3(p[0], p[1], p[2]), min_angle3(p[0], p[2], p[3])))
    if ok02 or ok13:
        return ok13
    w02 = s1 >= 0.0 and s3 >= 0.0
    w13 = s0 >= 0.0 and s2 >= 0.0
    use13 = w13 and not w02
    if not (w02 or w13):
        bad[0] = 1
    else:
        nlen2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2]
        size2 = (d02x * d02x + d02y * d02y + d02z * d02z
                 + d13x * d13x + d13y * d13y + d13z * d13z)
        # zero net area: a bow tie unless the corners lie on a line
        if nlen2 <= 1e-26 * size2 * size2 and not collinear4(p):
            bad[0] = 1
    return use13


def split_quads(positions, corner_position, quad_corner, slot, out, bint quality=False):
    """Split quads along a diagonal, writing two triangles each into `out`.

        positions      float64 (V, 3)
        corner_position int64  (C,)    position of each corner
        quad_corner    int64   (Q,)    first corner id of each quad (its corners are c .. c+3)
        slot           int64   (Q,)    row of `out` for the quad's first triangle (second: slot + 1)
        out            int64   (T, 3)  written: corner ids (c, c+1, c+2) (c, c+2, c+3) for the
                                       diagonal 0-2, or (c+1, c+2, c+3) (c+1, c+3, c) for 1-3
        quality        among two good diagonals take the larger minimum angle (default: 0-2)
        returns        bool (Q,) quads that are not simple (no diagonal without an inverted triangle)

    Orientations are turns about the quad's Newell vector d02 x d13, so this is the test on the quad
    projected onto its plane. Diagonal 0-2 is kept when both its triangles turn positively (corners 1
    and 3 convex), else 1-3 when its do (corners 0 and 2), else one that inverts nothing (zero-area
    triangles allowed), else 0-2 and the quad is not simple (a bow tie). A quad of zero area is fanned
    (0-2); it counts as not simple unless its corners are collinear.
    """
    cdef cnp.ndarray[cnp.float64_t, ndim=2, mode="c"] P = np.ascontiguousarray(positions, dtype=np.float64)
    cdef const i64[::1] cp = np.ascontiguousarray(corner_position, dtype=np.int64)
    cdef const i64[::1] qc = np.ascontiguousarray(quad_corner, dtype=np.int64)
    cdef const i64[::1] sl = np.ascontiguousarray(slot, dtype=np.int64)
    cdef i64[:, ::1] o = out
    if P.ndim != 2 or P.shape[1] != 3 or o.shape[1] != 3 or qc.shape[0] != sl.shape[0]:
        raise ValueError("split_quads: bad shapes")
    cdef i64 nq = qc.shape[0], nc = cp.shape[0], nv = P.shape[0], nt = o.shape[0]
    bad = np.zeros(nq, dtype=np.bool_)
    cdef cnp.uint8_t[::1] bad_view = bad.view(np.uint8)
    cdef i64 q, c, s, k, v
    cdef int error = 0
    cdef const double* p[4]
    cdef double local[12]
    cdef bint use13
    cdef const double* base = &P[0, 0] if nv else NULL
    with nogil:
        for q in range(nq):
            c = qc[q]
            s = sl[q]
            if c < 0 or c + 3 >= nc or s < 0 or s + 1 >= nt:
                error = 1
                break
            for k in range(4):
                v = cp[c + k]
                if v < 0 or v >= nv:
                    error = 2
                    break
                p[k] = base + 3 * v
            if error:
                break
            if not in_range(p):
                unit_quad(p, local)
                for k in range(4):
                    p[k] = &local[3 * k]
            use13 = choose_diagonal(p, quality, &bad_view[q])
            if use13:
                o[s, 0] = c + 1
                o[s, 1] = c + 2
                o[s, 2] = c + 3
                o[s + 1, 0] = c + 1
                o[s + 1, 1] = c + 3
                o[s + 1, 2] = c
            else:
                o[s, 0] = c
                o[s, 1] = c + 1
                o[s, 2] = c + 2
                o[s + 1, 0] = c
                o[s + 1, 1] = c + 2
                o[s + 1, 2] = c + 3
    if error == 1:
        raise ValueError("split_quads: a quad's corners or slots are out of range")
    if error == 2:
        raise ValueError("split_quads: a corner position is out of range")
    return bad


# ------------------------------------------------------------------------------------ diagonal clashes
cdef struct PairSet:
    # open addressing over (lo, hi) pairs, lo < hi, both >= 0; an empty slot has lo = -1
    i64* lo
    i64* hi
    i64 cap            # a power of two
    i64 size


cdef int pairset_init(PairSet* t, i64 cap) noexcept nogil:
    cdef i64 k
    t.cap = cap
    t.size = 0
    t.lo = <i64*>malloc(cap * sizeof(i64))
    t.hi = <i64*>malloc(cap * sizeof(i64))
    if t.lo == NULL or t.hi == NULL:
        return -1
    for k in range(cap):
        t.lo[k] = -1
    return 0


cdef void pairset_free(PairSet* t) noexcept nogil:
    free(t.lo)
    free(t.hi)
    t.lo = NULL
    t.hi = NULL


cdef inline i64 pairset_slot(PairSet* t, i64 lo, i64 hi) noexcept nogil:
    """The slot holding (lo, hi), or the empty slot where it would go."""
    cdef i64 k = <i64>(mix64(<uint64_t>lo * <uint64_t>0x9E3779B97F4A7C15 + <uint64_t>hi) & <uint64_t>(t.cap - 1))
    while t.lo[k] >= 0 and not (t.lo[k] == lo and t.hi[k] == hi):
        k = (k + 1) & (t.cap - 1)
    return k


cdef int pairset_add(PairSet* t, i64 lo, i64 hi) noexcept nogil:
    """Insert (lo, hi): returns 1 if it was there already, 0 if added, -1 out of memory."""
    cdef i64 k, j, old_cap
    cdef i64* old_lo
    cdef i64* old_hi
    if 2 * (t.size + 1) > t.cap:
        old_lo, old_hi, old_cap = t.lo, t.hi, t.cap
        if pairset_init(t, 2 * old_cap) < 0:
            free(old_lo)
            free(old_hi)
            return -1
        for j in range(old_cap):
            if old_lo[j] >= 0:
                k = pairset_slot(t, old_lo[j], old_hi[j])
                t.lo[k] = old_lo[j]
                t.hi[k] = old_hi[j]
                t.size += 1
        free(old_lo)
        free(old_hi)
    k = pairset_slot(t, lo, hi)
    if t.lo[k] >= 0:
        return 1
    t.lo[k] = lo
    t.hi[k] = hi
    t.size += 1
    return 0


cdef inline bint pairset_has(PairSet* t, i64 lo, i64 hi) noexcept nogil:
    return t.size > 0 and t.lo[pairset_slot(t, lo, hi)] >= 0


cdef inline bint is_side(i64 lx, i64 ly, i64 d) noexcept nogil:
    # corners lx, ly (0 .. d-1 within their face) are neighbours (or the same corner)
    return ly == lx + 1 or lx == ly + 1 or ly == lx or (lx == 0 and ly == d - 1) or (ly == 0 and lx == d - 1)


cdef int face_diagonals(const i64* cp, const i64* tri, i64 s, i64 d, i64 r0, i64 n_positions,
                        i64* lo_out, i64* hi_out) noexcept nogil:
    """The diagonals of the face with corners s .. s+d-1 and triangles from row r0, as position
    pairs lo < hi (pairs naming one position twice are left out). Returns how many, or -1 when a
    triangle names a corner outside the face or a position out of range."""
    cdef i64 r, j, x, y, p, q, count = 0
    cdef i64 r_end = r0 + d - 2
    if d == 4:
        # a quad's first triangle is (k, k+1, k+2) (mod 4): its diagonal joins corners k and k+2
        x = tri[3 * r0] - s
        if x < 0 or x > 3 or tri[3 * r0 + 1] - s != (x + 1) % 4 or tri[3 * r0 + 2] - s != (x + 2) % 4:
            r_end = r0 + 1      # not that shape: look at its sides below
        else:
            p = cp[s + x]
            q = cp[s + (x + 2) % 4]
            if p < 0 or p >= n_positions or q < 0 or q >= n_positions:
                return -1
            if p == q:
                return 0
            lo_out[0] = min(p, q)
            hi_out[0] = max(p, q)
            return 1
    for r in range(r0, r_end):
        for j in range(3):
            x = tri[3 * r + j] - s
            y = tri[3 * r + (j + 1) % 3] - s
            if x < 0 or x >= d or y < 0 or y >= d:
                return -1
            # a quad's first triangle holds its diagonal once; an n-gon's triangles hold each twice
            if is_side(x, y, d) or (d > 4 and x > y):
                continue
            p = cp[s + x]
            q = cp[s + y]
            if p < 0 or p >= n_positions or q < 0 or q >= n_positions:
                return -1
            if p != q:
                lo_out[count] = min(p, q)
                hi_out[count] = max(p, q)
                count += 1
    return count


cdef inline i64 quad_diagonal(const i64* cp, const i64* tri, i64 s, i64 r0, i64 n_positions,
                              i64* lo_out, i64* hi_out) noexcept nogil:
    """The usual quad at corners s .. s+3, cut (c, c+1, c+2) or (c+1, c+2, c+3) (its first
    triangle at row r0): its diagonal as lo < hi; how many (0 when it names one position
    twice), -1 when a position is out of range, -2 when the quad is not cut that way."""
    cdef i64 k = tri[3 * r0] - s, p, q
    if not ((k == 0 or k == 1) and tri[3 * r0 + 1] == s + k + 1 and tri[3 * r0 + 2] == s + k + 2):
        return -2
    p = cp[s + k]
    q = cp[s + k + 2]
    if p < 0 or p >= n_positions or q < 0 or q >= n_positions:
        return -1
    lo_out[0] = min(p, q)
    hi_out[0] = max(p, q)
    return p != q


cdef struct Clashes:
    # the faces and their triangles (checked by diagonal_clashes), and the tables being built
    const i64* cp
    const i64* fs
    const i64* ts
    const i64* tri
    i64 nf, n_positions
    i64* first      # first[lo]: -1 no diagonal at lo; hi >= 0 the only one (lo, hi); -2 - hi the
                    # first of several, the others in `more`
    i64* dlo        # one face's diagonals (scratch, maxd each)
    i64* dhi
    PairSet more
    PairSet clash   # the pairs found clashing


cdef inline int note_diagonal(Clashes* c, i64 lo, i64 hi) noexcept nogil:
    """Diagonal (lo, hi) into the table; a pair seen before into the clashes. 0, or 2 out of
    memory."""
    cdef i64 v = c.first[lo]
    cdef int added
    if v == -1:
        c.first[lo] = hi
        return 0
    if v == hi or v == -2 - hi:
        added = 1
    else:
        if v >= 0:
            c.first[lo] = -2 - v
        added = pairset_add(&c.more, lo, hi)
    if added == 1:
        added = pairset_add(&c.clash, lo, hi)
    return 2 if added < 0 else 0


cdef int index_diagonals(Clashes* c) noexcept nogil:
    """Every polygon's diagonals into the table by position (c.first, c.more), pairs used twice
    into c.clash. 0, 1 a bad corner or position, 2 out of memory."""
    cdef i64 f, d, j, nd, k
    cdef int error
    for k in range(c.n_positions):
        c.first[k] = -1
    for f in range(c.nf):
        d = c.fs[f + 1] - c.fs[f]
        if d < 4:
            continue
        nd = quad_diagonal(c.cp, c.tri, c.fs[f], c.ts[f], c.n_positions, c.dlo, c.dhi) \
            if d == 4 else -2
        if nd == -2:
            nd = face_diagonals(c.cp, c.tri, c.fs[f], d, c.ts[f], c.n_positions, c.dlo, c.dhi)
        if nd < 0:
            return 1
        for j in range(nd):
            error = note_diagonal(c, c.dlo[j], c.dhi[j])
            if error:
                return error
    return 0


cdef int side_clashes(Clashes* c) noexcept nogil:
    """Every face side that joins the positions of a diagonal into c.clash. 0, 1 a position out
    of range, 2 out of memory."""
    cdef i64 f, d, j, p, q, lo, hi, v
    for f in range(c.nf):
        d = c.fs[f + 1] - c.fs[f]
        for j in range(d):
            p = c.cp[c.fs[f] + j]
            q = c.cp[c.fs[f] + j + 1] if j + 1 < d else c.cp[c.fs[f]]
            if p < 0 or p >= c.n_positions or q < 0 or q >= c.n_positions:
                return 1
            lo = min(p, q)
            hi = max(p, q)
            v = c.first[lo]
            if v == -1 or lo == hi:
                continue
            if v == hi or v == -2 - hi or (v < -1 and pairset_has(&c.more, lo, hi)):
                if pairset_add(&c.clash, lo, hi) < 0:
                    return 2
    return 0


cdef inline i64 put_use(i64* out, i64 total, i64 lo, i64 hi, i64 f, i64 kind) noexcept nogil:
    if out != NULL:
        out[4 * total] = lo
        out[4 * total + 1] = hi
        out[4 * total + 2] = f
        out[4 * total + 3] = kind
    return total + 1


cdef i64 list_uses(Clashes* c, i64* out) noexcept nogil:
    """Every use of a clashing pair as rows (lo, hi, face, kind) into out (NULL: only counted);
    how many (every position was checked by the passes before)."""
    cdef i64 f, d, j, nd, p, q, total = 0
    for f in range(c.nf):
        d = c.fs[f + 1] - c.fs[f]
        if d > 3:
            nd = face_diagonals(c.cp, c.tri, c.fs[f], d, c.ts[f], c.n_positions, c.dlo, c.dhi)
            for j in range(nd):
                if pairset_has(&c.clash, c.dlo[j], c.dhi[j]):
                    total = put_use(out, total, c.dlo[j], c.dhi[j], f, 0)
        for j in range(d):
            p = c.cp[c.fs[f] + j]
            q = c.cp[c.fs[f] + j + 1] if j + 1 < d else c.cp[c.fs[f]]
            if p != q and pairset_has(&c.clash, min(p, q), max(p, q)):
                total = put_use(out, total, min(p, q), max(p, q), f, 1)
    return total


cdef i64 check_faces(const i64[::1] fs, const i64[::1] ts, i64 nc, i64 nt) except -1:
    """diagonal_clashes' checks of face_start and tri_start (ValueError); the largest face."""
    cdef i64 f, d, nf = fs.shape[0] - 1, maxd = 3
    if nf and (fs[0] != 0 or fs[nf] != nc or ts[0] != 0 or ts[nf] != nt):
        raise ValueError("diagonal_clashes: face_start / tri_start do not span the arrays")
    for f in range(nf):
        d = fs[f + 1] - fs[f]
        if d < 3 or ts[f + 1] - ts[f] != d - 2:
            raise ValueError("diagonal_clashes: face_start / tri_start disagree")
        if d > maxd:
            maxd = d
    return maxd


def diagonal_clashes(corner_position, face_start, tri_start, corners, i64 n_positions):
    """Where a polygon diagonal joins two positions that another face side or diagonal also joins.

        corner_position int64 (C,)      position of each corner
        face_start      int64 (F + 1,)  CSR offsets of the faces' corners
        tri_start       int64 (F + 1,)  face f's triangles are rows tri_start[f]:tri_start[f+1] of
                                        `corners` (deg - 2 of them, a triangulation of the face)
        corners         int64 (T, 3)    corner ids of every triangle
        returns         int64 (K, 4)    rows (lo, hi, face, kind), one per use of a clashing pair of
                                        positions lo < hi: kind 0 a diagonal of `face`, 1 a side of
                                        `face`; every pair listed is used by a diagonal and by at
                                        least one other diagonal or side

    A diagonal is a triangle side joining two corners that are not neighbours in their face (a
    quad's is read from its first triangle). Sides and diagonals naming one position twice join
    nothing. Cost: one pass over the diagonals into a table by position (the first diagonal of
    each smaller position in an array, the rest in a hash set), one over the face sides; only when
    something clashes, one more over both to list the uses.
    """
    cdef const i64[::1] cp = np.ascontiguousarray(corner_position, dtype=np.int64)
    cdef const i64[::1] fs = np.ascontiguousarray(face_start, dtype=np.int64)
    cdef const i64[::1] ts = np.ascontiguousarray(tri_start, dtype=np.int64)
    cdef const i64[:, ::1] tri = np.ascontiguousarray(corners, dtype=np.int64)
    cdef i64 nf = fs.shape[0] - 1, nc = cp.shape[0], nt = tri.shape[0], maxd
    if nf < 0 or ts.shape[0] != nf + 1 or tri.shape[1] != 3 or n_positions < 0:
        raise ValueError("diagonal_clashes: bad shapes")
    maxd = check_faces(fs, ts, nc, nt)
    if maxd == 3:
        return np.zeros((0, 4), dtype=np.int64)
    cdef Clashes c
    cdef int error = 0
    cdef i64 total
    cdef i64[::1] ov
    c.cp, c.fs, c.ts = &cp[0] if nc else NULL, &fs[0], &ts[0]
    c.tri = &tri[0, 0] if nt else NULL
    c.nf, c.n_positions = nf, n_positions
    c.first = <i64*>malloc(max(n_positions, 1) * sizeof(i64))
    c.dlo = <i64*>malloc(2 * maxd * sizeof(i64))
    c.dhi = c.dlo + maxd
    c.more.lo = c.more.hi = c.clash.lo = c.clash.hi = NULL
    try:
        if c.first == NULL or c.dlo == NULL or pairset_init(&c.more, 64) < 0 \
                or pairset_init(&c.clash, 64) < 0:
            raise MemoryError()
        with nogil:
            error = index_diagonals(&c)
            if not error:
                error = side_clashes(&c)
        if error == 1:
            raise ValueError("diagonal_clashes: a triangle names a corner outside its face, or a "
                             "corner position is out of range")
        if error == 2:
            raise MemoryError()
        if c.clash.size == 0:
            return np.zeros((0, 4), dtype=np.int64)
        # only when something clashes: list every use of the clashing pairs (count, then fill)
        with nogil:
            total = list_uses(&c, NULL)
        out = np.empty((total, 4), dtype=np.int64)
        ov = out.reshape(-1)
        if total:
            with nogil:
                list_uses(&c, &ov[0])
        return out
    finally:
        free(c.first)
        free(c.dlo)
        pairset_free(&c.more)
        pairset_free(&c.clash)
