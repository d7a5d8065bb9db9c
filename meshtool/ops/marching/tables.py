"""The case tables of marching cubes and marching squares, built once per process from the cell's
geometry (see meshtool.ops.marching for the definitions they implement).

    cube_tables()    -> (amb_mask, amb_rank, cfg_base, cfg_ntri, cfg_tris, cfg_ncentre, cfg_centre)
    square_tables()  -> (seg_count, seg_edges)
    configuration_triangles(case, decisions) -> (triangles, centre_loops)   one cube configuration

The cell numbering (CORNER, EDGE_CORNERS, EDGE_AXIS, FACES, EDGE_FACES) and the classic table
(CLASSIC) are exported for the marcher and the tests.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

# ---------------------------------------------------------------------------------------------
# the cell: corners, edges, faces
#
# corner c (0..7) sits at offset (c & 1, c >> 1 & 1, c >> 2 & 1) = (dx, dy, dz); its bit in the
# case index is 1 << c. Edge e (0..11): 4 edges along x (0-3), 4 along y (4-7), 4 along z (8-11),
# each group ordered by its lower corner.

CORNER_T = [(c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8)]
CORNER = np.array(CORNER_T, dtype=np.int64)
EDGE_CORNERS = [(c, c | (1 << axis)) for axis in range(3) for c in range(8) if not (c >> axis) & 1]
EDGE_AXIS = np.array([axis for axis in range(3) for _ in range(4)], dtype=np.int64)


def _faces():
    """[(axis, side, corners in cyclic order, edges in cyclic order)] for the 6 cell faces."""
    faces = []
    for axis in range(3):
        b, c = [a for a in range(3) if a != axis]
        for side in range(2):
            ring = []
            for ub, uc in ((0, 0), (1, 0), (1, 1), (0, 1)):  # fixed order: the decider depends on it
                offset = [0, 0, 0]
                offset[axis], offset[b], offset[c] = side, ub, uc
                ring.append(offset[0] + 2 * offset[1] + 4 * offset[2])
            edges = [EDGE_CORNERS.index(tuple(sorted((ring[q], ring[(q + 1) % 4])))) for q in range(4)]
            faces.append((axis, side, ring, edges))
    return faces


FACES = _faces()

# The classic table: for each case (bit c set = corner c inside), its triangles as triples of edge
# numbers (hex digits, in the numbering above), oriented outward. It is the table of Lorensen &
# Cline as published by Paul Bourke (public domain) and used by libigl and VTK, re-expressed in
# this module's corner and edge numbering (tests/test_marching.py checks it against both).
# On its own it is not crack-free: its complementary cases resolve an ambiguous face the opposite
# way from their base cases. It is used only where it agrees with the face decisions below.
CLASSIC = [
    '', '048', '095', '485 589', '1a4', '01a 0a8', '094 195 1a9 49a', '1a5 5a9 89a', '15b',
    '058 148 18b 5b8', '091 19b', '148 18b 89b', '45b 4ba', '05b 0b8 8ba', '094 49a 9ba',
    '89b 8ba', '286', '042 246', '085 256 295 586', '256 295 465', '124 1a2 284 2a6',
    '012 1a2 2a6', '084 1a5 296 5a9 69a', '195 1a9 29a 2a6', '15b 286', '05b 0b2 14b 2b6 46b',
    '061 086 16b 296 69b', '146 169 19b 296', '245 25b 284 2a6 2ba', '052 25a 2a6 5ba',
    '084 296 69a 9ba', '29a 2a6 9ba', '279', '047 079 278 487', '027 075', '278 475 487',
    '1a4 279', '017 079 1a7 278 7a8', '02a 0a4 1a5 27a 5a7', '175 187 1a8 278', '127 159 17b 192',
    '059 14b 278 47b 487', '021 127 17b', '147 17b 248 274', '245 259 27b 2a4 2ba',
    '059 27b 2b8 8ba', '027 07a 0a4 7ba', '278 7b8 8ba', '679 698', '049 467 479', '065 086 567',
    '467 475', '167 179 184 198 1a6', '019 169 1a6 679', '084 165 1a6 567', '1a5 567 5a6',
    '159 167 17b 186 198', '059 14b 467 47b', '081 17b 187 678', '147 17b 467', '458 598 67b 6ba',
    '059 67a 7ba', '084 67a 7ba', '67a 7ba', '36a', '036 04a 068 0a3', '095 36a',
    '34a 354 368 389 395', '136 164', '013 036 068', '094 139 195 369 496', '135 368 385 589',
    '15a 35b 365 56a', '058 14a 36b 568 5b6', '061 096 16a 36b 69b', '14a 368 38b 89b',
    '36b 456 5b6', '058 36b 568 5b6', '064 09b 0b6 36b', '36b 68b 89b', '283 38a', '032 043 34a',
    '085 253 295 35a 58a', '293 34a 394 495', '128 132 184', '012 132', '084 129 132 195',
    '125 132 295', '15a 253 285 35b 58a', '032 053 14a 35b', '081 18a 29b 2b3', '14a 29b 2b3',
    '283 35b 385 458', '032 05b 0b3', '084 29b 2b3', '29b 2b3', '269 379 39a 6a9',
    '037 043 079 268 34a', '02a 0a5 26a 37a 5a7', '268 37a 475 4a7', '139 194 269 379 496',
    '013 037 079 268', '024 137 175 264', '135 268 375', '159 19a 26a 2a9 37b', '059 14a 268 37b',
    '021 126 16a 37b', '14a 268 37b', '269 37b 456 596', '059 268 37b', '024 264 37b', '268 37b',
    '379 39a 8a9', '037 043 079 34a', '075 08a 0a7 37a', '34a 374 475', '137 178 184 798',
    '013 039 379', '084 135 375', '135 375', '159 19a 37b 8a9', '059 14a 37b', '08a 0a1 37b',
    '14a 37b', '37b 458 598', '059 37b', '084 37b', '37b', '3b7', '048 3b7', '03b 073 097 0b5',
    '348 354 389 397 3b5', '1b4 347 3a4 4b7', '017 078 1b7 3a7 7a8', '03a 093 0a4 1b5 397',
    '1b5 3a7 7a9 89a', '153 357', '058 148 183 387 578', '031 093 397', '148 173 187 789',
    '347 3a4 457', '057 07a 0a8 3a7', '034 073 097 3a4', '397 3a9 89a', '28b 2b7 3b6 6b8',
    '04b 0b2 2b7 3b6 46b', '065 086 297 356 3b5', '297 356 3b5 465', '174 1b7 247 284 3a6',
    '012 1b2 2b7 3a6', '084 1b5 297 3a6', '1b5 297 3a6', '158 183 287 386 578', '057 072 143 346',
    '031 083 297 386', '146 163 297', '247 284 3a6 457', '057 072 3a6', '084 297 3a6', '297 3a6',
    '23b 2b9', '049 234 248 3b4 4b9', '023 03b 0b5', '238 358 3b5 485', '1b4 234 249 3a4 4b9',
    '019 1b9 23a 2a8', '023 03a 0a4 1b5', '1b5 238 3a8', '123 152 259', '059 123 142 248',
    '021 123', '123 148 182', '239 349 3a4 459', '059 238 3a8', '023 034 3a4', '238 3a8',
    '3b6 6b8 8b9', '046 06b 0b9 3b6', '085 3b6 56b 586', '3b6 465 56b', '1b4 3a6 4b8 8b9',
    '019 1b9 3a6', '084 1b5 3a6', '1b5 3a6', '153 358 386 598', '059 146 163', '031 063 086',
    '146 163', '3a6 458 598', '059 3a6', '084 3a6', '3a6', '6a7 7ab', '04a 068 076 0ab 0b7',
    '06a 076 097 0ab 0b5', '4ab 4b5 687 789', '174 1b7 476', '018 178 1b7 687', '074 097 1b5 476',
    '1b5 689 697', '15a 56a 576', '058 14a 568 576', '091 16a 196 697', '14a 689 697', '457 476',
    '056 068 576', '094 476 497', '689 697', '287 78b 8ab', '04a 072 0a7 7ab', '085 297 58b 8ab',
    '297 4ab 4b5', '174 1b7 247 284', '012 172 1b7', '084 1b5 297', '1b5 297', '157 178 18a 287',
    '057 072 14a', '08a 0a1 297', '14a 297', '287 457 478', '057 072', '084 297', '297',
    '26a 2a9 9ab', '04a 0a9 268 9ab', '025 26a 2a5 5ab', '268 4ab 4b5', '164 196 1b9 269',
    '019 1b9 268', '024 1b5 264', '1b5 268', '159 19a 26a 2a9', '059 14a 268', '021 12a 26a',
    '14a 268', '259 265 456', '059 268', '024 264', '268', '8ab 8b9', '049 4a9 9ab', '08b 0b5 8ab',
    '4ab 4b5', '184 1b8 8b9', '019 1b9', '084 1b5', '1b5', '15a 59a 8a9', '059 14a', '08a 0a1',
    '14a', '458 598', '059', '084', '',
]


def _segment_points():
    """12 edge midpoints (tuples), used to orient face segments and to choose diagonals."""
    return [tuple((CORNER_T[a][d] + CORNER_T[b][d]) / 2.0 for d in range(3)) for a, b in EDGE_CORNERS]


_MID = _segment_points()


def face_segments(case: int, decisions: dict[int, bool]) -> list[tuple[int, int]]:
    """Directed segments (edge, edge) on the 6 faces, inside on the left seen from outside the cell.

    decisions[f] (for an ambiguous face f): True when the face's saddle is inside, so its two
    inside corners are connected and the segments cut off the two outside corners.
    """
    inside = [(case >> c) & 1 == 1 for c in range(8)]
    segments = []
    for f, (axis, side, ring, edges) in enumerate(FACES):
        normal = [0.0, 0.0, 0.0]
        normal[axis] = 1.0 if side else -1.0
        crossing = [q for q in range(4) if inside[ring[q]] != inside[ring[(q + 1) % 4]]]
        pairs = []  # (edge, edge, reference corner, sign): the reference corner lies on the +sign side
        if len(crossing) == 2:
            q0, q1 = crossing
            ref = next(ring[q] for q in range(4) if inside[ring[q]])
            pairs.append((edges[q0], edges[q1], ref, 1.0))
        elif len(crossing) == 4:
            cut_inside = not decisions[f]  # the corners cut off are the inside ones unless connected
            for q in range(4):
                corner = ring[q]
                if inside[corner] == cut_inside:
                    # the two face edges at this corner: edges[q - 1] and edges[q]
                    pairs.append((edges[(q - 1) % 4], edges[q], corner, 1.0 if inside[corner] else -1.0))
        for e0, e1, ref, sign in pairs:
            p, q = _MID[e0], _MID[e1]
            d = [q[k] - p[k] for k in range(3)]
            r = [CORNER_T[ref][k] - p[k] for k in range(3)]
            side_of_ref = _dot(_cross(d, normal), r)
            if sign * side_of_ref < 0:
                e0, e1 = e1, e0
            segments.append((e0, e1))
    return segments


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _edge_faces():
    """(12,) frozenset of the face numbers each edge lies on."""
    out = [set() for _ in range(12)]
    for f, (_, _, _, edges) in enumerate(FACES):
        for e in edges:
            out[e].add(f)
    return [frozenset(s) for s in out]


EDGE_FACES = _edge_faces()


def _triangulate_loop(loop: list[int]) -> list[tuple[int, int, int]] | None:
    """Triangles of one closed loop of edge vertices (keeping its direction), or None.

    Diagonals between two vertices on a common cell face are forbidden (they would lie in the face,
    where the neighbouring cell could use the same pair); among the rest, the shortest total
    diagonal length wins (dynamic programming over the polygon's triangulations). None when every
    triangulation needs such a diagonal (a loop that winds around the cell, which only mixed face
    decisions make): the caller then fans the loop around an extra vertex.
    """
    k = len(loop)
    if k == 3:
        return [tuple(loop)]
    bad = 1e6

    def cost(a, b):
        if (b - a) % k in (1, k - 1):
            return 0.0
        if EDGE_FACES[loop[a]] & EDGE_FACES[loop[b]]:
            return bad
        p, q = _MID[loop[a]], _MID[loop[b]]
        return ((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2) ** 0.5

    best = {}
    split = {}
    for length in range(2, k):
        for a in range(0, k - length):
            b = a + length
            if length == 2:
                best[a, b] = cost(a, b)
                split[a, b] = a + 1
                continue
            options = [(best.get((a, m), 0.0) + best.get((m, b), 0.0) + cost(a, b), m)
                       for m in range(a + 1, b)]
            best[a, b], split[a, b] = min(options)
    if best[0, k - 1] >= bad:
        return None

    triangles = []

    def emit(a, b):
        if b - a < 2:
            return
        m = split[a, b]
        triangles.append((loop[a], loop[m], loop[b]))
        emit(a, m)
        emit(m, b)

    emit(0, k - 1)
    return triangles


def _loops(segments):
    nxt = dict(segments)
    if len(nxt) != len(segments) or set(nxt) != set(nxt.values()):
        raise AssertionError("face segments do not form closed loops")
    loops, seen = [], set()
    for start in sorted(nxt):
        if start in seen:
            continue
        loop, e = [], start
        while e not in seen:
            seen.add(e)
            loop.append(e)
            e = nxt[e]
        loops.append(loop)
    return loops


def _boundary(triangles):
    """Directed edges of a triangle set that are not cancelled by their reverse."""
    directed = [(t[q], t[(q + 1) % 3]) for t in triangles for q in range(3)]
    s = set(directed)
    return sorted(d for d in directed if (d[1], d[0]) not in s)


def ambiguous_faces(case: int) -> list[int]:
    inside = [(case >> c) & 1 for c in range(8)]
    out = []
    for f, (_, _, ring, _) in enumerate(FACES):
        s = [inside[c] for c in ring]
        if s[0] == s[2] and s[1] == s[3] and s[0] != s[1]:
            out.append(f)
    return out


def configuration_triangles(case: int, decisions: dict[int, bool]):
    """(triangles, centre_loops) of one cell configuration.

    triangles     edge triples oriented outward; a number 12 + s stands for the extra vertex of
                  centre loop s (placed at the mean of that loop's edge vertices)
    centre_loops  the loops (lists of edges) that needed an extra vertex
    """
    segments = face_segments(case, decisions)
    classic = [tuple(int(ch, 16) for ch in t) for t in CLASSIC[case].split()]
    if _boundary(classic) == sorted(segments):
        return classic, []
    triangles, centre_loops = [], []
    for loop in _loops(segments):
        tris = _triangulate_loop(loop)
        if tris is None:
            centre = 12 + len(centre_loops)
            centre_loops.append(loop)
            tris = [(loop[q], loop[(q + 1) % len(loop)], centre) for q in range(len(loop))]
        triangles.extend(tris)
    return triangles, centre_loops


@lru_cache(maxsize=1)
def cube_tables():
    """The case tables, built once per process.

    amb_mask   uint8 (256,)    bit f set when face f is ambiguous in that case
    amb_rank   int64 (256, 6)  the bit of face f in the configuration offset
    cfg_base   int64 (256,)    first configuration of each case (2^ambiguous faces of them)
    cfg_ntri   int64 (C,)      triangles per configuration
    cfg_tris   int8  (C, T, 3) their edges (-1 padding; 12 + s: extra vertex s of the cell)
    cfg_ncentre int64 (C,)     extra vertices per configuration (0 for nearly all)
    cfg_centre int8  (C, 2, 12) the edges whose vertices' mean places each extra vertex (-1 padding)
    """
    amb_mask = np.zeros(256, dtype=np.uint8)
    amb_rank = np.zeros((256, 6), dtype=np.int64)
    cfg_base = np.zeros(256, dtype=np.int64)
    all_tris, all_centres = [], []
    for case in range(256):
        faces = ambiguous_faces(case)
        cfg_base[case] = len(all_tris)
        for r, f in enumerate(faces):
            amb_mask[case] |= 1 << f
            amb_rank[case, f] = r
        for bits in range(1 << len(faces)):
            decisions = {f: bool((bits >> r) & 1) for r, f in enumerate(faces)}
            tris, centres = configuration_triangles(case, decisions)
            all_tris.append(tris)
            all_centres.append(centres)
    width = max(len(t) for t in all_tris)
    cfg_ntri = np.array([len(t) for t in all_tris], dtype=np.int64)
    cfg_tris = np.full((len(all_tris), width, 3), -1, dtype=np.int8)
    for i, tris in enumerate(all_tris):
        if tris:
            cfg_tris[i, : len(tris)] = tris
    n_centre_max = max(len(c) for c in all_centres)
    cfg_ncentre = np.array([len(c) for c in all_centres], dtype=np.int64)
    cfg_centre = np.full((len(all_tris), max(n_centre_max, 1), 12), -1, dtype=np.int8)
    for i, centres in enumerate(all_centres):
        for s, loop in enumerate(centres):
            cfg_centre[i, s, : len(loop)] = loop
    return amb_mask, amb_rank, cfg_base, cfg_ntri, cfg_tris, cfg_ncentre, cfg_centre



# ---------------------------------------------------------------------------------------------
# marching squares
#
# image corner (di, dj) has bit di + 2 dj; cell edges: 0 along i at dj = 0, 1 along i at dj = 1,
# 2 along j at di = 0, 3 along j at di = 1. The corner ring (00, 10, 11, 01) is the same as a
# cube face's, so a 2D slice of a volume gets the same decisions as marching cubes makes there.

_SQ_CORNER = np.array([(0, 0), (1, 0), (0, 1), (1, 1)], dtype=np.float64)
_SQ_EDGE_CORNERS = [(0, 1), (2, 3), (0, 2), (1, 3)]
_SQ_RING = [0, 1, 3, 2]
_SQ_RING_EDGES = [0, 3, 1, 2]  # edge between ring[q] and ring[q + 1]


@lru_cache(maxsize=1)
def square_tables():
    """seg_count int64 (32,), seg_edges int8 (32, 2, 2): for case * 2 + saddle_inside, the directed
    segments (edge, edge) with the inside on their left."""
    mid = np.array([(_SQ_CORNER[a] + _SQ_CORNER[b]) / 2 for a, b in _SQ_EDGE_CORNERS])
    seg_count = np.zeros(32, dtype=np.int64)
    seg_edges = np.full((32, 2, 2), -1, dtype=np.int8)
    for case in range(16):
        inside = [(case >> c) & 1 == 1 for c in range(4)]
        crossing = [q for q in range(4) if inside[_SQ_RING[q]] != inside[_SQ_RING[(q + 1) % 4]]]
        for saddle_inside in (0, 1):
            pairs = []
            if len(crossing) == 2:
                ref = next(c for c in range(4) if inside[c])
                pairs.append((_SQ_RING_EDGES[crossing[0]], _SQ_RING_EDGES[crossing[1]], ref, 1.0))
            elif len(crossing) == 4:
                cut_inside = not saddle_inside
                for q in range(4):
                    corner = _SQ_RING[q]
                    if inside[corner] == cut_inside:
                        pairs.append((_SQ_RING_EDGES[(q - 1) % 4], _SQ_RING_EDGES[q], corner,
                                      1.0 if inside[corner] else -1.0))
            for n, (e0, e1, ref, sign) in enumerate(pairs):
                d, r = mid[e1] - mid[e0], _SQ_CORNER[ref] - mid[e0]
                if sign * (d[0] * r[1] - d[1] * r[0]) < 0:  # the inside must be on the left
                    e0, e1 = e1, e0
                seg_edges[case * 2 + saddle_inside, n] = (e0, e1)
            seg_count[case * 2 + saddle_inside] = len(pairs)
    return seg_count, seg_edges

