"""Crosscheck of `triangulate` against mapbox_earcut, manifold3d.triangulate and pyvista.

    crosscheck_triangulation(mesh, result, max_polygons=20000) -> list of crosscheck dicts
        mesh     the input Mesh (F faces)
        result   triangulate(mesh): sum(deg - 2) triangles, face f's triangles consecutive, in order

Every polygon (degree > 3; an even sample when there are more than max_polygons) is projected onto
the plane of its Newell normal here, independently of meshtool.ops. Polygons that are simple (no
two non-adjacent sides touch or cross, checked here with a grid of side bounding boxes) and of
non-zero area are compared: meshtool's projected triangles must cover the polygon's shoelace area
with relative error <= 1e-9, none inverted (the first row); and their area must agree with each
reference's within 1e-9 (one row per reference) on the polygons where that reference's own
triangles cover the polygon exactly and none is inverted. Where a reference gets a polygon wrong
(VTK does on large concave outlines) it is counted in the note, not held against meshtool.
Zero-area and non-simple polygons are counted in the notes, not compared (their area is undefined).
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh

TOLERANCE = 1e-9


def crosscheck_triangulation(mesh: Mesh, result: Mesh, max_polygons: int = 20000) -> list[dict]:
    import manifold3d
    import mapbox_earcut

    deg = mesh.face_degrees()
    tri_start = np.zeros(len(deg) + 1, dtype=np.int64)
    np.cumsum(deg - 2, out=tri_start[1:])
    polys = np.flatnonzero(deg > 3)
    total = len(polys)
    if total > max_polygons:
        polys = np.unique(np.linspace(0, total - 1, max_polygons).round().astype(np.int64))
        polys = np.flatnonzero(deg > 3)[polys]
    sampled = f"{len(polys)} of {total} polygons" if len(polys) < total else f"{total} polygons"

    ours_cover, ours_inverted = 0.0, 0
    dev = {"mapbox_earcut": 0.0, "manifold3d.triangulate": 0.0, "pyvista triangulate": 0.0}
    ref_cover = dict.fromkeys(dev, 0.0)
    ref_inverted = dict.fromkeys(dev, 0)
    ref_failed = dict.fromkeys(dev, 0)
    skipped_zero = skipped_nonsimple = compared = 0
    pv_tris = _pyvista_triangles(mesh, polys)
    for k, f in enumerate(polys):
        pos = mesh.positions[mesh.corner_position[mesh.face_start[f]:mesh.face_start[f + 1]]]
        frame = _plane_frame(pos)
        if frame is None:
            skipped_zero += 1
            continue
        xy = _project(pos, frame)
        area = _shoelace(xy)
        if not is_simple(xy):
            skipped_nonsimple += 1
            continue
        compared += 1
        ours_pts = result.positions[result.corner_position[3 * tri_start[f]:3 * tri_start[f + 1]]]
        ours = _tri_areas(_project(ours_pts, frame).reshape(-1, 3, 2))
        ours_cover = max(ours_cover, abs(np.abs(ours).sum() - area) / area)
        ours_inverted += int((ours < -1e-12 * area).sum())
        n = len(xy)
        refs = {
            "mapbox_earcut": xy[mapbox_earcut.triangulate_float64(xy, np.array([n], np.uint32))
                                .reshape(-1, 3)],
            "manifold3d.triangulate": xy[np.asarray(manifold3d.triangulate([xy])).reshape(-1, 3)],
            "pyvista triangulate": _project(pv_tris[k].reshape(-1, 3), frame).reshape(-1, 3, 2),
        }
        for name, tri_xy in refs.items():
            a = _tri_areas(tri_xy)
            cover = abs(np.abs(a).sum() - area) / area
            inverted = int((a < -1e-12 * area).sum())
            ref_cover[name] = max(ref_cover[name], cover)
            ref_inverted[name] += inverted
            if cover > TOLERANCE or inverted:
                # the reference itself got this polygon wrong: it cannot judge ours
                ref_failed[name] += 1
                continue
            dev[name] = max(dev[name], abs(np.abs(ours).sum() - np.abs(a).sum()) / area)

    skipped = []
    if skipped_zero:
        skipped.append(f"{skipped_zero} zero-area skipped")
    if skipped_nonsimple:
        skipped.append(f"{skipped_nonsimple} not simple skipped")
    where = f"{compared} simple polygons compared ({', '.join([sampled, *skipped])})"
    results = [{
        "what": "area cover of every simple polygon (projected, relative)",
        "reference": "its shoelace area",
        "deviation": ours_cover, "tolerance": TOLERANCE,
        "ok": ours_cover <= TOLERANCE and ours_inverted == 0,
        "note": f"{where}; {ours_inverted} inverted triangles",
    }]
    for name in dev:
        results.append({
            "what": "triangle area per polygon",
            "reference": name,
            "deviation": dev[name], "tolerance": TOLERANCE,
            "ok": dev[name] <= TOLERANCE and ours_inverted == 0,
            "note": f"reference's own cover error {ref_cover[name]:.3g}, {ref_inverted[name]} inverted"
                    + (f", wrong on {ref_failed[name]} polygon(s), not compared there"
                       if ref_failed[name] else "")
                    + f"; ours {ours_inverted} inverted",
        })
    return results


def _pyvista_triangles(mesh: Mesh, polys: np.ndarray) -> list[np.ndarray]:
    """pyvista's triangles (as (t, 3, 3) point arrays) for each polygon in `polys`."""
    import pyvista as pv

    if len(polys) == 0:
        return []
    deg = mesh.face_degrees()[polys]
    from ..mesh import gather_ranges

    corners = mesh.corner_position[gather_ranges(mesh.face_start[polys], deg)]
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum(deg, out=offsets[1:])
    cells = np.insert(corners, offsets[:-1], deg)
    poly = pv.PolyData(mesh.positions, cells)
    poly.cell_data["polygon"] = np.arange(len(polys))
    tri = poly.triangulate()
    owner = np.asarray(tri.cell_data["polygon"])
    conn = tri.faces.reshape(-1, 4)[:, 1:]
    pts = np.asarray(tri.points)[conn]                       # (T, 3, 3)
    order = np.argsort(owner, kind="stable")
    bounds = np.searchsorted(owner[order], np.arange(len(polys) + 1))
    return [pts[order[bounds[i]:bounds[i + 1]]] for i in range(len(polys))]


