"""The test suite's shared meshes, built in code (data/ holds the file fixtures).

    BOX_QUADS                (6, 4) outward quads of the box corners numbered x*4 + y*2 + z
    box(lo, hi, triangles=False)   axis-aligned box: 8 positions, 6 outward quads (or 12 triangles)
    cube(triangles=False)    the unit box [0, 1]^3
    grid(n, lift=0.0)        a flat n x n grid of quads in z = 0, its middle vertex lifted by `lift`
"""

from __future__ import annotations

import numpy as np

from meshtool.mesh import Mesh

BOX_QUADS = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
BOX_CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)


def box(lo=(0, 0, 0), hi=(1, 1, 1), triangles: bool = False, **kw) -> Mesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    positions = lo + BOX_CORNERS * (hi - lo)
    if triangles:
        triangles = np.concatenate([BOX_QUADS[:, [0, 1, 2]], BOX_QUADS[:, [0, 2, 3]]])
        return Mesh.from_triangles(positions, triangles)
    return Mesh.from_polygons(positions, BOX_QUADS, **kw)


def cube(triangles: bool = False) -> Mesh:
    return box(triangles=triangles)


def grid(n: int = 6, lift: float = 0.0) -> Mesh:
    x, y = np.meshgrid(np.arange(n + 1, dtype=float), np.arange(n + 1, dtype=float), indexing="ij")
    positions = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    positions[(n // 2) * (n + 1) + n // 2, 2] = lift
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = (i * (n + 1) + j).ravel()
    return Mesh.from_polygons(positions, np.stack([v, v + n + 1, v + n + 2, v + 1], axis=1))
