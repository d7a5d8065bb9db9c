"""Per-face geometry any op needs: Newell normals, areas, signed volume.

    mesh            Mesh with F faces, C corners
    face_vector     float64 (F, 3) Newell vector: sum over corners of (p_i - o) x (p_i+1 - o),
                    o the face's first corner; its length is twice the polygon's area and its
                    direction the polygon's normal, for any (even concave or non-planar) polygon
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh


def face_vectors(mesh: Mesh) -> np.ndarray:
    """float64 (F, 3) Newell vectors (length = 2 x area, direction = normal by the right-hand rule)."""
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros((0, 3))
    p = mesh.positions[mesh.corner_position]
    if mesh.is_triangle_mesh():
        t = p.reshape(-1, 3, 3)
        return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    origin = np.repeat(p[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
    rel = p - origin
    cross = np.cross(rel, rel[mesh.corner_next()])
    return np.add.reduceat(cross, mesh.face_start[:-1], axis=0)


def face_areas(mesh: Mesh, vectors: np.ndarray | None = None) -> np.ndarray:
    """float64 (F,) polygon areas (the vector area's length; exact for planar polygons)."""
    v = face_vectors(mesh) if vectors is None else vectors
    return 0.5 * np.sqrt(np.einsum("ij,ij->i", v, v))


def face_unit_normals(mesh: Mesh, vectors: np.ndarray | None = None) -> np.ndarray:
    """float64 (F, 3) unit face normals; a zero-area face gets (0, 0, 0)."""
    v = face_vectors(mesh) if vectors is None else vectors
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    out = np.zeros_like(v)
    ok = length > 0
    out[ok] = v[ok] / length[ok, None]
    return out


def signed_volume(mesh: Mesh) -> float:
    """Signed enclosed volume by the divergence theorem over a fan of every face.

    Meaningful for a closed surface; positive when the faces are oriented outward.
    """
    if mesh.n_faces == 0:
        return 0.0
    p = mesh.positions[mesh.corner_position]
    # fan (c0, c_i, c_i+1) for every corner i that is neither the face's first nor its last
    first = np.repeat(mesh.face_start[:-1], mesh.face_degrees())
    nxt = mesh.corner_next()
    ci = np.arange(mesh.n_corners)
    fan = (ci != first) & (nxt != first)
    a, b, c = p[first[fan]], p[ci[fan]], p[nxt[fan]]
    # relative to the bbox centre, so large offsets do not cost precision
    centre = 0.5 * (mesh.positions.min(axis=0) + mesh.positions.max(axis=0))
    a, b, c = a - centre, b - centre, c - centre
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def face_signed_volumes(mesh: Mesh, centre: np.ndarray | None = None) -> np.ndarray:
    """float64 (F,) each face's signed volume term (the cone from `centre` over the face, by a fan).

    Summed over a closed, outward-oriented surface they give its enclosed volume (positive);
    summed per closed component they give each component's. centre defaults to the bbox centre.
    """
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros(0)
    if centre is None:
        centre = 0.5 * (mesh.positions.min(axis=0) + mesh.positions.max(axis=0))
    p = mesh.positions[mesh.corner_position] - centre
    first = np.repeat(mesh.face_start[:-1], mesh.face_degrees())
    nxt = mesh.corner_next()
    ci = np.arange(mesh.n_corners)
    fan = (ci != first) & (nxt != first)
    terms = np.einsum("ij,ij->i", p[first[fan]], np.cross(p[ci[fan]], p[nxt[fan]])) / 6.0
    return np.bincount(mesh.corner_face()[fan], weights=terms, minlength=nf)
