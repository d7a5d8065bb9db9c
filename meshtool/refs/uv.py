"""References for uv-check --crosscheck: libigl's doublearea, brute-force exact polygon clipping,
and shapely's polygon union for coverage.

    crosscheck_uv(mesh, analysis) -> list[dict]      the rows common.print_crosscheck prints
    igl_face_areas(mesh, analysis) -> (uv (F,), 3d (F,))  per-face signed UV / 3D areas summed
                                     from igl.doublearea over the analysis' triangles
    brute_force_overlaps(tri_uv, tri_face, rel_tol) -> dict {(ti, tj): area}
                                     every pair of triangles, exact rational Sutherland-Hodgman
                                     (fractions.Fraction, plain Python): no grid, no floating-point
                                     predicates, so it shares nothing with meshtool.ops.uv.overlap
    brute_force_subset(tri_uv, found_pairs) -> (indices, description)
                                     the triangles the brute force compares: all, or a window
    window(tri_uv, centre, size) -> int64   the `size` triangles nearest `centre`, in index order
    pairs_within(subset, k, pairs, area) -> ({(ti, tj): area}, areas)
                                     the reported pairs inside `subset`, renumbered to it

What is compared:
  flipped / degenerate  the face sets meshtool reports vs the same definitions applied to libigl's
                        areas (the island partition is meshtool's: islands are not what is checked)
  overlap               total area and the set of overlapping triangle pairs vs the brute force;
                        on a mesh with more than BRUTE_FORCE_LIMIT triangles, on a window of that
                        many triangles (around the first overlap found, else the layout's centre)
  coverage              the reported coverage (and each tile's, with udim) vs shapely.unary_union
                        of the UV triangles, intersected with the unit square (or each face's
                        tile: the tile of its UV centroid); skipped with a note without shapely
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

BRUTE_FORCE_LIMIT = 1500
COVERAGE_TOLERANCE = 1e-9
# The documented definition of an overlap (meshtool.ops.uv, "overlap"): two triangles overlap when
# the area they share is > OVERLAP_REL_TOL x the smaller triangle's area. Kept here on its own so
# the reference states the definition it checks instead of reading meshtool's constant.
OVERLAP_REL_TOL = 1e-9


def igl_face_areas(mesh, analysis):
    import igl

    tri = analysis.tri_corner
    nf = mesh.n_faces
    if not len(tri):
        return np.zeros(nf), np.zeros(nf)
    uv2 = igl.doublearea(np.ascontiguousarray(analysis.corner_uv), np.ascontiguousarray(tri))
    p3 = mesh.positions[mesh.corner_position]
    a3 = igl.doublearea(np.ascontiguousarray(p3), np.ascontiguousarray(tri))
    uv = np.bincount(analysis.tri_face, weights=np.ravel(uv2), minlength=nf) / 2.0
    d3 = np.bincount(analysis.tri_face, weights=np.ravel(a3), minlength=nf) / 2.0
    return uv, d3


def _classify(face_uv, island, area_uv, area_3d, tol):
    """(degenerate, flipped) bool (F,) by uv-check's definitions from the given areas."""
    n_islands = int(island.max()) + 1 if (island >= 0).any() else 0
    lab = island[face_uv]
    w = np.abs(area_uv)
    i_uv = np.bincount(lab, weights=w[face_uv], minlength=n_islands)
    i_3d = np.bincount(lab, weights=area_3d[face_uv], minlength=n_islands)
    i_signed = np.bincount(lab, weights=area_uv[face_uv], minlength=n_islands)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(i_3d > 0, i_uv / i_3d, 0.0)
    total_3d = area_3d[face_uv].sum()
    mesh_ratio = w[face_uv].sum() / total_3d if total_3d > 0 else 0.0
    mean_3d = total_3d / max(int(face_uv.sum()), 1)
    zero_3d = face_uv & (area_3d <= tol * mean_3d)
    ref = np.where(ratio > tol * mesh_ratio, ratio, mesh_ratio)
    face_ref = np.zeros(len(face_uv))
    face_ref[face_uv] = ref[lab]
    degenerate = face_uv & ~zero_3d & (w <= tol * area_3d * face_ref)
    sign = np.zeros(len(face_uv))
    sign[face_uv] = np.where(i_signed >= 0, 1.0, -1.0)[lab]
    flipped = face_uv & ~zero_3d & ~degenerate & (area_uv != 0) & (np.sign(area_uv) != sign)
    return degenerate, flipped


