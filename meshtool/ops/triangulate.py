"""Ear-cutting triangulation of arbitrary polygons.

    triangulate(mesh, quality=False) -> Mesh
        mesh     Mesh with F faces, C corners (any degrees >= 3)
        quality  among the ears, cut the one with the largest minimum angle first; convex quads
                 take the diagonal with the larger minimum angle
        returns  Mesh with sum(deg - 2) triangles: the triangles of face f replace it in place (input
                 face order); every triangle corner keeps its position/texcoord/normal index, every
                 triangle its face's object, group, material and smoothing group; lines, points and
                 all vertex arrays unchanged

    triangulate_polygon(points, quality=False) -> int64 (n - 2, 3)
        points   (n, 2) or (n, 3) float, one polygon's corners in order
        returns  triangles as indices into points, with the polygon's orientation (for (n, 2) input:
                 counter-clockwise triangles for a counter-clockwise polygon, clockwise for clockwise)

How each face is cut (every path uses only the face's own corners, n - 2 triangles):
  * triangles stay;
  * quads, all at once (numpy): the diagonal 0-2 unless one of its triangles is not positively
    oriented about the quad's Newell normal, then 1-3 (so a concave quad is split along its inside
    diagonal);
  * n-gons are projected onto the plane of their Newell normal (`geometry.face_vectors`); strictly
    convex ones (all turns left, total turning 2 pi) are fanned from their first corner (numpy,
    all at once); the rest go to the native ear cutter (`_earcut.earcut_batch`, one nogil call,
    a spatial grid over the reflex corners so 100k-corner polygons stay fast);
  * a polygon of (numerically) zero area is fanned from its first corner.
Polygons that are not simple (self-intersecting; or zero net area without being degenerate) still
get n - 2 triangles by a fallback rule (the most convex remaining corner is cut when no ear exists;
a quad with no non-inverting diagonal keeps 0-2) and are counted in one warning.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InputError, warn
from ..mesh import CORNER_ARRAYS, FACE_ATTRIBUTES, Mesh, gather_ranges
from .geometry import face_vectors

# |Newell vector| below this times the polygon's squared size: zero area (noise of a line's cross sums)
ZERO_AREA_EPS = 1e-13


def triangulate(mesh: Mesh, quality: bool = False) -> Mesh:
    """A triangle mesh with the same surface; see the module docstring."""
    corners, tri_count, not_simple = triangulate_corners(mesh, quality)
    if not_simple.any():
        warn(f"{int(not_simple.sum())} polygon(s) are not simple (self-intersecting): triangulated "
             "by a fallback rule, some of their triangles overlap or are inverted")
    flat = corners.reshape(-1)
    changes = {name: getattr(mesh, name)[flat] for name in CORNER_ARRAYS}
    changes.update({name: np.repeat(getattr(mesh, name), tri_count) for name in FACE_ATTRIBUTES})
    changes["face_start"] = np.arange(0, 3 * len(corners) + 1, 3, dtype=np.int64)
    # the result owns its arrays: copy what is not rebuilt (vertex arrays, lines, points, names)
    for f in dataclasses.fields(mesh):
        if f.name not in changes:
            value = getattr(mesh, f.name)
            changes[f.name] = value.copy() if isinstance(value, (np.ndarray, list)) else value
    return Mesh(**changes)


def triangulate_corners(mesh: Mesh, quality: bool = False):
    """The triangulation as corner indices, without building a mesh.

        corners     int64 (T, 3)  original corner ids of each triangle, face by face in input order
        tri_count   int64 (F,)    triangles per face (degree - 2)
        not_simple  bool  (F,)    faces found not simple (cut by the fallback rule)
    """
    deg = mesh.face_degrees()
    nf = len(deg)
    tri_count = deg - 2
    tri_start = np.zeros(nf + 1, dtype=np.int64)
    np.cumsum(tri_count, out=tri_start[1:])
    corners = _fan_corners(mesh.face_start, tri_count, tri_start)
    not_simple = np.zeros(nf, dtype=bool)

    quads = np.flatnonzero(deg == 4)
    if len(quads):
        use_13, bad = _quad_diagonals(mesh, quads, quality)
        q = quads[use_13]
        fs = mesh.face_start[q]
        slot = tri_start[q]
        corners[slot] = np.stack([fs + 1, fs + 2, fs + 3], 1)
        corners[slot + 1] = np.stack([fs + 1, fs + 3, fs], 1)
        not_simple[quads] = bad

    ngons = np.flatnonzero(deg > 4)
    if len(ngons):
        not_simple[ngons] = _cut_ngons(mesh, ngons, deg, tri_start, corners, quality)
    return corners, tri_count, not_simple


def triangulate_polygon(points, quality: bool = False) -> np.ndarray:
    """int64 (n - 2, 3) triangles of one polygon, as indices into points (n, 2) or (n, 3)."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise InputError(f"a polygon must be an (n, 2) or (n, 3) array of points, got shape {pts.shape}")
    n = len(pts)
    if n < 3:
        raise InputError(f"a polygon needs at least 3 corners, got {n}")
    if not np.isfinite(pts).all():
        raise InputError("a polygon corner has a non-finite coordinate")
    if pts.shape[1] == 2:
        flip = _shoelace2(pts) < 0
        # cut a clockwise polygon mirrored (counter-clockwise): its triangles come out clockwise
        pts = np.column_stack([pts, np.zeros(n)])
        if flip:
            pts[:, 1] = -pts[:, 1]
    mesh = Mesh.from_polygons(pts, [np.arange(n)])
    return triangulate(mesh, quality=quality).corner_position.reshape(-1, 3)


