"""What normal estimation does with the face geometry (core.geometry.FaceGeometry owns the geometry
itself): the unit-scale positions, each corner's weight, the weighted sums per vertex or fan and
the rules that turn them into unit normals (numpy; the native kernel fuses the same steps).

    unit_positions(mesh) / unit_mesh(mesh)   positions at an exact power-of-two scale (below)
    face_geometry(mesh, angles, backend)      FaceGeometry of unit_mesh(mesh)
    accumulate(geom, weight, index, n)        (sums (n, 3), total (n,), count (n,))
    normalize_sums(geom, sums, total, count, index) -> (normals (n, 3), empty (n,), fell back)
    smoothing_groups_of(mesh)                 face groups, or None when they say nothing
"""

from __future__ import annotations

import numpy as np

from ...core.geometry import FaceGeometry, scale_exponent
from ...mesh import Mesh

WEIGHTS = ("uniform", "area", "angle")
FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])
# a weighted sum this small relative to the total weight has cancelled: its direction is noise
CANCEL_TOLERANCE = 1e-12

# Normals are scale-invariant, their computation is not: Newell vectors are products of two
# coordinate differences and the degeneracy test compares their squares (4th powers of the
# coordinates), which overflow from 1e77 on and underflow below 1e-77 (a face of 1e-5 of a mesh at
# 1e-70). A mesh whose largest coordinate is outside [2^-16, 2^16] is computed at a power-of-two
# scale that brings it into [0.5, 1): exact (no rounding changes), so its normals are bit for bit
# those of the same mesh at unit scale. Inside the window every test is relative and the result is
# the same bit for bit as after rescaling, so the copy is spared.
_SCALE_WINDOW = 16


def unit_positions(mesh: Mesh) -> np.ndarray:
    """float64 (V, 3) contiguous positions, rescaled by a power of two when out of the window."""
    p = np.ascontiguousarray(mesh.positions, dtype=np.float64).reshape(-1, 3)
    k = scale_exponent(p)
    return np.ldexp(p, -k) if abs(k) > _SCALE_WINDOW else p


def unit_mesh(mesh: Mesh) -> Mesh:
    """The mesh with unit_positions(mesh) (itself when the positions need no rescaling)."""
    k = scale_exponent(mesh.positions)
    return mesh if abs(k) <= _SCALE_WINDOW else mesh.replace(positions=unit_positions(mesh))


def face_geometry(mesh: Mesh, angles: bool = False, backend: str = "auto") -> FaceGeometry:
    return FaceGeometry(unit_mesh(mesh), angles=angles, backend=backend)


def smoothing_groups_of(mesh: Mesh) -> np.ndarray | None:
    """The face smoothing groups, or None when they say nothing (every face has group 0)."""
    groups = mesh.face_smoothing
    if len(groups) == 0 or not groups.any():
        return None
    return groups


def corner_weights(geom: FaceGeometry, weight: str) -> np.ndarray | None:
    """float64 (C,) weight of each corner's face at that corner (None means all 1)."""
    if weight == "uniform":
        return None
    if weight == "area":
        return np.repeat(geom.area, 3) if geom.is_triangles else geom.area[geom.corner_face]
    return geom.angles


def accumulate(geom: FaceGeometry, weight: str, index: np.ndarray, n: int):
    """(sums (n, 3), total (n,), count (n,)) over the corners of non-degenerate faces, by index
    (C,): sum of weight x unit face normal, sum of weights, number of corners."""
    if not geom.is_triangles:
        return _accumulate_polygons(geom, weight, index, n)
    comps = (geom.ux, geom.uy, geom.uz)
    proper = ~geom.degenerate
    any_degenerate = not proper.all()
    if index is geom.mesh.corner_position:
        idx = geom.triangle_columns
    else:
        idx = [np.ascontiguousarray(index[k::3]) for k in range(3)]
    if weight == "angle":
        a = geom.angles.reshape(-1, 3)
        w = [a[:, k] for k in range(3)]  # strided views: multiplied into one buffer
    elif weight == "area":
        # area x unit normal is half the Newell vector: sum the vectors themselves, with twice the
        # area (|N|) as the weight (a common factor 2 changes no direction)
        w = [geom.length] * 3
    else:
        w = [None] * 3
    buf = np.empty(geom.n_faces)
    # a per-face weight (uniform, area) is shared by the face's three corners
    if weight == "area":
        shared = [geom.vx, geom.vy, geom.vz]
        if any_degenerate:  # rounding-noise vectors of degenerate faces count nothing
            shared = [np.where(proper, v, 0.0) for v in shared]
    else:
        shared = list(comps) if weight == "uniform" else None
    sums = np.zeros((n, 3))
    for j, u in enumerate(comps):
        acc = np.zeros(n)
        for k in range(3):
            acc += np.bincount(idx[k], shared[j] if shared else np.multiply(u, w[k], out=buf), minlength=n)
        sums[:, j] = acc
    count = np.zeros(n)
    for k in range(3):
        count += np.bincount(idx[k], proper if any_degenerate else None, minlength=n)
    if weight == "uniform":
        return sums, count, count
    total = np.zeros(n)
    for k in range(3):
        np.copyto(buf, w[k])
        if any_degenerate:
            buf *= proper
        total += np.bincount(idx[k], buf, minlength=n)
    return sums, total, count


