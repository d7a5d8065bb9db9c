"""Per-face geometry any op needs: Newell normals, areas, signed volume, and the exact rescaling
that keeps all of it inside float64's range.

    mesh            Mesh with F faces, C corners
    face_vector     float64 (F, 3) Newell vector: sum over corners of (p_i - o) x (p_i+1 - o),
                    o the face's first corner; its length is twice the polygon's area and its
                    direction the polygon's normal, for any (even concave or non-planar) polygon

    scale_exponent(points) -> k        int: max |coordinate| x 2^-k lies in [0.5, 1) (0: no points,
                                       all zero); multiplying by 2^-k is exact (no rounding)
    unit_scaled(points) -> (P, k)      points x 2^-k (the array itself when k == 0)
    volume_parts(mesh) -> (v, e)       the signed volume is v x 2^e: v computed in coordinates
                                       relative to the bbox centre and scaled by 2^-k (e = 3k),
                                       so it neither overflows (1e300 coordinates) nor underflows
    signed_volume(mesh) -> float       v x 2^e as a float: +-inf beyond 1.8e308, 0 below 5e-324
    volume_text(v, e) -> str           '8e+600' whether or not float64 can hold it
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh

_TINY = float(np.finfo(np.float64).tiny)  # the smallest normal float64, 2.2e-308


def scale_exponent(points: np.ndarray) -> int:
    """k such that max |points| x 2^-k is in [0.5, 1); 0 for no points or all zero."""
    if points.size == 0:
        return 0
    top = float(np.abs(points).max())
    if not (top > 0 and np.isfinite(top)):
        return 0
    return int(np.frexp(top)[1])


def unit_scaled(points: np.ndarray) -> tuple[np.ndarray, int]:
    """(points x 2^-k, k), k = scale_exponent(points): largest magnitude in [0.5, 1), exact."""
    k = scale_exponent(points)
    if k == 0:
        return points, 0
    return np.ldexp(points, -k), k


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


def volume_parts(mesh: Mesh) -> tuple[float, int]:
    """(v, e): the signed volume is v x 2^e (see signed_volume), v a finite float.

    Each fan triangle (a, b, c) contributes det(a, b, c) / 6, a product of three coordinates: at
    1e103 it overflows, at 1e-103 it underflows. Computed relative to the bbox centre (a large
    offset costs no precision) and scaled by the power of two that brings the largest relative
    coordinate into [0.5, 1) (exact: it changes no rounding), every term is at most 1 in size.
    """
    if mesh.n_faces == 0:
        return 0.0, 0
    p = mesh.positions[mesh.corner_position]
    first, ci, nxt = fan_triangle_corners(mesh)
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    # lo/2 + hi/2: the centre without overflowing at +-1.8e308; the differences from it are at most
    # (hi - lo) / 2, representable; computed as p/2 - centre/2 then doubled, they cannot overflow
    centre = 0.5 * lo + 0.5 * hi
    rel = 0.5 * p - 0.5 * centre
    k = scale_exponent(rel)
    if k:
        rel = np.ldexp(rel, -k)
    a, b, c = rel[first], rel[ci], rel[nxt]
    # rel is (p - centre) / 2^(k + 1): the volume scales by the cube of that
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0), 3 * (k + 1)


def signed_volume(mesh: Mesh) -> float:
    """Signed enclosed volume by the divergence theorem over a fan of every face.

    Meaningful for a closed surface; positive when the faces are oriented outward. A volume beyond
    float64's range comes back as +-inf (or 0 when it is below 5e-324): volume_parts has it exactly.
    """
    v, e = volume_parts(mesh)
    with np.errstate(over="ignore", under="ignore"):
        return float(np.ldexp(v, e))


def volume_representable(v: float, e: int) -> bool:
    """True when v x 2^e is a normal float64 (or exactly 0): no overflow, no precision lost."""
    if v == 0:
        return True
    with np.errstate(over="ignore", under="ignore"):
        x = abs(float(np.ldexp(v, e)))
    return bool(np.isfinite(x) and x >= _TINY)


def volume_text(v: float, e: int, digits: int = 6) -> str:
    """v x 2^e in decimal ('8e+600'), also where float64 cannot hold it."""
    if volume_representable(v, e):
        return f"{float(np.ldexp(v, e)):.{digits}g}"
    log10 = np.log10(abs(v)) + e * np.log10(2.0)
    exp10 = int(np.floor(log10))
    mantissa = 10.0 ** (log10 - exp10)
    if round(mantissa, digits - 1) >= 10:
        mantissa, exp10 = mantissa / 10, exp10 + 1
    return f"{'-' if v < 0 else ''}{mantissa:.{digits}g}e{exp10:+d}"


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
    first, ci, nxt = fan_triangle_corners(mesh)
    terms = np.einsum("ij,ij->i", p[first], np.cross(p[ci], p[nxt])) / 6.0
    return np.bincount(mesh.corner_face()[ci], weights=terms, minlength=nf)


def fan_triangle_corners(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first, middle, next) int64 (C - 2F,) corners of the fan (c0, c_i, c_i+1) of every face: one
    triangle per corner i that is neither its face's first nor its last (the volume terms' fan)."""
    first = np.repeat(mesh.face_start[:-1], mesh.face_degrees())
    nxt = mesh.corner_next()
    ci = np.arange(mesh.n_corners)
    fan = (ci != first) & (nxt != first)
    return first[fan], ci[fan], nxt[fan]
