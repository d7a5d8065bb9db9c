"""Sharp-edge fans in whole-array numpy, on core.topology's edge and wedge topology.

    sharp_edges(geom, topo, crease, smoothing_groups) -> EdgeSplit: which edges corners link across
    corner_fans_numpy(geom, crease, smoothing_groups) -> Fans: labels (C,), orphans, edge counts

The definition (the native kernel, ops/normals/_normals.pyx, computes the same vertex by vertex):
- An edge links the corners of its two faces at each of its ends when it is manifold (exactly two
  face sides, of two different faces: a face meeting itself folds back) and not sharp. Sharp: the
  two faces' unit normals differ by more than the crease (never for a degenerate face: it has no
  direction), or (smoothing groups) they are in different groups or one is `s off` (group 0).
  Boundary and non-manifold edges never link. A face repeating a position (v, v) has no edge
  there: its two corners at v are one wedge.
- Corners of degenerate faces link only among themselves. Where such a corner touches a proper
  fan across a linking edge it adopts that fan (the lowest-numbered one if several) instead of
  joining it, so a zero-area sliver never glues two fans together; a group of degenerate
  corners touching no proper fan is an orphan fan (it gets its vertex's normal).
- Fans are numbered by their smallest corner; the fans of corners at one position are numbered
  in corner order, proper ones first (as the kernel numbers them vertex by vertex).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.geometry import FaceGeometry
from ...core.topology import EdgeTopology, connected_labels
from .geometry import smoothing_groups_of


@dataclass
class EdgeSplit:
    link: np.ndarray         # bool (E,) corners link across the edge (manifold, not sharp, not mixed)
    mixed: np.ndarray        # bool (E,) crossable, between a degenerate and a proper face: adoption
    sharp_edges: int
    boundary_edges: int
    nonmanifold_edges: int


@dataclass
class Fans:
    n_fans: int
    fan: np.ndarray          # int64 (C,) in [0, n_fans)
    orphan: np.ndarray       # bool (n_fans,) a fan of degenerate corners only
    stats: dict              # sharp_edges, boundary_edges, nonmanifold_edges


def sharp_edges(geom: FaceGeometry, topo: EdgeTopology, crease: float, smoothing_groups: bool) -> EdgeSplit:
    """Which edges the corners link across (see the module docstring), and the edge counts."""
    edges = topo.edges
    count = topo.edge_face_count
    proper_edge = edges[:, 0] != edges[:, 1]  # (v, v) is no edge
    edge, h1, h2 = topo.manifold_sides
    keep = proper_edge[edge]
    edge, h1, h2 = edge[keep], h1[keep], h2[keep]
    cf = geom.corner_face
    f1, f2 = cf[h1], cf[h2]
    sharp = f1 == f2  # a face meeting itself along an edge folds back
    deg1, deg2 = geom.degenerate[f1], geom.degenerate[f2]
    if crease < 180.0:
        dot = geom.ux[f1] * geom.ux[f2] + geom.uy[f1] * geom.uy[f2] + geom.uz[f1] * geom.uz[f2]
        sharp |= (dot < np.cos(np.radians(crease))) & ~deg1 & ~deg2
    groups = smoothing_groups_of(geom.mesh) if smoothing_groups else None
    if groups is not None:
        g1, g2 = groups[f1], groups[f2]
        sharp |= (g1 != g2) | (g1 == 0)  # `s off` (0) is flat: every edge of it is sharp
    link = np.zeros(len(edges), dtype=bool)
    mixed = np.zeros(len(edges), dtype=bool)
    link[edge[~sharp & (deg1 == deg2)]] = True
    mixed[edge[~sharp & (deg1 != deg2)]] = True
    return EdgeSplit(link, mixed, int(sharp.sum()), int(((count == 1) & proper_edge).sum()),
                     int(((count > 2) & proper_edge).sum()))


def corner_fans_numpy(geom: FaceGeometry, crease: float, smoothing_groups: bool) -> Fans:
    """The fans of every corner (module docstring), numbered by their smallest corner."""
    mesh = geom.mesh
    nc = mesh.n_corners
    if nc == 0:
        return Fans(0, np.zeros(0, np.int64), np.zeros(0, bool),
                    {"sharp_edges": 0, "boundary_edges": 0, "nonmanifold_edges": 0})
    topo = EdgeTopology(mesh)
    split = sharp_edges(geom, topo, crease, smoothing_groups)
    a, b = topo.wedge_links(split.link)
    repeated = np.flatnonzero(topo.degenerate_half_edges)  # (v, v): one wedge
    a = np.concatenate([a, repeated])
    b = np.concatenate([b, mesh.corner_next()[repeated]])
    root = connected_labels(nc, a, b)  # the smallest corner of each corner's component
    deg_corner = geom.degenerate[geom.corner_face]
    if deg_corner.any():
        root = _adopt(root, deg_corner, *topo.wedge_links(split.mixed))
    # number the fans: at one position proper fans first, then orphans, each in corner order; as
    # fans at different positions are numbered position by position only their order differs
    is_root = root == np.arange(nc)
    orphan_root = is_root & deg_corner
    _, fan = np.unique(root + orphan_root[root] * nc, return_inverse=True)
    n_fans = int(fan.max()) + 1
    orphan = np.zeros(n_fans, dtype=bool)
    orphan[fan[orphan_root]] = True
    return Fans(n_fans, fan.astype(np.int64), orphan,
                {"sharp_edges": split.sharp_edges, "boundary_edges": split.boundary_edges,
                 "nonmanifold_edges": split.nonmanifold_edges})


def _adopt(root: np.ndarray, deg_corner: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Components of degenerate corners take the lowest proper fan any of their corners touches
    across a mixed edge (pairs a, b: one corner of each kind), else stay (orphans)."""
    d = np.where(deg_corner[a], a, b)
    p = np.where(deg_corner[a], b, a)
    big = np.iinfo(np.int64).max
    adopted = np.full(len(root), big)
    np.minimum.at(adopted, root[d], root[p])  # fans are numbered by their smallest corner
    take = adopted[root] != big
    out = root.copy()
    out[take] = adopted[root[take]]
    return out
