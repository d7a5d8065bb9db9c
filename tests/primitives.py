"""Primitive shapes with every OBJ attribute, for the tests, the benchmarks and the fuzz seeds (not part
of the package: tests import it as `primitives`, bench/ and fuzz/ as `tests.primitives` from the
repository root).

    uv_sphere(n_theta, n_phi, center, radius) -> Mesh
        closed lat-long sphere: n_theta - 1 rings of n_phi positions plus two poles; quads split
        in two, pole fans; texcoords u = phi / 2pi, v = 1 - theta / pi with a seam column
        (u = 0 and u = 1 are different texcoords of the same positions) and one texcoord per pole
        triangle; unit normals per position. 2 * n_phi * (n_theta - 1) triangles.
"""

from __future__ import annotations

import numpy as np

from meshtool.mesh import Mesh


def uv_sphere(n_theta: int = 24, n_phi: int = 32, center=(0.0, 0.0, 0.0), radius: float = 1.0) -> Mesh:
    """Closed UV sphere: lat-long quads split in two, pole fans; texcoords (u = phi / 2pi, v = 1 -
    theta / pi) with a seam column and per-pole-triangle pole texcoords; unit normals per position."""
    theta = np.linspace(0, np.pi, n_theta + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, n_phi + 1)[:-1]
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    unit = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], -1).reshape(-1, 3)
    unit = np.vstack([unit, [[0, 0, 1], [0, 0, -1]]])
    rows, cols = n_theta - 1, n_phi
    north, south = rows * cols, rows * cols + 1
    uu, vv = np.meshgrid(np.arange(cols + 1) / cols, 1 - np.arange(1, n_theta) / n_theta, indexing="xy")
    tex = np.stack([uu, vv], -1).reshape(-1, 2)
    pole_t = len(tex)
    mid = (np.arange(cols) + 0.5) / cols
    tex = np.vstack([tex, np.stack([mid, np.ones(cols)], 1), np.stack([mid, np.zeros(cols)], 1)])
    tcols = cols + 1
    i, j = np.arange(rows - 1)[:, None], np.arange(cols)[None, :]
    jn = (j + 1) % cols
    q = np.stack([i * cols + j, (i + 1) * cols + j, (i + 1) * cols + jn, i * cols + jn], -1).reshape(-1, 4)
    qt = np.stack([i * tcols + j, (i + 1) * tcols + j, (i + 1) * tcols + j + 1, i * tcols + j + 1],
                  -1).reshape(-1, 4)
    j = np.arange(cols)
    jn = (j + 1) % cols
    last, last_t = (rows - 1) * cols, (rows - 1) * tcols
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]], np.stack([np.full(cols, north), j, jn], 1),
                          np.stack([np.full(cols, south), last + jn, last + j], 1)])
    ttri = np.concatenate([qt[:, [0, 1, 2]], qt[:, [0, 2, 3]], np.stack([pole_t + j, j, j + 1], 1),
                           np.stack([pole_t + cols + j, last_t + j + 1, last_t + j], 1)])
    return Mesh.from_triangles(np.asarray(center, float) + radius * unit, tri, texcoords=tex,
                               face_texcoords=ttri, normals=unit, face_normals=tri)
