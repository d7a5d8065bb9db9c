"""The UV half-edge grouping of uv-check: half-edges of UV faces by welded 3D edge and by
(3D edge, UV pair), which gives the UV borders, the seams and the islands (faces joined through a
shared wedge: a corner's welded position and welded UV).

    uv_edge_topology(mesh, uv_all, face_uv, backend="auto") -> UVTopology

Welding (equal rows share an id) is meshtool.core.rows.unique_rows; the connected components of
the numpy path are meshtool.core.topology.connected_labels. The native single pass
(meshtool.ops._uv_topology.uv_edge_topology) and the numpy path give the same result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.native import backend_module
from ...core.rows import unique_rows
from ...core.topology import connected_labels
from ...mesh import Mesh


@dataclass
class UVTopology:
    """Half-edges of UV faces grouped by welded 3D edge and by (3D edge, UV pair).

    he_corner      int64 (H,) the corner owning each half-edge (half-edges of UV faces, real edges);
                   kept as None when that is every corner (the identity, not stored)
    he_interior    bool (H,) another half-edge has the same 3D edge and the same UVs (not a UV border)
    link_a, link_b int64 (L,) faces joined through a shared wedge (numpy path; empty when native)
    seam_he        int64 (Hs,) the half-edges of seam edges; seam_of int64 (Hs,) their seam number
    seam_edges     int64 (S, 2) position indices (sorted) of each seam edge
    seam_length    total 3D length of the seam edges
    """

    corner_of_he: np.ndarray | None  # he_corner, or None for the identity
    he_interior: np.ndarray
    link_a: np.ndarray
    link_b: np.ndarray
    seam_he: np.ndarray
    seam_of: np.ndarray
    seam_edges: np.ndarray
    seam_length: float
    seam_uv_length: np.ndarray  # float64 (Hs,) UV length of each seam half-edge
    n_islands: int = 0
    face_island: np.ndarray | None = None  # int64 (F,) island of each UV face, -1 for the others

    @property
    def seam_count(self) -> int:
        return len(self.seam_edges)

    @property
    def he_corner(self) -> np.ndarray:
        """int64 (H,) the corner owning each half-edge."""
        if self.corner_of_he is None:
            return np.arange(len(self.he_interior), dtype=np.int64)
        return self.corner_of_he

    @property
    def border_corner(self) -> np.ndarray:
        """int64 (B,) corners whose outgoing edge is on an island's UV border."""
        if self.corner_of_he is None:
            return np.flatnonzero(~self.he_interior)
        return self.corner_of_he[~self.he_interior]


def weld_ids(rows: np.ndarray) -> np.ndarray:
    """int64 (N,) an id per row such that exactly equal rows (0.0 == -0.0) share an id."""
    if not len(rows):
        return np.zeros(0, dtype=np.int64)
    return unique_rows(rows)[0]


def uv_edge_topology(mesh: Mesh, uv_all, face_uv, backend: str = "auto") -> UVTopology:
    """Half-edges, seams and islands of the UV faces (face_uv (F,) bool: the faces whose corners
    all have texcoords), by the native single pass or the numpy path."""
    pos_id = weld_ids(mesh.positions)
    uv_id = weld_ids(np.ascontiguousarray(uv_all))
    kernel = backend_module("meshtool.ops._uv_topology", backend)  # None: numpy
    if kernel is None or mesh.n_corners >= 2 ** 31 - 1:  # (the kernel's tables are int32)
        return _uv_edge_topology_numpy(mesh, uv_all, pos_id, uv_id, face_uv)
    he_corner, he_interior, seam_he, seam_of, seam_first, n_islands, face_island = kernel.uv_edge_topology(
        mesh.corner_position, pos_id, mesh.corner_texcoord, uv_id, mesh.face_start,
        np.ascontiguousarray(face_uv, dtype=bool).view(np.uint8))
    return _finish_topology(mesh, uv_all, he_corner, he_interior, seam_he, seam_of, seam_first,
                            np.zeros(0, np.int64), np.zeros(0, np.int64), n_islands, face_island)


def next_corners(mesh: Mesh, corners: np.ndarray) -> np.ndarray:
    """mesh.corner_next()[corners], for a few corners without the whole array."""
    fs = mesh.face_start
    face = np.searchsorted(fs, corners, side="right") - 1  # the last face starting at or before
    nxt = corners + 1
    wrap = nxt == fs[face + 1]
    nxt[wrap] = fs[face[wrap]]
    return nxt


