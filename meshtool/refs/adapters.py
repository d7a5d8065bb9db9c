"""A meshtool Mesh as the reference libraries take it, for the crosschecks in refs/ (written once).

    fan_triangles(mesh) -> int64 (T, 3)   every face as the fan (c0, ci, ci+1) of its corners
    unit_exponent(*points) -> k           max |coordinate| x 2^-k in [0.5, 1) (0: none or all zero)
    to_igl(mesh, k=0) -> (V, F)           float64 (V, 3) positions x 2^-k, int64 (T, 3), C-contiguous
    to_trimesh(mesh, k=0)                 trimesh.Trimesh(V, F, process=False): no merging, no repair
    to_manifold(mesh, k=0)                (manifold3d.Manifold of (V, F) (positions only), ""), or
                                          (None, error name) where manifold3d refuses it
    to_pyvista(mesh, k=0)                 pyvista.PolyData with the polygons as they are

A reference is an independent oracle: nothing here uses meshtool's ops or core (its triangulation,
topology or geometry). Polygons are fanned from their first corner, which keeps the signed area
vector, and so the volume and the winding numbers, of a planar polygon exactly (a concave one's fan
overlaps itself; csg hands the references its own triangles, so they see the same surface).

Scale: k scales the positions by 2^-k, exactly (no rounding), so a reference computes at unit scale
what it could not at 1e300 (trimesh's mass properties overflow at 1e100, libigl's fast winding
numbers crash the process at 1e40). Volumes then come back in units of 2^3k, lengths of 2^k.
An adapter refuses (Unusable, which crosschecks report as "skipped") coordinates that are not
finite, or larger than a library takes (LIMITS), before the library sees them.
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh

# the largest coordinate magnitude handed to each library (products of three or more coordinates
# overflow beyond ~1e100; libigl's winding-number tree crashes at 1e40): far above unit scale
LIMITS = {"libigl": 1e30, "trimesh": 1e30, "manifold3d": 1e30, "pyvista": 1e30}


class Unusable(Exception):
    """The library cannot take this input (the message says why, for a 'skipped' note)."""


def fan_triangles(mesh: Mesh) -> np.ndarray:
    """int64 (T, 3) position indices: face f's corners c0..ck-1 as (c0, ci, ci+1), i = 1..k-2."""
    start, cp = mesh.face_start, mesh.corner_position
    degree = np.diff(start)
    if len(degree) and (degree == 3).all():
        return cp.reshape(-1, 3).astype(np.int64, copy=False)
    n_tri = np.maximum(degree - 2, 0)
    face = np.repeat(np.arange(len(degree)), n_tri)
    i = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri) + 1
    first = start[:-1][face]
    return np.stack([cp[first], cp[first + i], cp[first + i + 1]], axis=1).astype(np.int64)


def unit_exponent(*points) -> int:
    """k with max |coordinate| over all arrays x 2^-k in [0.5, 1); 0 for no points or all zero."""
    top = max((float(np.abs(p).max()) for p in points if np.size(p)), default=0.0)
    if not (top > 0 and np.isfinite(top)):
        return 0
    return int(np.frexp(top)[1])


def _positions(mesh: Mesh, k: int, library: str) -> np.ndarray:
    p = np.ascontiguousarray(mesh.positions, dtype=np.float64)
    if k:
        p = np.ldexp(p, -k)
    if len(p):
        top = float(np.abs(p).max())
        if not np.isfinite(top):
            raise Unusable(f"{library} cannot take non-finite coordinates")
        if top > LIMITS[library]:
            raise Unusable(f"{library} cannot take coordinates of {top:.3g}")
    return p


def to_igl(mesh: Mesh, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
    return _positions(mesh, k, "libigl"), np.ascontiguousarray(fan_triangles(mesh))


def to_trimesh(mesh: Mesh, k: int = 0):
    import trimesh

    return trimesh.Trimesh(_positions(mesh, k, "trimesh"), fan_triangles(mesh), process=False)


def to_manifold(mesh: Mesh, k: int = 0) -> tuple[object | None, str]:
    """(Manifold, "") or (None, the error's name): manifold3d 3.x reports a refused mesh by an
    empty Manifold's status(), 4.x raises ManifoldError ("Not manifold" -> "NotManifold")."""
    import manifold3d

    tri = np.ascontiguousarray(fan_triangles(mesh)).view(np.uint64)
    try:
        man = manifold3d.Manifold(manifold3d.Mesh64(_positions(mesh, k, "manifold3d"), tri))
    except getattr(manifold3d, "ManifoldError", ()) as exc:
        return None, "".join(w[:1].upper() + w[1:] for w in str(exc).split()) or "ManifoldError"
    status = man.status()
    return (man, "") if status == manifold3d.Error.NoError else (None, status.name)


def to_pyvista(mesh: Mesh, k: int = 0):
    import pyvista

    degree = np.diff(mesh.face_start)
    cells = np.insert(mesh.corner_position, mesh.face_start[:-1], degree)
    return pyvista.PolyData(_positions(mesh, k, "pyvista"), faces=cells.astype(np.int64))
