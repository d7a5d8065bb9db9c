"""Reference merge counts for `convert --crosscheck`: libigl and trimesh on the same arrays.

    igl_distinct_positions(V, epsilon)        int  rows of V (V, 3) left by igl.remove_duplicate_vertices
                                                   (epsilon 0: exact; else igl snaps V / epsilon to
                                                   integers first, a grid, not a distance)
    trimesh_merged_vertices(V, F, uv, N)      int  vertices trimesh's merge_vertices keeps for the
                                                   triangles F (n, 3) over V, with per-vertex uv
                                                   (n, 2) and normals (n, 3) when given (then a vertex
                                                   is a distinct (position, uv, normal) tuple); values
                                                   are rounded to `digits` decimals (trimesh's method)
    fan_triangles(face_start)                 int64 (sum(k - 2), 3) corner indices of a fan of
                                                   every polygon (corner 0, i, i + 1)
    rounding_digits(*arrays)                  decimals keeping x * 10**d inside int64

igl and trimesh are imported inside the functions (they are heavy).
"""

from __future__ import annotations

import math

import numpy as np


def fan_triangles(face_start: np.ndarray) -> np.ndarray:
    degree = np.diff(face_start)
    n_tri = degree - 2
    first = np.repeat(face_start[:-1], n_tri)
    # the i-th triangle of a face (i = 0 .. k-3) is (c0, c0 + i + 1, c0 + i + 2)
    offsets = np.cumsum(n_tri) - n_tri
    i = np.arange(int(n_tri.sum())) - np.repeat(offsets, n_tri)
    return np.stack([first, first + i + 1, first + i + 2], axis=1).astype(np.int64)


def rounding_digits(*arrays) -> int:
    """The most decimals (<= 12) for which x * 10**d of every value stays well inside int64."""
    largest = max((float(np.abs(a).max()) for a in arrays if a is not None and a.size), default=1.0)
    room = 17 - math.ceil(math.log10(largest + 1.0))
    return int(max(0, min(12, room)))


def igl_distinct_positions(positions: np.ndarray, epsilon: float = 0.0) -> int:
    import igl

    V = np.ascontiguousarray(positions, dtype=np.float64)
    if len(V) == 0:
        return 0
    SV, _, _ = igl.remove_duplicate_vertices(V, float(epsilon))
    return int(len(SV))


def trimesh_merged_vertices(positions: np.ndarray, triangles: np.ndarray, uv: np.ndarray | None = None,
                            normals: np.ndarray | None = None, digits: int | None = None) -> int:
    import trimesh

    if len(triangles) == 0:
        return 0
    if digits is None:
        digits = rounding_digits(positions, uv, normals)
    kw = {}
    if uv is not None:
        kw["visual"] = trimesh.visual.TextureVisuals(uv=np.asarray(uv, dtype=np.float64))
    if normals is not None:
        kw["vertex_normals"] = np.asarray(normals, dtype=np.float64)
    mesh = trimesh.Trimesh(vertices=np.asarray(positions, dtype=np.float64), faces=triangles,
                           process=False, validate=False, **kw)
    mesh.merge_vertices(merge_tex=uv is None, merge_norm=normals is None, digits_vertex=digits,
                        digits_norm=digits, digits_uv=digits)
    return int(len(mesh.vertices))
