"""Edge topology of the faces, by positions (a UV or normal seam is not a boundary).

    mesh              Mesh with V positions, F faces, C corners
    half_edges        int64 (C, 2)  directed edge (corner's position, next corner's position)
    edges             int64 (E, 2)  unique undirected edges, each row sorted (a < b), rows sorted
    half_edge_edge    int64 (C,)    the undirected edge of each corner's outgoing half-edge
    edge_face_count   int64 (E,)    how many face sides use each edge (1 boundary, 2 manifold, >2 not)
    corner_fan        int64 (C,)    the fan of each corner: corners around one position whose faces
                                    are linked through edges at that position share a fan (labelled
                                    by its smallest corner); a position with two fans is a pinch
    nonmanifold_vertices()  int64   positions whose corners make more than one fan
    wedge_links(through)    (a, b)  corner pairs linked across edges at their position (fans)
    manifold_sides    (edge, h1, h2) the edges used exactly twice and their two half-edges
    half_edges_by_edge int64 (C,)  corners sorted by edge, then corner (a stable argsort)

`EdgeTopology` computes these once; every op that needs edges (info, normals, uv-check, csg) uses it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..mesh import Mesh
from .geometry import signed_volume
from .native import backend_module


@dataclass
class EdgeTopology:
    mesh: Mesh
    backend: str = "auto"   # meshtool.core.native.BACKENDS: core/_topology.pyx or the numpy code

    @cached_property
    def half_edges(self) -> np.ndarray:
        cp = self.mesh.corner_position
        return np.stack([cp, cp[self.mesh.corner_next()]], axis=1)

    @cached_property
    def _unique(self):
        native = self._native_unique()
        if native is not None:
            return native
        self._by_edge = self._count = None
        # Memory: at most two (C,) int64 arrays and a bool one at a time (the keys, their sorted
        # copy, then the edge ids): the (C, 2) stacks, the argsort and their copies made `info` of
        # 10^7 one-triangle faces peak at 40x the file.
        cp = self.mesh.corner_position
        nv = max(len(self.mesh.positions), 1)
        key = cp[self.mesh.corner_next()]            # each half-edge's end
        self._forward = cp < key
        low = np.minimum(cp, key)
        np.maximum(cp, key, out=key)
        low *= nv
        low += key
        key = low
        sk = np.sort(key)
        new = np.empty(len(sk), dtype=bool)
        new[:1] = True
        np.not_equal(sk[1:], sk[:-1], out=new[1:])
        uk = sk[new]
        del sk, new
        edges = np.stack([uk // nv, uk % nv], axis=1)
        return edges, np.searchsorted(uk, key)

    def _native_unique(self):
        """core/_topology.pyx's edge table (the same arrays, and the corners sorted by edge), or
        None for backend numpy, when it is not compiled ("auto") or when the mesh is beyond its
        bounds (then the numpy code runs)."""
        kernel = backend_module("meshtool.core._topology", self.backend)
        mesh = self.mesh
        if kernel is None:
            return None
        try:
            edges, he_edge, forward, by_edge, count = kernel.edge_table(
                np.ascontiguousarray(mesh.corner_position, dtype=np.int64),
                np.ascontiguousarray(mesh.face_start, dtype=np.int64), len(mesh.positions))
        except ValueError:
            return None
        self._forward, self._by_edge, self._count = forward, by_edge, count
        return edges, he_edge

    @cached_property
    def half_edges_by_edge(self) -> np.ndarray:
        """int64 (C,) the corners sorted by their outgoing half-edge's edge, then by corner (file
        order): np.argsort(half_edge_edge, kind="stable"); the edge table's by-product when native."""
        _ = self._unique
        by_edge = self._by_edge
        return by_edge if by_edge is not None else np.argsort(self.half_edge_edge, kind="stable")

    @property
    def edges(self) -> np.ndarray:
        return self._unique[0]

    @property
    def half_edge_edge(self) -> np.ndarray:
        return self._unique[1]

    @cached_property
    def edge_face_count(self) -> np.ndarray:
        _ = self._unique
        if self._count is not None:  # the native edge table counted them
            return self._count
        return np.bincount(self.half_edge_edge, minlength=len(self.edges)).astype(np.int64)

    @property
    def half_edge_forward(self) -> np.ndarray:
        """bool (C,) True where the half-edge runs from the edge's smaller to its larger position."""
        _ = self._unique  # computes _forward on the way
        return self._forward

    @cached_property
    def degenerate_half_edges(self) -> np.ndarray:
        """bool (C,) half-edges whose two ends are the same position (repeated corner)."""
        edges = self.edges  # by edge, then gathered: no (C, 2) stack of half-edges
        return (edges[:, 0] == edges[:, 1])[self.half_edge_edge]

    @cached_property
    def corner_fan(self) -> np.ndarray:
        """int64 (C,) the fan of each corner (its smallest corner). Two corners at one position are in
        one fan when their faces share a manifold edge at that position (exactly two face sides) or
        a repeated-corner side, or are linked by a chain of such edges. Non-manifold edges link
        nothing: the fans around them are not defined (the edges are reported as non-manifold)."""
        mesh = self.mesh
        n = mesh.n_corners
        if n == 0:
            return np.zeros(0, dtype=np.int64)
        native = self._native_fans()
        if native is not None:
            return native
        cp, nxt = mesh.corner_position, mesh.corner_next()
        edge, h1, h2 = self.manifold_sides
        keep = self.edges[edge, 0] != self.edges[edge, 1]
        h1, h2 = h1[keep], h2[keep]
        same = cp[h1] == cp[h2]  # both sides run one way (inconsistent orientation)
        # side 1 runs h1 -> nxt[h1]: link each end to side 2's corner at the same position; a
        # repeated-corner side links its two corners (one position, one face)
        degenerate = np.flatnonzero(self.degenerate_half_edges)
        a = np.concatenate([h1, nxt[h1], degenerate])
        b = np.concatenate([np.where(same, h2, nxt[h2]), np.where(same, nxt[h2], h2), nxt[degenerate]])
        return connected_labels(n, a, b, self.backend)

    def _native_fans(self):
        """corner_fan by core/_topology.pyx (the same links, one union-find pass), or None."""
        _ = self._unique
        if self._by_edge is None:  # the numpy edge table: no native kernel
            return None
        mesh = self.mesh
        try:
            return backend_module("meshtool.core._topology", self.backend).corner_fans(
                np.ascontiguousarray(mesh.corner_position, dtype=np.int64),
                np.ascontiguousarray(mesh.face_start, dtype=np.int64), self.edges, self.half_edge_edge,
                self._by_edge, len(mesh.positions))
        except ValueError:
            return None

    def wedge_links(self, through: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(a, b) int64: pairs of corners at one position whose faces meet along an edge there;
        the components of these links are fans (connected_labels). through: bool (E,), link only
        across these edges (None: every edge). A manifold edge links the two corners at each end."""
        mesh = self.mesh
        n = mesh.n_corners
        if n == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        prev = mesh.corner_prev()
        # each corner touches two edges at its position, its outgoing and its incoming one; an edge
        # touches its two ends, so (edge, which end) names one place around one position: the
        # outgoing half-edge starts at the corner, the incoming one (prev's outgoing) ends there
        # (a degenerate half-edge, both ends one position, counts as at the end both ways).
        # Each half is filtered by `through` before the two are joined, so that meshes with few
        # linkable edges (10^7 copies of one triangle) need no 2C-long temporaries.
        forward = self.half_edge_forward
        he_edge = self.half_edge_edge
        out_corner = np.arange(n) if through is None else np.flatnonzero(through[he_edge])
        in_corner = np.arange(n) if through is None else np.flatnonzero(through[he_edge[prev]])
        in_prev = prev[in_corner]
        key = np.concatenate([he_edge[out_corner] * 2 + ~forward[out_corner],
                              he_edge[in_prev] * 2
                              + (forward[in_prev] | self.degenerate_half_edges[in_prev])])
        corner = np.concatenate([out_corner, in_corner])
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        same = sorted_key[1:] == sorted_key[:-1]
        corner = corner[order]
        return corner[:-1][same], corner[1:][same]

    @cached_property
    def manifold_sides(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(edge (M,), h1 (M,), h2 (M,)) int64: each edge used by exactly two face sides and its two
        half-edges (corners whose outgoing edge it is, h1 < h2)."""
        order = self.half_edges_by_edge
        count = self.edge_face_count
        start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
        two = np.flatnonzero(count == 2)
        return two, order[start[two]], order[start[two] + 1]

    def nonmanifold_vertices(self) -> np.ndarray:
        """int64 sorted positions whose faces form more than one fan (a pinch: two cones of faces,
        or two sheets, meeting at one vertex), where the surface is not a disk or half-disk.
        Positions on a non-manifold edge or a repeated-corner side are left out: the fans there are
        not defined, and the edge is reported instead."""
        mesh = self.mesh
        excluded = np.zeros(len(mesh.positions), bool)
        excluded[self.edges[self.edge_face_count > 2].ravel()] = True
        excluded[mesh.corner_position[self.degenerate_half_edges]] = True
        if excluded[mesh.corner_position].all():  # also no corners: nothing to pinch (and no fans
            return np.zeros(0, dtype=np.int64)    # to build: 10^7 copies of one triangle)
        fan = self.corner_fan
        roots = mesh.corner_position[fan == np.arange(len(fan))]
        fans = np.bincount(roots, minlength=len(mesh.positions))
        return np.flatnonzero((fans > 1) & ~excluded).astype(np.int64)

    def boundary_edges(self) -> np.ndarray:
        return np.flatnonzero(self.edge_face_count == 1)

    def nonmanifold_edges(self) -> np.ndarray:
        return np.flatnonzero(self.edge_face_count > 2)

    def consistently_oriented(self) -> bool:
        """Every edge shared by exactly two face sides is used once in each direction."""
        fwd = np.bincount(self.half_edge_edge[self.half_edge_forward], minlength=len(self.edges))
        two = self.edge_face_count == 2
        return bool(np.all(fwd[two] == 1))

    def vertex_components(self) -> tuple[int, np.ndarray]:
        """(count, labels (V,)) connected components of the positions used by faces, through edges.

        Positions no face uses get the label -1 and are not counted.
        """
        nv = len(self.mesh.positions)
        used = np.zeros(nv, dtype=bool)
        used[self.mesh.corner_position] = True
        labels = np.full(nv, -1, dtype=np.int64)
        if not used.any():
            return 0, labels
        e = self.edges  # connected_labels: no scipy on the start-up path of info
        all_labels = connected_labels(nv, e[:, 0], e[:, 1], self.backend)
        # relabel only the used positions, in order of first appearance
        _, first, inverse = np.unique(all_labels[used], return_index=True, return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first, kind="stable")] = np.arange(len(first))
        labels[used] = rank[inverse]
        return len(first), labels

    def face_components(self) -> tuple[int, np.ndarray]:
        """(count, labels (F,)) connected components of faces (faces sharing a position connect)."""
        count, vlabels = self.vertex_components()
        if self.mesh.n_faces == 0:
            return 0, np.zeros(0, dtype=np.int64)
        return count, vlabels[self.mesh.corner_position[self.mesh.face_start[:-1]]]


    def edge_components(self, step: int = 1 << 18) -> int:
        """How many components the faces make when only a shared edge connects two (as MeshLab and
        trimesh count them); vertex_components also joins parts that share only a position. The
        corners are taken in runs of `step` (sorted by edge, consecutive ones on one edge link
        their faces), so the memory is a few face-sized arrays whatever the edges' face counts
        (10^6 copies of one triangle)."""
        nf = self.mesh.n_faces
        if nf == 0:
            return 0
        order, edge_of = self.half_edges_by_edge, self.half_edge_edge
        start = self.mesh.face_start
        labels = np.arange(nf, dtype=np.int64)
        for s in range(0, max(len(order) - 1, 0), step):
            run = order[s:s + step + 1]
            edges = edge_of[run]
            same = edges[1:] == edges[:-1]
            if not same.any():
                continue
            a = np.searchsorted(start, run[:-1][same], side="right") - 1
            b = np.searchsorted(start, run[1:][same], side="right") - 1
            labels = connected_labels(nf, labels[a], labels[b], self.backend)[labels]
        return int(np.count_nonzero(labels == np.arange(nf)))