# ---------------------------------------------------------------------------------------------


def _fan_corners(face_start, tri_count, tri_start) -> np.ndarray:
    """int64 (T, 3) the fan (c0, c_j+1, c_j+2) of every face, as original corner ids."""
    total = int(tri_start[-1])
    face_of_tri = np.repeat(np.arange(len(tri_count), dtype=np.int64), tri_count)
    first = face_start[:-1][face_of_tri]
    j = np.arange(total, dtype=np.int64) - tri_start[:-1][face_of_tri]
    out = np.empty((total, 3), dtype=np.int64)
    out[:, 0] = first
    out[:, 1] = first + j + 1
    out[:, 2] = first + j + 2
    return out


def _triple(a, b, c):
    """float64 (k,) rowwise a . (b x c)."""
    return (a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
            + a[:, 1] * (b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2])
            + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]))


def _quad_diagonals(mesh: Mesh, quads: np.ndarray, quality: bool):
    """(use_13 bool (Q,), not_simple bool (Q,)) which diagonal each quad is split along.

    Orientations are taken about the quad's Newell vector, which for a quad is d02 x d13 (equal to
    `face_vectors`), so this is the 2D test on the quad projected onto its plane.
    """
    cp = mesh.corner_position[gather_ranges(mesh.face_start[quads], np.full(len(quads), 4))]
    p = mesh.positions[cp].reshape(-1, 4, 3)
    p0, p1, p2, p3 = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    d02 = p2 - p0
    d13 = p3 - p1
    normal = np.cross(d02, d13)
    e01 = p1 - p0
    e03 = p3 - p0
    e12 = p2 - p1
    e10 = -e01
    # twice the projected signed areas of the four triangles the two diagonals can make
    t012 = _triple(normal, e01, d02)
    t023 = _triple(normal, d02, e03)
    t123 = _triple(normal, e12, d13)
    t130 = _triple(normal, d13, e10)
    ok02 = (t012 > 0) & (t023 > 0)
    ok13 = (t123 > 0) & (t130 > 0)
    use_13 = ~ok02 & ok13
    # neither diagonal strictly good: take one that inverts nothing (zero-area triangles allowed)
    weak = ~ok02 & ~ok13
    if weak.any():
        w02 = (t012 >= 0) & (t023 >= 0)
        w13 = (t123 >= 0) & (t130 >= 0)
        use_13 |= weak & ~w02 & w13
    if quality:
        both = ok02 & ok13
        if both.any():
            b = np.flatnonzero(both)
            pb = p[b]
            c0, c1, c2, c3 = pb[:, 0], pb[:, 1], pb[:, 2], pb[:, 3]
            q02 = np.minimum(_min_angles(c0, c1, c2), _min_angles(c0, c2, c3))
            q13 = np.minimum(_min_angles(c1, c2, c3), _min_angles(c1, c3, c0))
            use_13[b] = q13 > q02
    not_simple = np.zeros(len(quads), dtype=bool)
    if weak.any():
        w = np.flatnonzero(weak)
        inverted = ~(((t012 >= 0) & (t023 >= 0)) | ((t123 >= 0) & (t130 >= 0)))[w]
        # a zero net area quad is a bow tie unless its corners are collinear
        zero = np.sqrt(np.einsum("ij,ij->i", normal[w], normal[w])) <= ZERO_AREA_EPS * (
            np.einsum("ij,ij->i", d02[w], d02[w]) + np.einsum("ij,ij->i", d13[w], d13[w]))
        if zero.any():
            z = w[zero]
            inverted[zero] = ~_collinear(p[z].reshape(-1, 3), np.arange(0, 4 * len(z) + 1, 4))
        not_simple[w] = inverted
    return use_13, not_simple


def _min_angles(a, b, c):
    """float64 (k,) the smallest angle of each triangle (a, b, c), rows of (k, 3) arrays."""
    def angle(p, q, r):
        u, v = q - p, r - p
        return np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))
    return np.minimum(np.minimum(angle(a, b, c), angle(b, c, a)), angle(c, a, b))


