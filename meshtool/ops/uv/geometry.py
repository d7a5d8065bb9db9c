"""UV geometry of uv-check: the triangulation of the UV faces and per-triangle measures.

    triangulate_uv(mesh, corner_uv, face_uv, area_uv) -> (tri_corner (K, 3), tri_face (K,), not_simple)
    triangle_measures(mesh, corner_uv, tri_uv, tri_corner) -> (signed UV area, 2 x 3D area, s1, s2),
        each (K,)
    face_signed_uv_areas(mesh, corner_uv, corner_next) -> float64 (F,) shoelace areas
"""

from __future__ import annotations

import numpy as np

from ...mesh import Mesh, gather_ranges
from . import overlap as uv_overlap


def _cross_norm(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """float64 (K,) |e1 x e2| of rows of (K, 3) vectors (component-wise: cheaper than np.cross)."""
    cx = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    cy = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    cz = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    return np.sqrt(cx * cx + cy * cy + cz * cz)


def face_signed_uv_areas(mesh: Mesh, corner_uv: np.ndarray, corner_next: np.ndarray) -> np.ndarray:
    """float64 (F,) shoelace area of each face's UV polygon (relative to its first corner)."""
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros(0)
    if mesh.is_triangle_mesh():
        t = corner_uv.reshape(-1, 3, 2)
        return uv_overlap.signed_areas(t)
    origin = np.repeat(corner_uv[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
    rel = corner_uv - origin
    rn = rel[corner_next]
    cross = rel[:, 0] * rn[:, 1] - rel[:, 1] * rn[:, 0]
    return 0.5 * np.add.reduceat(cross, mesh.face_start[:-1])


def triangulate_uv(mesh: Mesh, corner_uv, face_uv, area_uv):
    """(tri_corner (K, 3), tri_face (K,), not_simple (S,)) triangles of the UV faces, as corner
    indices, and the faces whose UV polygon is self-intersecting (cut by the ear cutter's fallback).

    Triangles are themselves; a polygon convex in UV is a fan from its first corner; any other
    polygon is ear-cut in UV (meshtool.ops.triangulate.triangulate_polygon), so the triangles tile
    the UV polygon exactly.
    """
    nf = mesh.n_faces
    deg = mesh.face_degrees()
    start = mesh.face_start[:-1]
    if mesh.is_triangle_mesh():
        if face_uv.all():  # every face: triangle k is corners 3k..3k+2
            faces = np.arange(nf, dtype=np.int64)
            return np.arange(3 * nf, dtype=np.int64).reshape(nf, 3), faces, faces[:0]
        faces = np.flatnonzero(face_uv)
        return (start[faces, None] + np.arange(3)).astype(np.int64), faces.astype(np.int64), faces[:0]
    # convex in UV: every turn has the sign of the polygon's area (or is zero)
    corner_face = mesh.corner_face()
    nxt = mesh.corner_next()
    prv = mesh.corner_prev()
    e_in = corner_uv - corner_uv[prv]
    e_out = corner_uv[nxt] - corner_uv
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    sign = np.sign(area_uv)[corner_face]
    bad_turn = (turn * sign < 0) | ((sign == 0) & (turn != 0))
    concave = np.bincount(corner_face[bad_turn], minlength=nf) > 0
    fan_faces = np.flatnonzero(face_uv & ~(concave & (deg > 3)))
    counts = deg[fan_faces] - 2
    tri_face = np.repeat(fan_faces, counts)
    k = np.arange(len(tri_face)) - np.repeat(np.cumsum(counts) - counts, counts)
    first = start[tri_face]
    tri_corner = np.stack([first, first + k + 1, first + k + 2], axis=1)
    ear_faces = np.flatnonzero(face_uv & concave & (deg > 3))
    not_simple = np.zeros(0, dtype=np.int64)
    if len(ear_faces):
        from ..triangulate import triangulate_corners

        # the concave UV polygons as a flat mesh (u, v, 0), cut all at once by the ear cutter
        ear_deg = deg[ear_faces]
        corners = gather_ranges(start[ear_faces], ear_deg)
        flat = Mesh.from_polygons(np.column_stack([corner_uv[corners], np.zeros(len(corners))]),
                                  np.split(np.arange(len(corners)), np.cumsum(ear_deg)[:-1]))
        cut, tri_count, bad = triangulate_corners(flat)
        not_simple = ear_faces[bad]
        tri_corner = np.concatenate([tri_corner, corners[cut]])
        tri_face = np.concatenate([tri_face, np.repeat(ear_faces, tri_count)])
        order = np.argsort(tri_face, kind="stable")
        tri_corner, tri_face = tri_corner[order], tri_face[order]
    return tri_corner.astype(np.int64), tri_face.astype(np.int64), not_simple

_CHUNK = 1 << 16  # triangles per chunk: temporaries stay in cache-sized, reused buffers


def triangle_measures(mesh: Mesh, corner_uv: np.ndarray, tri_uv: np.ndarray,
                      tri_corner: np.ndarray | None, backend: str = "auto"):
    """Per triangle (K,): signed UV area, twice the 3D area, singular values s1 >= s2 of the
    Jacobian of the map from the triangle's own 3D plane to UV (nan where the 3D triangle has no
    area). corner_uv (C, 2) each corner's UV; tri_uv (K, 3, 2) corner_uv of the triangles'
    corners; tri_corner None means triangle k is corners 3k..3k+2.

    One native pass (meshtool.ops._uv_measures), or numpy (backend "numpy", or "auto" when it is
    not compiled): the same operations in the same order, so the same values to the bit.
    """
    kernel = uv_overlap.measures_kernel(backend)
    if kernel is None:
        return triangle_measures_numpy(mesh, tri_uv, tri_corner)
    k = len(tri_uv)
    out = np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    whole = tri_corner is None
    corners = np.zeros((0, 3), np.int64) if whole else np.ascontiguousarray(tri_corner, dtype=np.int64)
    kernel.triangle_measures(np.ascontiguousarray(mesh.positions, dtype=np.float64),
                             np.ascontiguousarray(mesh.corner_position, dtype=np.int64),
                             np.ascontiguousarray(corner_uv, dtype=np.float64), corners, whole, *out, 0, k)
    return out


def triangle_measures_numpy(mesh: Mesh, tri_uv: np.ndarray, tri_corner: np.ndarray | None):
    """triangle_measures in numpy, in chunks, so that a million triangles do not allocate dozens of
    full-size temporaries."""
    k = len(tri_uv)
    signed, dbl, s1, s2 = np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    cp = mesh.corner_position
    for lo in range(0, k, _CHUNK):
        hi = min(lo + _CHUNK, k)
        corners = (np.arange(3 * lo, 3 * hi).reshape(-1, 3) if tri_corner is None else tri_corner[lo:hi])
        p = mesh.positions[cp[corners]]
        t = tri_uv[lo:hi]
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        signed[lo:hi] = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        two_area = _cross_norm(e1, e2)
        dbl[lo:hi] = two_area
        # the triangle in its own plane: e1 along x, e2 = (x2, y2); J = [d1 d2] [[l1 x2] [0 y2]]^-1
        l1 = np.sqrt(np.einsum("ij,ij->i", e1, e1))
        with np.errstate(divide="ignore", invalid="ignore"):
            x2 = np.einsum("ij,ij->i", e1, e2) / l1
            y2 = two_area / l1
            inv00, inv01, inv11 = 1.0 / l1, -x2 / (l1 * y2), 1.0 / y2
            a = d1[:, 0] * inv00
            b = d1[:, 0] * inv01 + d2[:, 0] * inv11
            c = d1[:, 1] * inv00
            d = d1[:, 1] * inv01 + d2[:, 1] * inv11
            # singular values of [[a, b], [c, d]] in closed form
            q = np.hypot(0.5 * (a + d), 0.5 * (c - b))
            r = np.hypot(0.5 * (a - d), 0.5 * (c + b))
        s1[lo:hi] = q + r
        s2[lo:hi] = np.abs(q - r)
    return signed, dbl, s1, s2