# ------------------------------------------------------------------------------ exact clipping
def _exact_clip_area(a, b):
    """Exact area of triangle b clipped by counter-clockwise triangle a (lists of Fraction pairs)."""
    poly = list(b)
    for e in range(3):
        ax, ay = a[e]
        bx, by = a[(e + 1) % 3]
        out = []
        n = len(poly)
        for k in range(n):
            px, py = poly[k]
            qx, qy = poly[(k + 1) % n]
            dp = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
            dq = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
            if dp >= 0:
                out.append((px, py))
            if (dp > 0 > dq) or (dp < 0 < dq):
                t = dp / (dp - dq)
                out.append((px + t * (qx - px), py + t * (qy - py)))
        poly = out
        if len(poly) < 3:
            return Fraction(0)
    area = Fraction(0)
    for k in range(len(poly)):
        x0, y0 = poly[k]
        x1, y1 = poly[(k + 1) % len(poly)]
        area += x0 * y1 - x1 * y0
    return area / 2


def brute_force_overlaps(tri_uv: np.ndarray, tri_face: np.ndarray, rel_tol: float = 1e-9) -> dict:
    """{(ti, tj): area} for every pair of triangles of different faces overlapping by more than
    rel_tol x the smaller one's area. All pairs; closed bounding boxes that do not even touch
    are skipped (their intersection is empty), everything else is clipped exactly."""
    k = len(tri_uv)
    frac = [[(Fraction(float(x)), Fraction(float(y))) for x, y in t] for t in tri_uv]
    area = []
    for t in range(k):
        (x0, y0), (x1, y1), (x2, y2) = frac[t]
        s = ((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)) / 2
        if s < 0:
            frac[t] = [frac[t][0], frac[t][2], frac[t][1]]
        area.append(abs(s))
    lo, hi = tri_uv.min(axis=1), tri_uv.max(axis=1)
    touch = ((lo[:, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[:, None, 0])
             & (lo[:, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[:, None, 1]))
    ii, jj = np.nonzero(np.triu(touch, 1))
    out = {}
    for i, j in zip(ii.tolist(), jj.tolist(), strict=True):
        if tri_face[i] == tri_face[j] or area[i] == 0 or area[j] == 0:
            continue
        inter = _exact_clip_area(frac[i], frac[j])
        if inter > Fraction(rel_tol) * min(area[i], area[j]):
            out[(i, j)] = float(inter)
    return out


# ------------------------------------------------------------------------------ coverage
def shapely_coverage(mesh, tri_corner: np.ndarray, tri_face: np.ndarray, udim: bool):
    """(coverage, {tile number: coverage} or None) by shapely: the union of the UV triangles
    (tri_corner (K, 3) corner indices, tri_face (K,) their faces) inside the unit square, or with
    udim inside the tile of each face's UV centroid, per UDIM tile and their mean."""
    import shapely

    if not len(tri_corner):
        return 0.0, ({} if udim else None)
    uv = mesh.texcoords[:, :2][np.maximum(mesh.corner_texcoord, 0)]  # corners without: not used
    polys = shapely.polygons(uv[tri_corner])
    if not udim:
        union = shapely.unary_union(polys)
        return float(shapely.area(shapely.intersection(union, shapely.box(0.0, 0.0, 1.0, 1.0)))), None
    start = mesh.face_start
    centroid = np.add.reduceat(uv, start[:-1], axis=0) / np.diff(start)[:, None]
    tile = np.floor(centroid[tri_face]).astype(np.int64)
    valid = (tile[:, 0] >= 0) & (tile[:, 0] <= 9) & (tile[:, 1] >= 0)
    tiles = {}
    for tx, ty in np.unique(tile[valid], axis=0).tolist():
        mine = valid & (tile[:, 0] == tx) & (tile[:, 1] == ty)
        union = shapely.unary_union(polys[mine])
        square = shapely.box(float(tx), float(ty), tx + 1.0, ty + 1.0)
        tiles[str(1001 + tx + 10 * ty)] = float(shapely.area(shapely.intersection(union, square)))
    return (float(np.mean(list(tiles.values()))) if tiles else 0.0), tiles


def _coverage_rows(mesh, analysis) -> list[dict]:
    what, reference = "coverage", "shapely.unary_union of the UV triangles"
    try:
        import shapely  # noqa: F401
    except ImportError:
        return [{"what": what, "reference": reference, "deviation": 0.0, "tolerance": COVERAGE_TOLERANCE,
                 "ok": True, "note": "skipped: shapely is not installed (pip install shapely)"}]
    islands = analysis.report["checks"]["islands"]
    cov, tiles = shapely_coverage(mesh, analysis.tri_corner, analysis.tri_face, analysis.options["udim"])
    dev = abs(islands["coverage"] - cov)
    note = f"meshtool {islands['coverage']:.12g}, shapely {cov:.12g}"
    if tiles is not None:
        ours = islands.get("tile_coverage", {})
        if set(ours) != set(tiles):
            dev = float("inf")
        else:
            dev = max([dev] + [abs(ours[t] - tiles[t]) for t in tiles])
        note += f" (mean of {len(tiles)} tiles, each compared)"
    return [{"what": what, "reference": reference, "deviation": dev, "tolerance": COVERAGE_TOLERANCE,
             "ok": dev <= COVERAGE_TOLERANCE, "note": note}]


def window(tri_uv: np.ndarray, centre: np.ndarray, size: int) -> np.ndarray:
    """int64 the `size` triangles whose centroids are nearest `centre`, in index order."""
    d = np.linalg.norm(tri_uv.mean(axis=1) - centre, axis=1)
    return np.sort(np.argsort(d, kind="stable")[:size])


def brute_force_subset(tri_uv: np.ndarray, found_pairs: np.ndarray):
    """(triangle indices, description) the brute force compares: all of them, or a window of
    BRUTE_FORCE_LIMIT around the first overlapping pair meshtool reported (`found_pairs`, data from
    the analysis), else around the layout's centre."""
    k = len(tri_uv)
    if k <= BRUTE_FORCE_LIMIT:
        return np.arange(k), f"all {k} triangles"
    centre = (tri_uv[found_pairs[0, 0]].mean(axis=0) if len(found_pairs)
              else np.median(tri_uv.reshape(-1, 2), axis=0))
    return window(tri_uv, centre, BRUTE_FORCE_LIMIT), f"window of {BRUTE_FORCE_LIMIT} of {k} triangles"


def pairs_within(subset: np.ndarray, k: int, pairs: np.ndarray, area: np.ndarray):
    """({(ti, tj): area} of the reported triangle pairs with both triangles in `subset`, renumbered
    to positions in it, and their areas (P,))."""
    local = np.full(k, -1, dtype=np.int64)
    local[subset] = np.arange(len(subset))
    li, lj = local[pairs[:, 0]], local[pairs[:, 1]]
    keep = (li >= 0) & (lj >= 0)
    li, lj, area = li[keep], lj[keep], np.asarray(area)[keep]
    return dict(zip(zip(li.tolist(), lj.tolist(), strict=True), area.tolist(), strict=True)), area


def crosscheck_uv(mesh, analysis) -> list[dict]:
    """The crosscheck rows of `analysis` (meshtool.ops.uv.UVAnalysis: read as data only)."""
    results = []
    tol = float(analysis.options["degenerate_tolerance"])
    uv_area, d3_area = igl_face_areas(mesh, analysis)
    degenerate, flipped = _classify(analysis.face_uv, analysis.face_island, uv_area, d3_area, tol)
    for name, ours, theirs in (("flipped faces", analysis.face_flipped, flipped),
                               ("degenerate faces", analysis.face_degenerate, degenerate)):
        differ = int((ours != theirs).sum())
        results.append({"what": name, "reference": "igl.doublearea of the UV mesh",
                        "deviation": float(differ), "tolerance": 0.0, "ok": differ == 0,
                        "note": f"meshtool {int(ours.sum())}, libigl {int(theirs.sum())}, "
                                f"{differ} faces classified differently"})

    tri_uv = analysis.corner_uv[analysis.tri_corner]
    tri_face = analysis.tri_face
    k = len(tri_uv)
    subset, where = brute_force_subset(tri_uv, analysis.overlap_tri_pairs)
    sub_uv, sub_face = tri_uv[subset], tri_face[subset]
    reference = brute_force_overlaps(sub_uv, sub_face, OVERLAP_REL_TOL)
    ours, area = pairs_within(subset, k, analysis.overlap_tri_pairs, analysis.overlap_tri_area)
    ref_total = float(sum(reference.values()))
    our_total = float(area.sum())
    scale = max(ref_total, float(np.abs(analysis.face_area_uv).sum()) / max(mesh.n_faces, 1), 1e-300)
    dev = abs(our_total - ref_total) / scale
    results.append({"what": "overlap area", "reference": "brute-force exact polygon clipping",
                    "deviation": dev, "tolerance": 1e-9, "ok": dev <= 1e-9,
                    "note": f"{where}: meshtool {our_total:.6g}, reference {ref_total:.6g}"})
    differ = len(set(ours) ^ set(reference))
    results.append({"what": "overlapping triangle pairs", "reference": "brute-force exact polygon clipping",
                    "deviation": float(differ), "tolerance": 0.0, "ok": differ == 0,
                    "note": f"{where}: meshtool {len(ours)}, reference {len(reference)}"})
    if k <= BRUTE_FORCE_LIMIT:
        # the report itself (face pairs, summed) against the reference
        rep = analysis.report["checks"]["overlap"]
        faces_ref = {}
        for (i, j), a in reference.items():
            key = (min(tri_face[i], tri_face[j]), max(tri_face[i], tri_face[j]))
            faces_ref[key] = faces_ref.get(key, 0.0) + a
        dev = abs(rep["area"] - ref_total) / scale
        ok = rep["count"] == len(faces_ref) and dev <= 1e-9
        results.append({"what": "reported overlap (face pairs, area)", "reference": "brute force",
                        "deviation": dev + abs(rep["count"] - len(faces_ref)), "tolerance": 1e-9, "ok": ok,
                        "note": f"meshtool {rep['count']} pairs, reference {len(faces_ref)}"})
    results += _coverage_rows(mesh, analysis)
    return results