def connected_labels(n: int, a: np.ndarray, b: np.ndarray, backend: str = "auto") -> np.ndarray:
    """int64 (n,) the smallest node of each node's connected component, for the undirected graph on
    0..n-1 with edges (a[k], b[k]). backend "native" (core/_graph.pyx: union-find, near-linear;
    "auto" when compiled) or "numpy": vectorized union-find (every root hooks to the smallest
    root it is linked to, then pointer jumping flattens the trees), a few rounds for any mesh."""
    kernel = backend_module("meshtool.core._graph", backend)
    if kernel is not None:
        return kernel.connected_labels(int(n), np.ascontiguousarray(a, dtype=np.int64),
                                       np.ascontiguousarray(b, dtype=np.int64))
    return _connected_labels_numpy(n, np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64))


def _connected_labels_numpy(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    parent = np.arange(n, dtype=np.int64)
    while True:
        pa, pb = parent[a], parent[b]
        differ = pa != pb
        if not differ.any():
            return parent
        np.minimum.at(parent, np.maximum(pa, pb)[differ], np.minimum(pa, pb)[differ])
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand


def topology_report(mesh: Mesh, backend: str = "auto") -> dict:
    """The `topology` object of `meshtool info --json`.

    edges, boundary_edges, nonmanifold_edges, components, euler (V_used - E + F), watertight
    (faces present, no boundary and no non-manifold edge), consistently_oriented,
    edge_components (the same counted through shared edges only, as MeshLab and trimesh count:
    parts touching at one position are two), nonmanifold_vertices (positions where two fans of
    faces meet), genus (for a watertight mesh
    without non-manifold vertices and with an even euler: components - euler / 2, else null),
    genus_reason (why genus is null, else null: "no faces", "open: 16 boundary edges",
    "3 non-manifold edges", "non-manifold vertex 12 at line 14" (the line when mesh.source_lines
    says), "odd Euler characteristic 3"), volume (signed, only when watertight and consistently
    oriented, else null).
    backend: meshtool.core.native.BACKENDS, for the edge table and the components.
    """
    topo = EdgeTopology(mesh, backend)
    n_edges = len(topo.edges)
    boundary = len(topo.boundary_edges())
    nonmanifold = len(topo.nonmanifold_edges())
    components, _ = topo.vertex_components()
    used = np.zeros(len(mesh.positions), dtype=bool)
    used[mesh.corner_position] = True
    euler = int(used.sum()) - n_edges + mesh.n_faces
    watertight = mesh.n_faces > 0 and boundary == 0 and nonmanifold == 0
    oriented = topo.consistently_oriented()
    pinched = topo.nonmanifold_vertices()
    reason = _genus_reason(mesh, boundary, nonmanifold, pinched, euler)
    genus = components - euler // 2 if reason is None else None
    return {
        "edges": n_edges,
        "boundary_edges": boundary,
        "nonmanifold_edges": nonmanifold,
        "components": components,
        # (the same as components unless parts meet at single positions: a pinch, or a position
        # on a non-manifold edge, where the pinch test does not look)
        "edge_components": topo.edge_components() if len(pinched) or nonmanifold or
        (topo.degenerate_half_edges.any() if len(mesh.corner_position) else False) else components,
        "euler": euler,
        "watertight": bool(watertight),
        "consistently_oriented": oriented,
        "nonmanifold_vertices": len(pinched),
        "genus": genus,
        "genus_reason": reason,
        # a volume is the faces' signed sum only when they agree on inside and outside (issue 26:
        # an inconsistently oriented closed mesh gave a number, often 0, that means nothing)
        "volume": signed_volume(mesh) if watertight and oriented else None,
    }


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _genus_reason(mesh: Mesh, boundary: int, nonmanifold: int, pinched: np.ndarray, euler: int):
    """Why the genus is not defined (None when it is), the first of these that holds."""
    if mesh.n_faces == 0:
        return "no faces"
    if boundary:
        return f"open: {_plural(boundary, 'boundary edge')}"
    if nonmanifold:
        return f"{_plural(nonmanifold, 'non-manifold edge')} (used by more than 2 faces)"
    if len(pinched):
        v = int(pinched[0])
        lines = mesh.source_lines
        at = f" at line {int(lines.positions[v])}" if lines is not None else ""
        more = f", and {len(pinched) - 1} more" if len(pinched) > 1 else ""
        return f"non-manifold vertex {v}{at}{more}"
    if euler % 2:
        return f"odd Euler characteristic {euler}"
    return None

