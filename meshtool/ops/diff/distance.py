"""Closest points from one mesh's samples to the other mesh, and the attributes found there.

    closest(samples, target) -> Closest
      distance   float64 (S,)     distance of each sample to the target surface (comparison frame)
      primitive  int64   (S,)     the target triangle (or target point, for a target without faces)
      point      float64 (S, 3)   the closest point itself

The queries run in libigl's AABB tree (`igl.point_mesh_squared_distance`, native and threaded):
a target with faces is its triangles, a target without faces its points (point primitives).

    attribute_deviation(samples, own, target, found) -> dict
      "uv":           float64 (k,)  |texcoord at the sample - texcoord interpolated at the closest
                                    point|, for face samples where both triangles carry texcoords
      "normal_angle": float64 (m,)  degrees between the interpolated corner normals, likewise
Vertex samples are left out: a vertex on a UV or normal seam has several values, and which side
of the seam the closest triangle lies on is a tie.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.rows import unit_rows
from .sampling import Samples, Surface


@dataclass
class Closest:
    distance: np.ndarray
    primitive: np.ndarray
    point: np.ndarray


def closest(samples: Samples, target: Surface) -> Closest:
    import igl

    if len(samples.xyz) == 0 or (not target.has_faces and len(target.points) == 0):
        n = len(samples.xyz)
        return Closest(np.full(n, np.inf), np.full(n, -1, np.int64), np.full((n, 3), np.nan))
    elements = target.triangles if target.has_faces else target.points[:, None]
    sqr, index, point = igl.point_mesh_squared_distance(
        np.ascontiguousarray(samples.xyz), target.positions, np.ascontiguousarray(elements))
    return Closest(np.sqrt(sqr), np.asarray(index, np.int64), point)


def barycentric(point: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """float64 (S, 3) barycentric coordinates of each point in its triangle corners (S, 3, 3).

    Degenerate triangles (zero area) give the weights of their nearest corner."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    v0, v1, v2 = b - a, c - a, point - a
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    denom = d00 * d11 - d01 * d01
    ok = denom > 1e-300 * np.maximum(d00 * d11, 1e-300)
    safe = np.where(ok, denom, 1.0)
    v = (d11 * d20 - d01 * d21) / safe
    w = (d00 * d21 - d01 * d20) / safe
    out = np.stack([1 - v - w, v, w], axis=1)
    if not ok.all():
        bad = np.flatnonzero(~ok)
        nearest = np.argmin(np.linalg.norm(corners[bad] - point[bad, None], axis=2), axis=1)
        out[bad] = 0.0
        out[bad, nearest] = 1.0
    return np.clip(out, 0.0, 1.0)


def attribute_deviation(samples: Samples, own: Surface, target: Surface, found: Closest) -> dict:
    """UV distances and normal angles at the face samples (see the module docstring)."""
    out = {}
    face = np.flatnonzero(samples.triangle >= 0)
    if not len(face) or not target.has_faces:
        return out
    own_tri, weights = samples.triangle[face], samples.weights[face]
    hit = found.primitive[face]
    hit_weights = barycentric(found.point[face], target.positions[target.triangles[hit]])
    if len(own.mesh.texcoords) and len(target.mesh.texcoords):
        mine, ok_a = _interpolate(own.mesh.texcoords[:, :2], own.mesh.corner_texcoord,
                                  own.corners[own_tri], weights)
        theirs, ok_b = _interpolate(target.mesh.texcoords[:, :2], target.mesh.corner_texcoord,
                                    target.corners[hit], hit_weights)
        both = ok_a & ok_b
        out["uv"] = np.linalg.norm(mine[both] - theirs[both], axis=1)
    if len(own.mesh.normals) and len(target.mesh.normals):
        mine, ok_a = _interpolate(unit_rows(own.mesh.normals)[0], own.mesh.corner_normal,
                                  own.corners[own_tri], weights)
        theirs, ok_b = _interpolate(unit_rows(target.mesh.normals)[0], target.mesh.corner_normal,
                                    target.corners[hit], hit_weights)
        both = ok_a & ok_b
        u, v = unit_rows(mine[both])[0], unit_rows(theirs[both])[0]
        # atan2 of |u x v| and u.v: accurate for tiny angles too, where arccos(u.v) loses digits
        sine = np.linalg.norm(np.cross(u, v), axis=1)
        out["normal_angle"] = np.degrees(np.arctan2(sine, np.einsum("ij,ij->i", u, v)))
    return out


def _interpolate(values, corner_index, corners, weights):
    """(values interpolated (k, d), ok (k,) bool): where all three corners carry the attribute."""
    idx = corner_index[corners]
    ok = (idx >= 0).all(axis=1)
    picked = values[np.maximum(idx, 0)]
    return np.einsum("sk,skd->sd", weights, picked), ok