def _collinear(points, start) -> np.ndarray:
    """bool (P,) polygons (CSR over points (C, 3)) whose corners lie on one line (or one point)."""
    deg = np.diff(start)
    first = np.repeat(points[start[:-1]], deg, axis=0)
    rel = points - first
    dist2 = np.einsum("ij,ij->i", rel, rel)
    # the corner farthest from the first gives the line's direction
    far = np.zeros(len(deg), dtype=np.int64)
    for k in range(len(deg)):  # only zero-area polygons come here (rare)
        far[k] = start[k] + int(np.argmax(dist2[start[k]:start[k + 1]]))
    direction = np.repeat(rel[far], deg, axis=0)
    off = np.cross(rel, direction)
    off2 = np.einsum("ij,ij->i", off, off)
    size2 = dist2[far]
    worst = np.maximum.reduceat(off2, start[:-1]) if len(off2) else np.zeros(0)
    # |off| = distance from the line x |direction|: collinear when distance <= 1e-10 x size
    return worst <= 1e-20 * size2 * size2


def _shoelace2(xy) -> float:
    x, y = xy[:, 0] - xy[0, 0], xy[:, 1] - xy[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _cut_ngons(mesh, ngons, deg, tri_start, corners, quality) -> np.ndarray:
    """Triangulate the faces `ngons` (degree > 4) into `corners`; returns bool (len(ngons),) not simple."""
    sub = mesh.select_faces(ngons)
    sub_deg = deg[ngons]
    corner_ids = gather_ranges(mesh.face_start[ngons], sub_deg)     # original corner of each row
    normal = face_vectors(sub)
    p = mesh.positions[sub.corner_position]
    start = sub.face_start
    origin = np.repeat(p[start[:-1]], sub_deg, axis=0)
    rel = p - origin
    size2 = np.maximum.reduceat(np.einsum("ij,ij->i", rel, rel), start[:-1])
    length = np.sqrt(np.einsum("ij,ij->i", normal, normal))
    zero = length <= ZERO_AREA_EPS * sub_deg * size2
    not_simple = np.zeros(len(ngons), dtype=bool)
    if zero.any():
        # fanned (already in `corners`); a bow tie of zero net area is not simple, a line is fine
        z = np.flatnonzero(zero)
        zs = np.zeros(len(z) + 1, dtype=np.int64)
        np.cumsum(sub_deg[z], out=zs[1:])
        zp = p[gather_ranges(start[z], sub_deg[z])]
        not_simple[z] = ~_collinear(zp, zs)

    # project onto the plane of the Newell normal: (u, v, n) right-handed, so the polygon is
    # counter-clockwise in (u, v)
    keep = np.flatnonzero(~zero)
    if len(keep) == 0:
        return not_simple
    n_hat = normal[keep] / length[keep, None]
    helper = np.zeros_like(n_hat)
    helper[np.arange(len(keep)), np.argmin(np.abs(n_hat), axis=1)] = 1.0
    u = np.cross(n_hat, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(n_hat, u)
    kdeg = sub_deg[keep]
    rows = gather_ranges(start[keep], kdeg)
    krel = rel[rows]
    uc = np.repeat(u, kdeg, axis=0)
    vc = np.repeat(v, kdeg, axis=0)
    xy = np.empty((len(rows), 2))
    xy[:, 0] = np.einsum("ij,ij->i", krel, uc)
    xy[:, 1] = np.einsum("ij,ij->i", krel, vc)
    kstart = np.zeros(len(keep) + 1, dtype=np.int64)
    np.cumsum(kdeg, out=kstart[1:])

    nxt = np.arange(1, len(rows) + 1)
    nxt[kstart[1:] - 1] = kstart[:-1]
    prv = np.empty_like(nxt)
    prv[nxt] = np.arange(len(rows))
    e_in = xy - xy[prv]
    e_out = xy[nxt] - xy
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    dot = np.einsum("ij,ij->i", e_in, e_out)
    # every turn strictly left (so no repeated corner, no spike): the total turning 2 pi k is
    # well defined, k = 1 is a convex polygon, k > 1 winds around more than once (a pentagram)
    all_left = np.minimum.reduceat(cross, kstart[:-1]) > 0
    turning = np.add.reduceat(np.arctan2(cross, dot), kstart[:-1])
    wound = all_left & (turning > 3 * np.pi)
    convex = all_left & ~wound
    cut = np.arange(len(keep)) if quality else np.flatnonzero(~convex)
    if len(cut) == 0:
        return not_simple
    wound_cut = wound[cut]

    from ._earcut import earcut_batch

    cdeg = kdeg[cut]
    crow = gather_ranges(kstart[cut], cdeg)
    cstart = np.zeros(len(cut) + 1, dtype=np.int64)
    np.cumsum(cdeg, out=cstart[1:])
    tri_rows, flags = earcut_batch(xy[crow], cstart, quality)
    faces = ngons[keep[cut]]
    slots = gather_ranges(tri_start[faces], deg[faces] - 2)
    corners[slots] = corner_ids[rows[crow[tri_rows]]]
    not_simple[keep[cut]] = (flags >= 2) | wound_cut
    return not_simple