def _plane_frame(pos):
    """(origin, u, v) spanning the plane of the Newell normal (u, v, n right-handed), or None for
    a polygon of zero area."""
    origin = pos[0]
    rel = pos - origin
    newell = np.cross(rel, np.roll(rel, -1, axis=0)).sum(axis=0)
    length = np.linalg.norm(newell)
    size2 = (rel * rel).sum(axis=1).max()
    if not length > 1e-13 * len(pos) * size2:
        return None
    n = newell / length
    helper = np.zeros(3)
    helper[np.argmin(np.abs(n))] = 1.0
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return origin, u, np.cross(n, u)


def _project(points, frame):
    origin, u, v = frame
    rel = points - origin
    return np.stack([rel @ u, rel @ v], axis=-1)


def _shoelace(xy) -> float:
    x, y = xy[:, 0] - xy[0, 0], xy[:, 1] - xy[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _tri_areas(t) -> np.ndarray:
    """float64 (T,) signed areas of triangles t (T, 3, 2)."""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _orient(a, b, c):
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def is_simple(xy) -> bool:
    """True when the closed polygon xy (n, 2) (repeated consecutive corners ignored) has no two
    non-adjacent sides that touch or cross, and no side folding back onto the next (a spike)."""
    keep = np.any(xy != np.roll(xy, -1, axis=0), axis=1)
    p = xy[keep]
    n = len(p)
    if n < 3:
        return False
    a, b = p, np.roll(p, -1, axis=0)
    # adjacent sides: a fold-back (collinear, opposite direction) is not simple
    e, e_next = b - a, np.roll(b - a, -1, axis=0)
    cross = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    if np.any((cross == 0) & ((e * e_next).sum(axis=1) < 0)):
        return False
    i, j = _candidate_pairs(a, b)
    if len(i) == 0:
        return True
    o1 = _orient(a[i], b[i], a[j])
    o2 = _orient(a[i], b[i], b[j])
    o3 = _orient(a[j], b[j], a[i])
    o4 = _orient(a[j], b[j], b[i])
    lo_i, hi_i = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
    lo_j, hi_j = np.minimum(a[j], b[j]), np.maximum(a[j], b[j])
    boxes = np.all((lo_i <= hi_j) & (lo_j <= hi_i), axis=1)
    # closed segments meet: each straddles (or touches) the other's line, bounding boxes overlap
    # (the box test settles the collinear case)
    meet = (o1 * o2 <= 0) & (o3 * o4 <= 0) & boxes
    return not bool(meet.any())


def _candidate_pairs(a, b):
    """Pairs (i < j) of non-adjacent sides whose bounding boxes share a grid cell."""
    n = len(a)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    extent = np.maximum(hi.max(axis=0) - lo.min(axis=0), 1e-300)
    cells_per_axis = max(1, int(np.sqrt(n)))
    inv = cells_per_axis / extent
    c0 = np.clip(((lo - lo.min(axis=0)) * inv).astype(np.int64), 0, cells_per_axis - 1)
    c1 = np.clip(((hi - lo.min(axis=0)) * inv).astype(np.int64), 0, cells_per_axis - 1)
    span = (c1 - c0 + 1)
    count = span[:, 0] * span[:, 1]
    if count.sum() > 64 * n + 1024:
        # long sides everywhere: test all pairs (fine for the polygon sizes where this happens)
        i, j = np.triu_indices(n, 1)
    else:
        side = np.repeat(np.arange(n), count)
        k = np.arange(len(side)) - np.repeat(np.cumsum(count) - count, count)
        cx = np.repeat(c0[:, 0], count) + k % np.repeat(span[:, 0], count)
        cy = np.repeat(c0[:, 1], count) + k // np.repeat(span[:, 0], count)
        cell = cy * cells_per_axis + cx
        order = np.lexsort((side, cell))
        cell, side = cell[order], side[order]
        ii, jj = [], []
        for gap in range(1, len(cell)):
            same = cell[gap:] == cell[:-gap]
            if not same.any():
                break
            ii.append(side[:-gap][same])
            jj.append(side[gap:][same])
        if not ii:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        i = np.concatenate(ii)
        j = np.concatenate(jj)
        key = np.unique(np.minimum(i, j) * n + np.maximum(i, j))
        i, j = key // n, key % n
    adjacent = (j - i == 1) | ((i == 0) & (j == n - 1)) | (i == j)
    return i[~adjacent], j[~adjacent]
