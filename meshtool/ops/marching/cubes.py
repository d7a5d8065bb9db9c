"""Marching cubes over slabs of planes (see meshtool.ops.marching for the definitions).

    marching_cubes(volume, iso, spacing, origin) -> Mesh
    marching_cubes_slabs(shape, planes, iso, spacing, origin, slab, empty_hint) -> Mesh
    slab_planes(shape) -> int     planes per slab (about a million cells)

The work is vectorized over slabs of planes along the first axis (contiguous in memory), so
temporaries stay proportional to a slab, not to the grid; inside a slab all arrays are addressed by
the flat index of a grid point, so neighbours are shifted 1-D slices.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError, warn
from ...mesh import Mesh
from .grid import check_finite, check_grid_args, check_iso, empty_result_message
from .tables import CORNER_T, EDGE_AXIS, EDGE_CORNERS, FACES, cube_tables
from .weld import NUDGE, SNAP, triangle_mesh, weld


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
        self.corner_step = np.array([dx * plane + dy * nz + dz for dx, dy, dz in CORNER_T], dtype=np.int64)
        self.edge_local = np.array([self.corner_step[a] for a, _ in EDGE_CORNERS], dtype=np.int64)

    def add_slab(self, i0: int, values: np.ndarray):
        """values: float64 (S + 1, ny, nz), the planes i0 .. i0 + S."""
        S = values.shape[0] - 1
        last = i0 + S == self.nx - 1
        vflat = values.reshape(-1)
        self.low, self.high = min(self.low, float(vflat.min())), max(self.high, float(vflat.max()))
        inside = (vflat < self.iso).view(np.uint8)
        flats, counts, ids, n_owned = self._crossing_edges(inside, S, last)
        edge_id = np.empty(3 * len(vflat), dtype=np.int64)   # read only where an edge crosses
        for axis in range(3):
            edge_id[axis * len(vflat) + flats[axis]] = ids[axis]
        self._place_vertices(i0, vflat, flats, counts, ids, n_owned, S, last)
        active, cfg = self._cell_configurations(vflat, inside, S)
        if len(active):
            self._add_triangles(edge_id, active, cfg, len(vflat))

    def _crossing_edges(self, inside, S, last):
        """(flats, counts, ids, n_owned): per axis the flat index of each crossing edge's lower end,
        the crossings per plane (S + 1,), their vertex ids; how many vertices this slab owns."""
        ny, nz = self.ny, self.nz
        plane = ny * nz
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
        ids = [_ranked_ids(flats[0], count_a, start_layer),
               _ranked_ids(flats[1], count_b, start_plane),
               _ranked_ids(flats[2], count_c, start_plane + count_b)]
        return flats, counts, ids, n_owned

    def _place_vertices(self, i0, vflat, flats, counts, ids, n_owned, S, last):
        """Positions of the vertices this slab owns (interpolated on their edges), appended."""
        plane = self.ny * self.nz
        positions = np.empty((n_owned, 3), dtype=np.float64)
        for axis, step in enumerate((plane, self.nz, 1)):
            own = len(flats[axis]) - (0 if (last or axis == 0) else int(counts[axis][S]))
            if own == 0:
                continue
            low = flats[axis][:own]
            vid = ids[axis][:own]
            v0 = vflat[low]
            v1 = vflat[low + step]
            t = (self.iso - v0) / (v1 - v0)
            i, r = np.divmod(low, plane)
            j, k = np.divmod(r, self.nz)
            grid = (i + i0, j, k)
            pos = np.empty((own, 3), dtype=np.float64)
            for d in range(3):
                pos[:, d] = self.origin[d] + grid[d] * self.spacing[d]
            low_coord = pos[:, axis].copy()
            pos[:, axis] = self.origin[axis] + (grid[axis] + t) * self.spacing[axis]
            high_coord = self.origin[axis] + (grid[axis] + 1) * self.spacing[axis]
            self._snap(axis, grid, t, pos, low_coord, high_coord, vid)
            positions[vid - self.offset] = pos
        self.positions.append(positions)
        self.offset += n_owned

    def _snap(self, axis, grid, t, pos, low_coord, high_coord, vid):
        """A vertex on a grid point (t == 0 or 1, within SNAP of it, or rounded there): put it
        exactly there (in pos) and record it for welding with the other vertices on that point."""
        on_high = (pos[:, axis] == high_coord) | (t >= 1.0 - SNAP)
        hit = on_high | (pos[:, axis] == low_coord) | (t <= SNAP)
        if not hit.any():
            return
        up = on_high[hit]
        gi = grid[0][hit] + (axis == 0) * up
        gj = grid[1][hit] + (axis == 1) * up
        gk = grid[2][hit] + (axis == 2) * up
        snapped = pos[hit]
        snapped[:, axis] = np.where(up, high_coord[hit], low_coord[hit])
        pos[hit] = snapped
        # where the vertex goes if it is not welded: a hair inside its edge
        nudged = snapped.copy()
        nudged[:, axis] = np.where(up, high_coord[hit] - NUDGE * self.spacing[axis],
                                   low_coord[hit] + NUDGE * self.spacing[axis])
        self.weld_vertex.append(vid[hit])
        self.weld_key.append((gi * self.ny + gj) * self.nz + gk)
        self.weld_nudged.append(nudged)

    def _cell_configurations(self, vflat, inside, S):
        """(active cells' flat index, their configuration): case index (bit c = corner c inside),
        offset by the decisions on ambiguous faces."""
        ny, nz = self.ny, self.nz
        plane = ny * nz
        n_cells = S * plane
        c1 = inside[:n_cells] | (inside[plane: plane + n_cells] << 1)     # corners dx = 0, 1
        c2 = c1[:-nz] | (c1[nz:] << 2)                                     # dy = 0, 1
        case = c2[:-1] | (c2[1:] << 4)                                     # dz = 0, 1
        active = np.flatnonzero(np.add(case, 1, dtype=np.uint8) > 1)       # not 0, not 255
        active = active[((active // nz) % ny != ny - 1) & (active % nz != nz - 1)]
        if len(active) == 0:
            return active, active
        case = case[active].astype(np.int64)
        amb_mask, amb_rank, cfg_base = self.tables[:3]
        cfg = cfg_base[case]
        amb = np.flatnonzero(amb_mask[case])
        if len(amb):
            cfg[amb] += _decide_faces(vflat, active[amb], case[amb], self.iso, self.corner_step, amb_mask,
                                      amb_rank)
        return active, cfg

    def _add_triangles(self, edge_id, active, cfg, n_points):
        """Triangles of the active cells: cell corner flat index + the edge's local offset, in its
        axis's map; extra (centre) vertices get negative placeholder ids, numbered at the end."""
        cfg_ntri, cfg_tris, cfg_ncentre, cfg_centre = self.tables[3:]
        edge_base = self.edge_local + EDGE_AXIS * n_points            # (12,)
        ntri = cfg_ntri[cfg]
        cell = np.repeat(np.arange(len(cfg)), ntri)
        local = np.arange(len(cell)) - np.repeat(np.cumsum(ntri) - ntri, ntri)
        edges = cfg_tris[cfg[cell], local].astype(np.int64)   # (T, 3)
        is_centre = edges >= 12
        has_centre = bool(is_centre.any())
        edges_c = np.where(is_centre, 0, edges) if has_centre else edges
        tris = edge_id[active[cell][:, None] + edge_base[edges_c]]
        if has_centre:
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
            positions, triangles = weld(positions, triangles, np.concatenate(self.weld_vertex),
                                        np.concatenate(self.weld_key), np.concatenate(self.weld_nudged))
        return triangle_mesh(positions, triangles)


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
    to iso) f00, f10, f11, f01 in the fixed ring order of FACES, the bilinear interpolant's saddle
    value is (f00 f11 - f10 f01) / (f00 + f11 - f10 - f01); its sign says whether the inside
    corners are connected across the face. The denominator's sign is known from which diagonal is
    inside, so only the numerator is computed, and from the face's own values in the same order
    in both cells that share it.
    """
    extra = np.zeros(len(case), dtype=np.int64)
    for f, (_, _, ring, _) in enumerate(FACES):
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


def slab_planes(shape) -> int:
    """Planes per slab: about a million cells, at least one plane."""
    ny, nz = shape[1], shape[2]
    return max(1, min(shape[0] - 1, (1 << 20) // max(1, ny * nz)))


def marching_cubes_slabs(shape, planes, iso=0.0, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
                         slab=None, empty_hint=None) -> Mesh:
    """Marching cubes of a field given by planes(i0, i1) -> float64 (i1 - i0 + 1, ny, nz).

    shape  (nx, ny, nz) grid points; planes is called with consecutive ranges sharing one plane.
    A result without triangles warns with the field's range (empty_result_message(..., empty_hint)).
    """
    shape = tuple(int(n) for n in shape)
    iso = check_iso(iso)
    spacing, origin = check_grid_args(shape, spacing, origin, 3)
    marcher = _SlabMarcher(shape, iso, spacing, origin)
    step = slab or slab_planes(shape)
    for i0 in range(0, shape[0] - 1, step):
        i1 = min(i0 + step, shape[0] - 1)
        marcher.add_slab(i0, planes(i0, i1))
    mesh = marcher.finish()
    if mesh.n_faces == 0:
        warn(empty_result_message("triangles", marcher.low, marcher.high, iso, empty_hint))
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
    iso = check_iso(iso)

    def planes(i0, i1):
        block = np.asarray(volume[i0: i1 + 1], dtype=np.float64)
        check_finite(block, i0)
        return block

    return marching_cubes_slabs(volume.shape, planes, iso, spacing, origin)