def _finish_topology(mesh, uv_all, he_corner, he_interior, seam_he, seam_of, seam_first,
                     link_a, link_b, n_islands, face_island) -> UVTopology:
    cp, ct = mesh.corner_position, mesh.corner_texcoord
    first_corner = seam_first if he_corner is None else he_corner[seam_first]
    a_pos, b_pos = cp[first_corner], cp[next_corners(mesh, first_corner)]
    d3 = mesh.positions[a_pos] - mesh.positions[b_pos]
    seam_length = float(np.sqrt(np.einsum("ij,ij->i", d3, d3)).sum())
    sc = seam_he if he_corner is None else he_corner[seam_he]
    duv = uv_all[ct[next_corners(mesh, sc)]] - uv_all[ct[sc]]
    return UVTopology(corner_of_he=he_corner, he_interior=he_interior, link_a=link_a, link_b=link_b,
                      seam_he=seam_he, seam_of=seam_of,
                      seam_edges=np.sort(np.stack([a_pos, b_pos], axis=1), axis=1),
                      seam_length=seam_length, seam_uv_length=np.sqrt(np.einsum("ij,ij->i", duv, duv)),
                      n_islands=int(n_islands), face_island=face_island)


def _uv_edge_topology_numpy(mesh, uv_all, pos_id, uv_id, face_uv):
    corner_face, corner_next = mesh.corner_face(), mesh.corner_next()
    corner_uv_face = face_uv[corner_face] if mesh.n_faces else np.zeros(0, bool)
    corners = np.flatnonzero(corner_uv_face)
    nxt = corner_next[corners]
    pa = pos_id[mesh.corner_position[corners]]
    pb = pos_id[mesh.corner_position[nxt]]
    ua = uv_id[mesh.corner_texcoord[corners]]
    ub = uv_id[mesh.corner_texcoord[nxt]]
    real = pa != pb  # a repeated position in one face is no edge
    if not real.all():
        corners, nxt, pa, pb, ua, ub = corners[real], nxt[real], pa[real], pb[real], ua[real], ub[real]
    # undirected: order each half-edge's ends by welded position, its UVs along
    swap = pa > pb
    lo_p, hi_p = np.where(swap, pb, pa), np.where(swap, pa, pb)
    lo_u, hi_u = np.where(swap, ub, ua), np.where(swap, ua, ub)
    # ids are < 2**53, so float64 holds them exactly for the hash table
    edge_id, edge_first = _row_groups(np.stack([lo_p, hi_p], axis=1))
    side_id, side_first = _row_groups(np.stack([lo_p, hi_p, lo_u, hi_u], axis=1))
    # islands: faces join through a shared wedge (welded position and welded UV of a corner)
    uv_corners = np.flatnonzero(corner_uv_face)
    wedge_id, wedge_first = _row_groups(np.stack([pos_id[mesh.corner_position[uv_corners]],
                                                  uv_id[mesh.corner_texcoord[uv_corners]]], axis=1))
    joined = wedge_first[wedge_id] != np.arange(len(uv_corners))
    link_a = corner_face[uv_corners[joined]]
    link_b = corner_face[uv_corners[wedge_first[wedge_id[joined]]]]
    side_count = np.bincount(side_id, minlength=len(side_first))
    interior = side_count[side_id] >= 2
    # a 3D edge is a seam when its sides carry two or more distinct UV pairs
    distinct = np.bincount(edge_id[side_first], minlength=len(edge_first))
    seam_edge = distinct >= 2
    seam_number = np.cumsum(seam_edge) - 1
    seam_he = np.flatnonzero(seam_edge[edge_id])
    seam_of = seam_number[edge_id[seam_he]]
    nf = mesh.n_faces
    face_uv = np.zeros(nf, dtype=bool)
    face_uv[corner_face[corner_uv_face]] = True
    n_islands, face_island = _islands(nf, face_uv, link_a, link_b)
    return _finish_topology(mesh, uv_all, corners, interior, seam_he, seam_of,
                            edge_first[seam_edge], link_a, link_b, n_islands, face_island)


def _row_groups(rows: np.ndarray):
    """(id (N,), first (U,)) of equal integer rows, ids in first-occurrence order."""
    return unique_rows(np.ascontiguousarray(rows, dtype=np.float64))


def _islands(nf: int, face_uv: np.ndarray, link_a: np.ndarray, link_b: np.ndarray):
    """(count, face_island (F,)) islands numbered by their first face; -1 for non-UV faces."""
    face_island = np.full(nf, -1, dtype=np.int64)
    if not face_uv.any():
        return 0, face_island
    # each component's label is its smallest face, a UV face (only UV faces are linked), so the
    # sorted distinct labels are the islands in the order of their first face
    uv_faces = np.flatnonzero(face_uv)
    roots, rank = np.unique(connected_labels(nf, link_a, link_b)[uv_faces], return_inverse=True)
    face_island[uv_faces] = rank.ravel()
    return len(roots), face_island
