"""Reference computation for `transform --crosscheck`: the textbook formulas in plain numpy.

Written apart from ops/transform.py on purpose (homogeneous coordinates for the positions, a
linear solve instead of an inverse for the normals, its own volume and closedness), so that the
two agree only if both are right.

    crosscheck_transform(mesh, result, M) -> list of crosscheck result dicts
        mesh     the input Mesh; result  the transformed Mesh; M  (4, 4) the composed matrix
"""

from __future__ import annotations

import numpy as np

from .topology import closed


def reference_positions(positions: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """(V, 3): [p 1] M^T in homogeneous coordinates, divided by the fourth component."""
    homogeneous = np.hstack([positions, np.ones((len(positions), 1))]) @ np.asarray(matrix).T
    return homogeneous[:, :3] / homogeneous[:, 3:4]


def reference_normals(normals: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """(N, 3): n' solving A^T n' = n (so n' = A^-T n), scaled to unit length (zero stays zero)."""
    a = np.asarray(matrix)[:3, :3]
    if len(normals) == 0:
        return np.zeros((0, 3))
    out = np.linalg.solve(a.T, normals.T).T
    # scale by the largest component first: np.linalg.norm of a 1e-300 vector underflows to 0
    big = np.abs(out).max(axis=1, keepdims=True)
    out = np.divide(out, big, out=np.zeros_like(out), where=big > 0)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0)


def _volume(mesh) -> float:
    """Signed volume: sum over fan triangles (c0, ci, ci+1) of det[a, b, c] / 6."""
    total = 0.0
    p = mesh.positions[mesh.corner_position]
    start = mesh.face_start
    for k in range(3, int(np.diff(start).max()) + 1 if mesh.n_faces else 0):
        faces = np.flatnonzero(np.diff(start) == k)
        if not len(faces):
            continue
        corners = start[faces][:, None] + np.arange(k)[None, :]
        q = p[corners]
        for i in range(1, k - 1):
            total += np.linalg.det(np.stack([q[:, 0], q[:, i], q[:, i + 1]], axis=1)).sum() / 6.0
    return float(total)


def crosscheck_transform(mesh, result, matrix) -> list[dict]:
    matrix = np.asarray(matrix, dtype=np.float64)
    out = []
    if len(mesh.positions):
        ref = reference_positions(mesh.positions, matrix)
        scale = max(1.0, float(np.abs(ref).max()))
        deviation = float(np.abs(result.positions - ref).max()) / scale
        out.append({"what": "positions", "reference": "numpy homogeneous [p 1] M^T / w",
                    "deviation": deviation, "tolerance": 1e-12, "ok": bool(deviation <= 1e-12),
                    "note": "max abs difference / max(1, largest coordinate)"})
    if len(mesh.normals):
        ref = reference_normals(mesh.normals, matrix)
        deviation = float(np.abs(result.normals - ref).max())
        out.append({"what": "normals", "reference": "numpy solve(A^T, n), normalized",
                    "deviation": deviation, "tolerance": 1e-12, "ok": deviation <= 1e-12})
    affine = bool((matrix[3] == [0, 0, 0, 1]).all())
    if affine and closed(mesh.face_start, mesh.corner_position):
        before, after = _volume(mesh), _volume(result)
        expected = abs(np.linalg.det(matrix[:3, :3])) * before
        deviation = abs(after - expected) / max(abs(expected), 1e-300)
        out.append({"what": "signed volume (outward faces stay outward)",
                    "reference": "numpy fan determinants x |det A|", "deviation": deviation,
                    "tolerance": 1e-9, "ok": bool(deviation <= 1e-9),
                    "note": f"before {before:.6g}, after {after:.6g}, expected {expected:.6g}"})
    return out
