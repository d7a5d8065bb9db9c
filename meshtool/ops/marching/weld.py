"""Welding the vertices that marching cubes puts on grid points, and assembling the triangle mesh.

    SNAP    a vertex this close (fraction of its edge) to a grid point is on it
    NUDGE   fraction of an edge by which a vertex that cannot be welded leaves its grid point
    weld(positions, triangles, weld_vertex, weld_key, nudged) -> (positions, triangles)
    triangle_mesh(positions, triangles) -> Mesh

Non-manifold edges are found by meshtool.core.topology (EdgeTopology), repeated triangles by
meshtool.core.rows (unique_rows): the one owner of each.
"""

from __future__ import annotations

import numpy as np

from ...core.rows import unique_rows
from ...core.topology import EdgeTopology
from ...mesh import Mesh

SNAP = 1e-10
NUDGE = 1e-6


def weld(positions, triangles, weld_vertex, weld_key, nudged):
    """Vertices that landed on a grid point: merge those on the same point, drop collapsed triangles.

    weld_vertex  int64 (W,)     vertices on a grid point
    weld_key     int64 (W,)     the flat index of that grid point
    nudged       float64 (W, 3) where each goes if its point cannot be welded

    Merging the vertices around a grid point P contracts the little cap of surface around P (the
    limit of the field with P's value just above iso) to the point. Where that contraction would
    make an edge shared by more than two triangles or two triangles on the same three vertices (the
    cap was not a disk: the surface touches itself at P), P's vertices are not merged but nudged
    NUDGE of an edge away from P along their edges instead, which keeps the perturbed field's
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
    vertices, local = np.unique(triangles, return_inverse=True)   # a small mesh of just these
    local = local.reshape(-1, 3)
    topology = EdgeTopology(Mesh.from_triangles(np.zeros((len(vertices), 3)), local))
    bad_edges = topology.edges[topology.nonmanifold_edges()]
    inverse, first = unique_rows(np.sort(local, axis=1).astype(np.float64))
    repeated = np.bincount(inverse, minlength=len(first))[inverse] > 1
    touched = point_of[vertices[np.concatenate([bad_edges.ravel(), local[repeated].ravel()])]]
    return np.unique(touched[touched >= 0])


def triangle_mesh(positions, triangles) -> Mesh:
    """A Mesh of the triangles (T, 3) over positions (V, 3), no other attributes; the arrays are
    used as they are (Mesh.from_triangles would copy the triangles once more)."""
    nf, nc = len(triangles), 3 * len(triangles)
    return Mesh(positions=np.ascontiguousarray(positions, dtype=np.float64),
                face_start=np.arange(0, nc + 1, 3, dtype=np.int64),
                corner_position=np.ascontiguousarray(triangles, dtype=np.int64).reshape(-1),
                corner_texcoord=np.full(nc, -1, np.int64), corner_normal=np.full(nc, -1, np.int64),
                face_object=np.full(nf, -1, np.int32), face_group=np.full(nf, -1, np.int32),
                face_material=np.full(nf, -1, np.int32), face_smoothing=np.zeros(nf, np.int32))
