"""Marching cubes and marching squares: the iso-surface (iso-line) of a sampled scalar field.

Axis convention: volume[i, j, k] is the value at origin + (i, j, k) * spacing = (x, y, z); an
image[i, j] is the value at origin + (i, j) * spacing = (x, y) (z = 0, or origin's third number).

    marching_cubes(volume, iso, spacing, origin) -> Mesh    triangles, indexed, oriented outward
    marching_squares(image, iso, spacing, origin) -> Mesh   'l' polylines, closed loops closed
    marching_cubes_slabs(shape, planes, ...) -> Mesh         the same, fed slab by slab (implicit)

Definitions shared by both:
- A grid point is *inside* when its value is < iso, else outside (a value exactly equal to iso is
  outside). Triangles face outward (toward values >= iso); contour lines run with the inside on
  their left (counter-clockwise around an inside region, seen from +z).
- One vertex on each grid edge whose ends are inside and outside, at the linear interpolation of the
  two values; cells share those vertices (global edge numbering), so the output is indexed and
  watertight wherever the surface closes inside the box.
- A cell face with alternating corners (inside, outside, inside, outside) is ambiguous; it is
  resolved by the asymptotic decider on that face (the sign of the bilinear interpolant at its
  saddle point, computed from the face's own four values in a fixed order), so the two cells that
  share the face always make the same choice: no cracks. Inside a cell every closed curve of face
  segments becomes one polygon (a disk), triangulated with diagonals that never lie in a cell face.
- Configurations whose face segments agree with the classic case table (Lorensen & Cline, as
  tabulated by P. Bourke and used by libigl and VTK) use that table's triangles, so on fields
  without ambiguous faces the output equals theirs triangle for triangle.
- A cell whose face decisions make a loop that winds around the cell (every triangulation of it
  would need a diagonal lying in a cell face; the configurations MC33 resolves with an inner
  vertex) gets one extra vertex, at the mean of the loop's vertices, and the loop is fanned around
  it. Smooth fields rarely have such cells; white noise has them in about 2% of its cells.
- A vertex that lands on a grid point (a value equal to iso, or within 1e-10 of an edge from it)
  is put exactly there and welded with the other vertices on that point; triangles that collapse
  are dropped, so no triangle has zero area and no two vertices coincide. Where welding would make
  an edge non-manifold (the surface touches itself at that point), the point's vertices are instead
  nudged 1e-6 of an edge away from it along their edges.

The work is vectorized over slabs of planes along the first axis (contiguous in memory, about a
million cells each), so temporaries stay proportional to a slab, not to the grid; inside a slab all
arrays are addressed by the flat index of a grid point, so neighbours are shifted 1-D slices.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import InputError, warn
from ..mesh import Mesh

_SNAP = 1e-10  # a vertex this close (fraction of its edge) to a grid point is on it
_NUDGE = 1e-6  # fraction of an edge by which a vertex that cannot be welded leaves its grid point

# ---------------------------------------------------------------------------------------------
# the cell: corners, edges, faces
#
# corner c (0..7) sits at offset (c & 1, c >> 1 & 1, c >> 2 & 1) = (dx, dy, dz); its bit in the
# case index is 1 << c. Edge e (0..11): 4 edges along x (0-3), 4 along y (4-7), 4 along z (8-11),
# each group ordered by its lower corner.

_CORNER_T = [(c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8)]
_CORNER = np.array(_CORNER_T, dtype=np.int64)
_EDGE_CORNERS = [(c, c | (1 << axis)) for axis in range(3) for c in range(8) if not (c >> axis) & 1]
_EDGE_AXIS = np.array([axis for axis in range(3) for _ in range(4)], dtype=np.int64)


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
            edges = [_EDGE_CORNERS.index(tuple(sorted((ring[q], ring[(q + 1) % 4])))) for q in range(4)]
            faces.append((axis, side, ring, edges))
    return faces


_FACES = _faces()

# The classic table: for each case (bit c set = corner c inside), its triangles as triples of edge
# numbers (hex digits, in the numbering above), oriented outward. It is the table of Lorensen &
# Cline as published by Paul Bourke (public domain) and used by libigl and VTK, re-expressed in
# this module's corner and edge numbering (tests/test_marching.py checks it against both).
# On its own it is not crack-free: its complementary cases resolve an ambiguous face the opposite
# way from their base cases. It is used only where it agrees with the face decisions below.
_CLASSIC = [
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
    return [tuple((_CORNER_T[a][d] + _CORNER_T[b][d]) / 2.0 for d in range(3)) for a, b in _EDGE_CORNERS]


_MID = _segment_points()


def _face_segments(case: int, decisions: dict[int, bool]) -> list[tuple[int, int]]:
    """Directed segments (edge, edge) on the 6 faces, inside on the left seen from outside the cell.

    decisions[f] (for an ambiguous face f): True when the face's saddle is inside, so its two
    inside corners are connected and the segments cut off the two outside corners.
    """
    inside = [(case >> c) & 1 == 1 for c in range(8)]
    segments = []
    for f, (axis, side, ring, edges) in enumerate(_FACES):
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
            r = [_CORNER_T[ref][k] - p[k] for k in range(3)]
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
    for f, (_, _, _, edges) in enumerate(_FACES):
        for e in edges:
            out[e].add(f)
    return [frozenset(s) for s in out]


_EDGE_FACES = _edge_faces()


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
        if _EDGE_FACES[loop[a]] & _EDGE_FACES[loop[b]]:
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


def _ambiguous_faces(case: int) -> list[int]:
    inside = [(case >> c) & 1 for c in range(8)]
    out = []
    for f, (_, _, ring, _) in enumerate(_FACES):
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
    segments = _face_segments(case, decisions)
    classic = [tuple(int(ch, 16) for ch in t) for t in _CLASSIC[case].split()]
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
        faces = _ambiguous_faces(case)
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
# marching cubes over slabs


def _check_grid_args(shape, spacing, origin, ndim):
    spacing = np.asarray(spacing, dtype=np.float64).ravel()
    origin = np.asarray(origin, dtype=np.float64).ravel()
    if spacing.shape != (ndim,) and not (ndim == 2 and spacing.shape == (3,)):
        raise InputError(f"spacing needs {ndim} numbers, got {len(spacing)}")
    if origin.shape != (ndim,) and not (ndim == 2 and origin.shape == (3,)):
        raise InputError(f"origin needs {ndim} numbers, got {len(origin)}")
    if not (np.isfinite(spacing).all() and (spacing > 0).all()):
        raise InputError(f"spacing must be positive and finite, got {','.join(map(repr, spacing.tolist()))}")
    if not np.isfinite(origin).all():
        raise InputError("origin must be finite")
    if any(n < 2 for n in shape):
        raise InputError(f"the grid needs at least 2 points along every axis, has shape {tuple(shape)}")
    return spacing, origin


class _SlabMarcher:
    """Marching cubes over a grid of shape (nx, ny, nz), fed planes i0..i1 at a time.

    Vertex numbering (so slabs agree on shared vertices without a global edge array): the block of
    plane i (its y- then z-edges that cross) comes before the block of layer i (the x-edges from
    plane i to i + 1), then plane i + 1, and so on; each crossing edge's id is its block's start
    plus its rank in the block (C order). A slab owns its planes i0..i1-1 and its layers; it knows
    the ids of plane i1 (its block starts where the slab's own vertices end) but leaves that plane's
    positions to the next slab, except for the last slab.
    """

    def __init__(self, shape, iso, spacing, origin):
        self.nx, self.ny, self.nz = shape
        self.iso = float(iso)
        self.spacing = spacing
        self.origin = origin
        self.tables = cube_tables()
        self.offset = 0
        self.positions = []
        self.triangles = []
        self.weld_vertex = []
        self.weld_key = []
        self.weld_nudged = []
        self.centre_loops = []   # (n, 12) global vertex ids (-1 padding) of each extra vertex's loop
        self.n_centre = 0
        self.low, self.high = np.inf, -np.inf   # the field's range, said when nothing is found
        ny, nz = self.ny, self.nz
        plane = ny * nz
        # Every array of a slab is addressed by the flat index i * ny * nz + j * nz + k of a grid
        # point (an edge by its lower end, a cell by its lower corner), so shifted 1-D slices do the
        # neighbour arithmetic; rows that wrap around (j = ny - 1 or k = nz - 1) are dropped.
        # The edge-id maps of the three axes lie one after the other: axis a from a * (slab points).
        self.corner_step = np.array([dx * plane + dy * nz + dz for dx, dy, dz in _CORNER_T], dtype=np.int64)
        self.edge_local = np.array([self.corner_step[a] for a, _ in _EDGE_CORNERS], dtype=np.int64)

    def add_slab(self, i0: int, values: np.ndarray):
        """values: float64 (S + 1, ny, nz), the planes i0 .. i0 + S."""
        iso = self.iso
        ny, nz = self.ny, self.nz
        plane = ny * nz
        S = values.shape[0] - 1
        last = i0 + S == self.nx - 1
        vflat = values.reshape(-1)
        n_points = len(vflat)
        self.low, self.high = min(self.low, float(vflat.min())), max(self.high, float(vflat.max()))
        inside = (vflat < iso).view(np.uint8)

        # --- crossing edges, per axis, by the flat index of their lower end
        flats = []
        for axis, step in enumerate((plane, nz, 1)):
            flat = np.flatnonzero(inside[:-step] != inside[step:])
            if axis == 1:
                flat = flat[(flat // nz) % ny != ny - 1]
            elif axis == 2:
                flat = flat[flat % nz != nz - 1]
            flats.append(flat)
        bounds = np.arange(S + 2, dtype=np.int64) * plane   # plane p is [bounds[p], bounds[p + 1])
        counts = [np.diff(np.searchsorted(flat, bounds)) for flat in flats]   # (S + 1,) each
        count_a, count_b, count_c = counts
        block = count_a + count_b + count_c
        start_plane = self.offset + np.concatenate(([0], np.cumsum(block)[:-1]))
        start_layer = start_plane + count_b + count_c
        n_owned = int(start_plane[S] - self.offset + (count_b[S] + count_c[S] if last else 0))

        edge_id = np.empty(3 * n_points, dtype=np.int64)   # read only where an edge crosses
        ids = [_ranked_ids(flats[0], count_a, start_layer),
               _ranked_ids(flats[1], count_b, start_plane),
               _ranked_ids(flats[2], count_c, start_plane + count_b)]
        for axis in range(3):
            edge_id[axis * n_points + flats[axis]] = ids[axis]

        # --- positions of the vertices this slab owns
        positions = np.empty((n_owned, 3), dtype=np.float64)
        for axis, step in enumerate((plane, nz, 1)):
            own = len(flats[axis]) - (0 if (last or axis == 0) else int(counts[axis][S]))
            if own == 0:
                continue
            low = flats[axis][:own]
            vid = ids[axis][:own]
            v0 = vflat[low]
            v1 = vflat[low + step]
            t = (iso - v0) / (v1 - v0)
            i, r = np.divmod(low, plane)
            j, k = np.divmod(r, nz)
            grid = (i + i0, j, k)
            pos = np.empty((own, 3), dtype=np.float64)
            for d in range(3):
                pos[:, d] = self.origin[d] + grid[d] * self.spacing[d]
            low_coord = pos[:, axis].copy()
            pos[:, axis] = self.origin[axis] + (grid[axis] + t) * self.spacing[axis]
            high_coord = self.origin[axis] + (grid[axis] + 1) * self.spacing[axis]
            # a vertex on a grid point (t == 0 or 1, within _SNAP of it, or rounded there):
            # put it exactly there and weld it to the other vertices on that point
            on_high = (pos[:, axis] == high_coord) | (t >= 1.0 - _SNAP)
            hit = on_high | (pos[:, axis] == low_coord) | (t <= _SNAP)
            if hit.any():
                up = on_high[hit]
                gi = grid[0][hit] + (axis == 0) * up
                gj = grid[1][hit] + (axis == 1) * up
                gk = grid[2][hit] + (axis == 2) * up
                snapped = pos[hit]
                snapped[:, axis] = np.where(up, high_coord[hit], low_coord[hit])
                pos[hit] = snapped
                # where the vertex goes if it is not welded: a hair inside its edge
                nudged = snapped.copy()
                nudged[:, axis] = np.where(up, high_coord[hit] - _NUDGE * self.spacing[axis],
                                           low_coord[hit] + _NUDGE * self.spacing[axis])
                self.weld_vertex.append(vid[hit])
                self.weld_key.append((gi * self.ny + gj) * self.nz + gk)
                self.weld_nudged.append(nudged)
            positions[vid - self.offset] = pos
        self.positions.append(positions)
        self.offset += n_owned

        # --- cells: case index (bit c = corner c inside), active cells, configuration
        n_cells = S * plane
        c1 = inside[:n_cells] | (inside[plane: plane + n_cells] << 1)     # corners dx = 0, 1
        c2 = c1[:-nz] | (c1[nz:] << 2)                                     # dy = 0, 1
        case = c2[:-1] | (c2[1:] << 4)                                     # dz = 0, 1
        active = np.flatnonzero(np.add(case, 1, dtype=np.uint8) > 1)       # not 0, not 255
        active = active[((active // nz) % ny != ny - 1) & (active % nz != nz - 1)]
        if len(active) == 0:
            return
        case = case[active].astype(np.int64)
        amb_mask, amb_rank, cfg_base, cfg_ntri, cfg_tris, cfg_ncentre, cfg_centre = self.tables
        cfg = cfg_base[case]
        amb = np.flatnonzero(amb_mask[case])
        if len(amb):
            cfg[amb] += _decide_faces(vflat, active[amb], case[amb], iso, self.corner_step, amb_mask,
                                      amb_rank)

        # --- triangles: cell corner flat index + the edge's local offset, in its axis's map
        edge_base = self.edge_local + _EDGE_AXIS * n_points            # (12,)
        ntri = cfg_ntri[cfg]
        cell = np.repeat(np.arange(len(cfg)), ntri)
        local = np.arange(len(cell)) - np.repeat(np.cumsum(ntri) - ntri, ntri)
        edges = cfg_tris[cfg[cell], local].astype(np.int64)   # (T, 3)
        is_centre = edges >= 12
        has_centre = bool(is_centre.any())
        edges_c = np.where(is_centre, 0, edges) if has_centre else edges
        tris = edge_id[active[cell][:, None] + edge_base[edges_c]]
        if has_centre:
            # extra vertices get negative placeholder ids, numbered after all edge vertices at the end
            ncentre = cfg_ncentre[cfg]
            ccell = np.repeat(np.arange(len(cfg)), ncentre)
            cslot = np.arange(len(ccell)) - np.repeat(np.cumsum(ncentre) - ncentre, ncentre)
            first = self.n_centre + np.cumsum(ncentre) - ncentre       # per cell
            tris[is_centre] = -1 - (first[cell[:, None]] + edges - 12)[is_centre]
            loop_edges = cfg_centre[cfg[ccell], cslot].astype(np.int64)  # (n, 12)
            valid = loop_edges >= 0
            le = np.where(valid, loop_edges, 0)
            loop_ids = edge_id[active[ccell][:, None] + edge_base[le]]
            self.centre_loops.append(np.where(valid, loop_ids, -1))
            self.n_centre += len(ccell)
        self.triangles.append(tris)

    def finish(self) -> Mesh:
        positions = _concat(self.positions, (0, 3), np.float64)
        triangles = _concat(self.triangles, (0, 3), np.int64)
        n_edge_vertices = len(positions)
        if self.n_centre:
            loops = np.concatenate(self.centre_loops)
            valid = loops >= 0
            summed = np.einsum("nk,nkd->nd", valid.astype(np.float64), positions[np.where(valid, loops, 0)])
            centres = summed / valid.sum(axis=1)[:, None]
            positions = np.concatenate([positions, centres])
            neg = triangles < 0
            triangles[neg] = n_edge_vertices + (-1 - triangles[neg])
        if self.weld_vertex:
            positions, triangles = _weld(positions, triangles, np.concatenate(self.weld_vertex),
                                         np.concatenate(self.weld_key), np.concatenate(self.weld_nudged))
        return _triangle_mesh(positions, triangles)


def _concat(parts, empty_shape, dtype):
    if not parts:
        return np.zeros(empty_shape, dtype=dtype)
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _ranked_ids(flat, counts, starts):
    """ids of crossing edges: their block's start plus their rank within the block."""
    if len(flat) == 0:
        return np.zeros(0, dtype=np.int64)
    before = np.cumsum(counts) - counts
    return np.arange(len(flat), dtype=np.int64) + np.repeat(starts - before, counts)


def _decide_faces(vflat, corner, case, iso, corner_step, amb_mask, amb_rank):
    """Configuration offsets of cells with ambiguous faces, by the asymptotic decider.

    corner: flat value index of each cell's lower corner. For a face with corner values (relative
    to iso) f00, f10, f11, f01 in the fixed ring order of _FACES, the bilinear interpolant's saddle
    value is (f00 f11 - f10 f01) / (f00 + f11 - f10 - f01); its sign says whether the inside
    corners are connected across the face. The denominator's sign is known from which diagonal is
    inside, so only the numerator is computed, and from the face's own values in the same order
    in both cells that share it.
    """
    extra = np.zeros(len(case), dtype=np.int64)
    for f, (_, _, ring, _) in enumerate(_FACES):
        on = np.flatnonzero((amb_mask[case] >> f) & 1)
        if len(on) == 0:
            continue
        b = corner[on]
        f00, f10, f11, f01 = (vflat[b + corner_step[c]] - iso for c in ring)
        numerator = f00 * f11 - f10 * f01
        diagonal_inside = f00 < 0  # corners 00 and 11 inside: denominator < 0
        saddle_inside = np.where(diagonal_inside, numerator > 0, numerator < 0)
        extra[on] += saddle_inside.astype(np.int64) << amb_rank[case[on], f]
    return extra




def _weld(positions, triangles, weld_vertex, weld_key, nudged):
    """Vertices that landed on a grid point: merge those on the same point, drop collapsed triangles.

    Merging the vertices around a grid point P contracts the little cap of surface around P (the
    limit of the field with P's value just above iso) to the point. Where that contraction would
    make an edge shared by more than two triangles or two triangles on the same three vertices (the
    cap was not a disk: the surface touches itself at P), P's vertices are not merged but nudged
    _NUDGE of an edge away from P along their edges instead, which keeps the perturbed field's
    (manifold) topology with triangles of small but nonzero area. Unused vertices are removed.
    """
    n = len(positions)
    order = np.lexsort((weld_vertex, weld_key))
    key, vert, nudged = weld_key[order], weld_vertex[order], nudged[order]
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    group = np.cumsum(first) - 1                      # grid point of each candidate vertex
    representative = vert[first][group]
    merge = np.ones(int(group[-1]) + 1, dtype=bool)   # per grid point: merge (True) or nudge
    while True:
        remap = np.arange(n, dtype=np.int64)
        m = merge[group]
        remap[vert[m]] = representative[m]
        merged = remap[triangles]
        a, b, c = merged.T
        merged = merged[(a != b) & (b != c) & (c != a)]
        point_of = np.full(n, -1, dtype=np.int64)
        point_of[representative[m]] = group[m]
        bad_points = _bad_weld_points(merged, point_of)
        if len(bad_points) == 0 or not merge[bad_points].any():
            break
        merge[bad_points] = False
    positions = positions.copy()
    positions[vert[~merge[group]]] = nudged[~merge[group]]
    used = np.zeros(n, dtype=bool)
    used[merged.ravel()] = True
    new_index = np.cumsum(used) - 1
    return positions[used], new_index[merged]


def _bad_weld_points(triangles, point_of):
    """Grid points (ids from point_of, -1 for other vertices) next to a non-manifold edge or a
    repeated vertex triple. Only triangles touching a merged point can be affected."""
    triangles = triangles[(point_of[triangles] >= 0).any(axis=1)]
    if len(triangles) == 0:
        return np.zeros(0, dtype=np.int64)
    n = np.int64(len(point_of))
    a, b, c = triangles.T
    edge_key = np.concatenate([np.minimum(a, b) * n + np.maximum(a, b),
                               np.minimum(b, c) * n + np.maximum(b, c),
                               np.minimum(c, a) * n + np.maximum(c, a)])
    keys, count = np.unique(edge_key, return_counts=True)
    bad = keys[count > 2]
    s = np.sort(triangles, axis=1)
    _, inv, count = np.unique(s, axis=0, return_inverse=True, return_counts=True)
    bad_faces = s[count[inv.ravel()] > 1]
    touched = point_of[np.concatenate([bad // n, bad % n, bad_faces.ravel()])]
    return np.unique(touched[touched >= 0])


def _triangle_mesh(positions, triangles) -> Mesh:
    nf, nc = len(triangles), 3 * len(triangles)
    return Mesh(positions=np.ascontiguousarray(positions, dtype=np.float64),
                face_start=np.arange(0, nc + 1, 3, dtype=np.int64),
                corner_position=np.ascontiguousarray(triangles, dtype=np.int64).reshape(-1),
                corner_texcoord=np.full(nc, -1, np.int64), corner_normal=np.full(nc, -1, np.int64),
                face_object=np.full(nf, -1, np.int32), face_group=np.full(nf, -1, np.int32),
                face_material=np.full(nf, -1, np.int32), face_smoothing=np.zeros(nf, np.int32))


def slab_planes(shape) -> int:
    """Planes per slab: about a million cells, at least one plane."""
    ny, nz = shape[1], shape[2]
    return max(1, min(shape[0] - 1, (1 << 20) // max(1, ny * nz)))


def empty_result_message(what: str, low: float, high: float, iso: float, hint: str | None = None) -> str:
    """Why marching found no `what` ('triangles', 'lines'): the field's range on the grid against
    iso, and what to try (`hint` replaces the advice when iso is outside the range)."""
    where = (f"the field is {low:.6g} everywhere on the grid" if low == high
             else f"the field ranges from {low:.6g} to {high:.6g} on the grid")
    if iso <= low:
        side = f"iso {iso:.6g} is not above any of it, so nothing is inside (inside: value < iso)"
    elif iso > high:
        side = f"iso {iso:.6g} is above all of it, so everything is inside (inside: value < iso)"
    else:
        return f"no {what}: {where}, and iso {iso:.6g} lies within that range, but every piece was degenerate"
    if low == 0 and high == 1:
        advice = "it looks like a 0/1 mask: use --iso 0.5"
    elif hint:
        advice = hint
    elif low < high:
        advice = f"choose an --iso between {low:.6g} and {high:.6g} (e.g. {(low + high) / 2:.6g})"
    else:
        advice = "a constant field has none at any iso"
    return f"no {what}: {where}, and {side}; {advice}"


def marching_cubes_slabs(shape, planes, iso=0.0, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
                         slab=None, empty_hint=None) -> Mesh:
    """Marching cubes of a field given by planes(i0, i1) -> float64 (i1 - i0 + 1, ny, nz).

    shape  (nx, ny, nz) grid points; planes is called with consecutive ranges sharing one plane.
    A result without triangles warns with the field's range (empty_result_message(..., empty_hint)).
    """
    shape = tuple(int(n) for n in shape)
    spacing, origin = _check_grid_args(shape, spacing, origin, 3)
    marcher = _SlabMarcher(shape, iso, spacing, origin)
    step = slab or slab_planes(shape)
    for i0 in range(0, shape[0] - 1, step):
        i1 = min(i0 + step, shape[0] - 1)
        marcher.add_slab(i0, planes(i0, i1))
    mesh = marcher.finish()
    if mesh.n_faces == 0:
        warn(empty_result_message("triangles", marcher.low, marcher.high, float(iso), empty_hint))
    return mesh


def marching_cubes(volume, iso=0.0, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)) -> Mesh:
    """The iso-surface of a sampled scalar field as an indexed triangle mesh.

    volume   (nx, ny, nz) float array; volume[i, j, k] is the value at origin + (i, j, k) * spacing
    iso      float, the surface's value; a point is inside when its value is < iso
    spacing  (3,) positive grid step along x, y, z
    origin   (3,) position of volume[0, 0, 0]
    returns  Mesh of triangles facing outward (toward values >= iso), one vertex per grid edge
             that crosses iso (plus, rarely, one extra vertex in a cell whose face decisions make a
             loop that winds around it), watertight where the surface closes inside the grid;
             no triangles at all: a warning with the field's range (see empty_result_message)
    """
    volume = np.asarray(volume)
    if volume.ndim != 3:
        raise InputError(f"marching cubes needs a 3D array, got {volume.ndim} dimension(s)")
    if not (np.issubdtype(volume.dtype, np.floating) or np.issubdtype(volume.dtype, np.integer)
            or volume.dtype == bool):
        raise InputError(f"the volume must hold numbers, has dtype {volume.dtype}")
    iso = float(iso)
    if not np.isfinite(iso):
        raise InputError("iso must be finite")

    def planes(i0, i1):
        block = np.asarray(volume[i0: i1 + 1], dtype=np.float64)
        _check_finite(block, i0)
        return block

    return marching_cubes_slabs(volume.shape, planes, iso, spacing, origin)


def _check_finite(block, i0, where=None):
    """InputError naming the first grid point whose value is nan or infinite (interpolating it would
    give nonsense, and nan compares as neither inside nor outside)."""
    finite = np.isfinite(block)
    if not finite.all():
        bad = np.argwhere(~finite)[0]
        index = (int(bad[0]) + i0, *map(int, bad[1:]))
        at = where(index) if where else f"[{', '.join(map(str, index))}]"
        more = int((~finite).sum()) - 1
        also = f" (and at {more} more grid point(s) of planes {i0}..{i0 + len(block) - 1})" if more else ""
        raise InputError(f"the field is not finite ({block[tuple(bad)]}) at {at}{also}")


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


def marching_squares(image, iso=0.0, spacing=(1.0, 1.0), origin=(0.0, 0.0)) -> Mesh:
    """The iso-lines of a sampled 2D field as OBJ polylines ('l' elements).

    image    (ni, nj) array; image[i, j] is the value at origin + (i, j) * spacing = (x, y)
    iso      float; a point is inside when its value is < iso
    spacing  (2,) or (3,) grid step (a third number is ignored)
    origin   (2,) or (3,) position of image[0, 0]; a third number is the lines' z (else 0)
    returns  Mesh with no faces and one line per contour: open lines run from the image border to
             the border, closed loops repeat their first vertex at the end; the inside is on the
             left of every line (closed loops around an inside region run counter-clockwise seen
             from +z). Ambiguous (saddle) cells are resolved by the bilinear interpolant's saddle.
             No lines at all: a warning with the field's range (see empty_result_message).
    """
    image = np.asarray(image)
    if image.ndim != 2:
        raise InputError(f"marching squares needs a 2D array, got {image.ndim} dimension(s)")
    if not (np.issubdtype(image.dtype, np.floating) or np.issubdtype(image.dtype, np.integer)
            or image.dtype == bool):
        raise InputError(f"the image must hold numbers, has dtype {image.dtype}")
    spacing, origin = _check_grid_args(image.shape, spacing, origin, 2)
    iso = float(iso)
    if not np.isfinite(iso):
        raise InputError("iso must be finite")
    values = np.asarray(image, dtype=np.float64)
    _check_finite(values, 0)
    ni, nj = values.shape
    inside = values < iso
    cross_a = inside[:-1] != inside[1:]        # (ni - 1, nj)
    cross_b = inside[:, :-1] != inside[:, 1:]  # (ni, nj - 1)
    size_a = cross_a.size
    flat_a, flat_b = np.flatnonzero(cross_a), np.flatnonzero(cross_b)
    edge_id = np.empty(size_a + cross_b.size, dtype=np.int64)
    edge_id[flat_a] = np.arange(len(flat_a))
    edge_id[size_a + flat_b] = len(flat_a) + np.arange(len(flat_b))
    z = origin[2] if len(origin) == 3 else 0.0
    positions = np.empty((len(flat_a) + len(flat_b), 3))
    positions[:, 2] = z
    vflat = values.reshape(-1)
    for axis, flat, low, step, start in ((0, flat_a, flat_a, nj, 0),
                                         (1, flat_b, flat_b + flat_b // (nj - 1), 1, len(flat_a))):
        v0, v1 = vflat[low], vflat[low + step]
        t = (iso - v0) / (v1 - v0)
        i, j = np.divmod(low, nj)
        grid = [i.astype(np.float64), j.astype(np.float64)]
        grid[axis] = grid[axis] + t
        rows = slice(start, start + len(flat))
        positions[rows, 0] = origin[0] + grid[0] * spacing[0]
        positions[rows, 1] = origin[1] + grid[1] * spacing[1]

    u8 = inside.view(np.uint8)
    c1 = u8[:-1] | (u8[1:] << 1)
    case = c1[:, :-1] | (c1[:, 1:] << 2)   # (ni - 1, nj - 1)
    case = case.reshape(-1)
    active = np.flatnonzero((case != 0) & (case != 15))
    case = case[active].astype(np.int64)
    ci, cj = np.divmod(active, nj - 1)
    config = case * 2
    ambiguous = np.flatnonzero((case == 6) | (case == 9))
    if len(ambiguous):
        b = ci[ambiguous] * nj + cj[ambiguous]
        f00, f10, f11, f01 = (vflat[b + off] - iso for off in (0, nj, nj + 1, 1))
        numerator = f00 * f11 - f10 * f01
        saddle_inside = np.where(f00 < 0, numerator > 0, numerator < 0)
        config[ambiguous] += saddle_inside
    seg_count, seg_edges = square_tables()
    nseg = seg_count[config]
    cell = np.repeat(np.arange(len(config)), nseg)
    local = np.arange(len(cell)) - np.repeat(np.cumsum(nseg) - nseg, nseg)
    edges = seg_edges[config[cell], local].astype(np.int64)   # (M, 2)
    # where each cell edge sits in edge_id
    base_a = ci[cell] * nj + cj[cell]
    base_b = size_a + ci[cell] * (nj - 1) + cj[cell]
    offset = np.array([0, 1, 0, nj - 1])
    is_a = edges < 2
    flat = np.where(is_a, base_a[:, None], base_b[:, None]) + offset[edges]
    segments = edge_id[flat]
    line_start, line_position = chain_segments(segments, len(positions))
    nl = len(line_start) - 1
    if nl == 0:
        warn(empty_result_message("lines", float(values.min()), float(values.max()), iso))
    return Mesh(positions=positions, line_start=line_start, line_position=line_position,
                line_texcoord=np.full(len(line_position), -1, np.int64),
                line_object=np.full(nl, -1, np.int32), line_group=np.full(nl, -1, np.int32),
                line_material=np.full(nl, -1, np.int32))


def chain_segments(segments, n_vertices):
    """Join directed segments (M, 2), each vertex the start of at most one and the end of at most
    one, into polylines: (line_start (L + 1,), line_position) CSR, closed loops ending where they
    began. Vectorized list ranking (pointer jumping), O(M log M).

    Order: open lines first by their first vertex, then loops by their smallest vertex (where each
    loop starts).
    """
    if len(segments) == 0:
        return np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    src, dst = segments[:, 0], segments[:, 1]
    prev = np.arange(n_vertices, dtype=np.int64)
    prev[dst] = src
    used = np.zeros(n_vertices, dtype=bool)
    used[src] = used[dst] = True
    is_head = used & (prev == np.arange(n_vertices))
    # smallest vertex over each vertex's predecessors (all of a loop after enough doublings)
    jump = prev.copy()
    smallest = np.arange(n_vertices, dtype=np.int64)
    steps = 1
    while steps < n_vertices:
        smallest = np.minimum(smallest, smallest[jump])
        jump = jump[jump]
        steps *= 2
    in_loop = used & ~is_head[jump]
    loop_head = in_loop & (smallest == np.arange(n_vertices))
    prev[loop_head] = np.flatnonzero(loop_head)   # cut each loop at its smallest vertex
    # distance from the head
    jump = prev.copy()
    dist = (prev != np.arange(n_vertices)).astype(np.int64)
    steps = 1
    while steps < n_vertices:
        dist = dist + dist[jump]
        jump = jump[jump]
        steps *= 2
    head = jump
    vertices = np.flatnonzero(used)
    loop_of = in_loop[vertices]
    order = np.lexsort((dist[vertices], head[vertices], loop_of))
    ordered = vertices[order]
    heads = head[ordered]
    new_line = np.ones(len(ordered), dtype=bool)
    new_line[1:] = heads[1:] != heads[:-1]
    starts = np.flatnonzero(new_line)
    lengths = np.diff(np.append(starts, len(ordered)))
    closed = in_loop[ordered[starts]]
    # a closed loop repeats its head at the end
    extra = closed.astype(np.int64)
    out_lengths = lengths + extra
    line_start = np.zeros(len(starts) + 1, dtype=np.int64)
    np.cumsum(out_lengths, out=line_start[1:])
    line_position = np.empty(int(line_start[-1]), dtype=np.int64)
    within = np.arange(len(ordered)) - np.repeat(starts, lengths)
    line_position[np.repeat(line_start[:-1], lengths) + within] = ordered
    line_position[line_start[1:][closed] - 1] = ordered[starts[closed]]
    return line_start, line_position