def _accumulate_polygons(geom: FaceGeometry, weight: str, index: np.ndarray, n: int):
    cf = geom.corner_face
    weights = corner_weights(geom, weight)
    sums = np.zeros((n, 3))
    for j, u in enumerate((geom.ux, geom.uy, geom.uz)):
        sums[:, j] = np.bincount(index, u[cf] if weights is None else u[cf] * weights, minlength=n)
    pc = (~geom.degenerate)[cf].astype(np.float64)
    count = np.bincount(index, pc, minlength=n)
    total = count if weights is None else np.bincount(index, pc * weights, minlength=n)
    return sums, total, count


def normalize_sums(geom: FaceGeometry, sums, total, count, index) -> tuple[np.ndarray, np.ndarray, int]:
    """Unit rows of sums; rows that cancelled take their largest face's normal.

    Returns (normals (n, 3), empty (n,) bool: no non-degenerate face at all -> still zero,
    number of rows that fell back to their largest face).
    """
    length = np.sqrt(np.einsum("ij,ij->i", sums, sums))
    good = (total > 0) & (length > CANCEL_TOLERANCE * total)
    if good.all():
        out = sums / length[:, None]
    else:
        out = np.zeros_like(sums)
        out[good] = sums[good] / length[good, None]
    # a row made of one face's corner alone (a flat `s off` face, a fan between two sharp edges)
    # takes that face's unit normal exactly, not its rounding after weighting and renormalizing:
    # then all corners of a flat face share one stored normal
    one = count == 1
    if one.any():
        cf = geom.corner_face
        proper = ~geom.degenerate[cf]
        corner_of = np.zeros(len(sums), dtype=np.int64)
        sel = np.flatnonzero(proper & one[index])
        corner_of[index[sel]] = sel
        rows = np.flatnonzero(one & good)
        f = cf[corner_of[rows]]
        out[rows, 0], out[rows, 1], out[rows, 2] = geom.ux[f], geom.uy[f], geom.uz[f]
    bad = np.flatnonzero(~good)
    empty = np.zeros(len(sums), dtype=bool)
    if not len(bad):
        return out, empty, 0
    return out, empty, _largest_face(geom, out, empty, bad, index)


def _largest_face(geom: FaceGeometry, out, empty, bad, index) -> int:
    """Rows `bad` take the unit normal of their largest proper face (ties: the first corner's);
    rows without one are marked empty. Returns how many fell back to a face."""
    need = np.zeros(len(out), dtype=bool)
    need[bad] = True
    cf = geom.corner_face
    corners = np.flatnonzero(need[index] & ~geom.degenerate[cf])
    has_face = np.zeros(len(out), dtype=bool)
    fell_back = 0
    if len(corners):
        faces = cf[corners]
        bins = index[corners]
        # largest face first within each bin; ties by corner order (lexsort is stable)
        order = np.lexsort((-geom.length[faces], bins))
        bins, faces = bins[order], faces[order]
        first = np.ones(len(bins), dtype=bool)
        first[1:] = bins[1:] != bins[:-1]
        b, f = bins[first], faces[first]
        out[b] = np.stack([geom.ux[f], geom.uy[f], geom.uz[f]], axis=1)
        has_face[b] = True
        fell_back = len(b)
    empty[bad] = ~has_face[bad]
    return fell_back
