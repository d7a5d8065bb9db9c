"""uv-check's layout checks: overlap, seams, islands (with coverage), padding (definitions:
meshtool.ops.uv). Each check_NAME(ctx) -> the check's report dict, or None when it does not apply.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import coverage as uv_coverage
from . import overlap as uv_overlap
from .context import UVContext, once
from .topology import UVTopology

# an overlap counts when its area is > this x the smaller triangle's (documented in meshtool.ops.uv)
OVERLAP_REL_TOL = 1e-9


@once
def candidates(ctx: UVContext):
    """(i, j) every pair of UV triangles that may share interior, within one face too (a
    self-intersecting polygon's triangles may overlap: coverage needs them; overlap drops them)."""
    k = len(ctx.tri_face)
    whole = k == ctx.nf and ctx.triangle_mesh  # tri_face is then arange(K) already
    return uv_overlap.candidate_pairs(ctx.tri_uv, ctx.tri_face if whole else np.arange(k), ctx.tri_signed,
                                      ctx.backend)


class Overlaps(NamedTuple):
    tri_pairs: np.ndarray   # int64 (T, 2) overlapping triangle pairs (ti < tj), sorted
    tri_area: np.ndarray    # float64 (T,) their overlap areas
    pairs: np.ndarray       # int64 (P, 2) overlapping face pairs (a < b)
    area: np.ndarray        # float64 (P,) summed overlap area of each face pair
    face: np.ndarray        # bool (F,) faces in some pair
    same_island: np.ndarray  # bool (P,) both faces in one island


@once
def overlaps(ctx: UVContext) -> Overlaps:
    ti, tj, tri_area, _, _ = uv_overlap.overlapping_triangles(
        ctx.tri_uv, ctx.tri_face, OVERLAP_REL_TOL, ctx.backend, signed_area=ctx.tri_signed,
        candidates=candidates(ctx))
    pairs, pair_area = _face_pairs(ctx.tri_face[ti], ctx.tri_face[tj], tri_area, ctx.nf)
    face_overlap = np.zeros(ctx.nf, dtype=bool)
    face_overlap[pairs.ravel()] = True
    fi = ctx.face_island
    same_island = fi[pairs[:, 0]] == fi[pairs[:, 1]] if len(pairs) else np.zeros(0, bool)
    return Overlaps(np.stack([ti, tj], axis=1), tri_area, pairs, pair_area, face_overlap, same_island)


def check_overlap(ctx: UVContext) -> dict:
    o = overlaps(ctx)
    n, listed = len(o.pairs), ctx.listed
    return {"ok": n == 0, "count": int(n), "area": float(o.area.sum()),
            "within_island": int(o.same_island.sum()), "between_islands": int(n - o.same_island.sum()),
            "face_count": int(o.face.sum()), "faces": ctx.first(o.face),
            "self_intersecting": int(len(ctx.not_simple)),
            "self_intersecting_faces": ctx.not_simple[:listed].tolist(), "pairs": o.pairs[:listed].tolist()}


def check_seams(ctx: UVContext) -> dict:
    topo, seam_tol = ctx.topo, float(ctx.opts["seam_tolerance"])
    mismatched = _seam_mismatch(topo, seam_tol)
    return {"ok": not mismatched.any(), "count": topo.seam_count, "length_3d": topo.seam_length,
            "mismatched": int(mismatched.sum()), "tolerance": seam_tol,
            "mismatched_edges": topo.seam_edges[mismatched][:ctx.listed].tolist()}


def check_islands(ctx: UVContext) -> dict:
    cand_i, cand_j = candidates(ctx)
    coverage, tile_coverage = _coverage(ctx.corner_uv, ctx.tri_face, ctx.tri_uv, ctx.tri_signed,
                                        cand_i, cand_j, ctx.mesh, ctx.opts["udim"], ctx.backend)
    min_cov = float(ctx.opts["min_coverage"])
    mirrored = int((ctx.island_sign < 0).sum())
    result = {"ok": coverage >= min_cov, "count": int(ctx.n_islands), "coverage": coverage,
              "min_coverage": min_cov, "mirrored": mirrored}
    if tile_coverage is not None:
        result["tile_coverage"] = tile_coverage
    return result


def check_padding(ctx: UVContext) -> dict | None:
    if ctx.opts["resolution"] is None:
        return None
    o = overlaps(ctx)
    return _padding(ctx.topo, ctx.corner_uv, ctx.corner_next, ctx.corner_face, ctx.face_island, ctx.n_islands,
                    o.pairs, o.same_island, ctx.island_scale, ctx.island_uv, ctx.opts, ctx.listed)


def _seam_mismatch(topo: UVTopology, tolerance: float) -> np.ndarray:
    """bool (S,) seam edges whose sides' UV lengths differ by more than tolerance x the longest."""
    longest = np.full(topo.seam_count, -np.inf)
    shortest = np.full(topo.seam_count, np.inf)
    np.maximum.at(longest, topo.seam_of, topo.seam_uv_length)
    np.minimum.at(shortest, topo.seam_of, topo.seam_uv_length)
    return (longest - shortest) > tolerance * longest



def _face_pairs(fa, fb, area, nf):
    """Triangle pairs -> unique face pairs (P, 2) (a < b) with summed areas (P,)."""
    if not len(fa):
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    a, b = np.minimum(fa, fb), np.maximum(fa, fb)
    key = a * max(nf, 1) + b
    uniq, inverse = np.unique(key, return_inverse=True)
    total = np.bincount(inverse.ravel(), weights=area, minlength=len(uniq))
    return np.stack([uniq // max(nf, 1), uniq % max(nf, 1)], axis=1).astype(np.int64), total


def _coverage(corner_uv, tri_face, tri_uv, tri_signed, cand_i, cand_j, mesh, udim, backend):
    """(coverage, tile coverage dict or None): the area of the union of the UV triangles inside the
    unit square; with udim, inside the tile of each face's UV centroid, per UDIM tile used, and
    their mean. cand_i, cand_j: every pair of triangles that may share interior."""
    if not len(tri_face):
        return 0.0, ({} if udim else None)
    if not udim:
        area = uv_coverage.union_areas(tri_uv, tri_signed, np.zeros(len(tri_face), np.int64),
                                       np.zeros((1, 2)), cand_i, cand_j, backend)
        return float(area[0]), None
    deg = mesh.face_degrees()
    centroid = np.add.reduceat(corner_uv, mesh.face_start[:-1], axis=0) / deg[:, None]
    face_tile = np.floor(centroid)
    valid = (face_tile[:, 0] >= 0) & (face_tile[:, 0] <= 9) & (face_tile[:, 1] >= 0)
    face_no = np.where(valid, 1001 + face_tile[:, 0] + 10 * face_tile[:, 1], 0).astype(np.int64)
    tri_no = face_no[tri_face]
    numbers, tri_tile = np.unique(tri_no, return_inverse=True)
    tri_tile = tri_tile.ravel().astype(np.int64)
    tile_lo = np.stack([(numbers - 1001) % 10, (numbers - 1001) // 10], axis=1).astype(np.float64)
    used = tri_no > 0  # triangles of faces outside the UDIM range count nowhere
    if not used.all():
        tri_signed = np.where(used, tri_signed, 0.0)
        both = used[cand_i] & used[cand_j]
        cand_i, cand_j = cand_i[both], cand_j[both]
    area = uv_coverage.union_areas(tri_uv, tri_signed, tri_tile, tile_lo, cand_i, cand_j, backend)
    tiles = {str(int(n)): float(a) for n, a in zip(numbers, area, strict=True) if n > 0}
    coverage = float(np.mean(list(tiles.values()))) if tiles else 0.0
    return coverage, tiles


def _padding(topo, corner_uv, corner_next, corner_face, face_island, n_islands, pairs, same_island,
             island_scale, island_uv, opts, listed):
    resolution = float(opts["resolution"])
    need_px = float(opts["padding"])
    density = resolution * island_scale
    # an island of no 3D area has no texel density (0 or inf: the spread would be NaN, not JSON)
    positive = density[(island_uv > 0) & (density > 0) & np.isfinite(density)]
    dens = {"min": None, "max": None, "mean": None, "spread": None}
    if len(positive):
        dens = {"min": float(positive.min()), "max": float(positive.max()), "mean": float(positive.mean()),
                "spread": float(positive.max() / positive.min())}
    result = {"ok": True, "count": 0, "min_gap_px": None, "padding_px": need_px, "resolution": resolution,
              "islands": [], "texel_density": dens, "island_density": density[:listed].tolist()}
    spread_limit = opts["max_density_spread"]
    if spread_limit is not None:
        result["max_density_spread"] = float(spread_limit)
    if n_islands < 2:
        result["ok"] = spread_limit is None or dens["spread"] is None or dens["spread"] <= spread_limit
        return result
    # the UV segment of each UV-boundary half-edge, labelled by its island
    boundary = topo.he_corner[~topo.he_interior]
    seg = np.stack([corner_uv[boundary], corner_uv[corner_next[boundary]]], axis=1)
    labels = face_island[corner_face[boundary]]
    # overlapping faces of different islands: gap 0
    ia = face_island[pairs[~same_island, 0]] if len(pairs) else np.zeros(0, np.int64)
    ib = face_island[pairs[~same_island, 1]] if len(pairs) else np.zeros(0, np.int64)
    close_a, close_b = [np.minimum(ia, ib)], [np.maximum(ia, ib)]
    min_gap = 0.0 if len(ia) else np.inf
    radius = max(need_px, 0.0) / resolution
    if radius > 0:
        la, lb, gap = uv_overlap.label_gaps(seg, labels, radius)
        close_a.append(la)
        close_b.append(lb)
        if len(gap):
            min_gap = min(min_gap, float(gap.min()))
    # nothing closer than the padding: widen the search until the closest pair turns up
    span = float(np.max(seg.max(axis=(0, 1)) - seg.min(axis=(0, 1)))) if len(seg) else 0.0
    r = radius if radius > 0 else 1.0 / resolution
    while not np.isfinite(min_gap) and len(seg):
        r *= 4.0
        _, _, gap = uv_overlap.label_gaps(seg, labels, r)
        if len(gap):
            min_gap = float(gap.min())
        elif r > 2.0 * span + 1.0:
            break
    ca, cb = np.concatenate(close_a), np.concatenate(close_b)
    close = np.unique(np.stack([ca, cb], axis=1), axis=0) if len(ca) else np.zeros((0, 2), np.int64)
    result["count"] = int(len(close))
    result["islands"] = close[:listed].tolist()
    result["min_gap_px"] = float(min_gap * resolution) if np.isfinite(min_gap) else None
    ok = len(close) == 0
    if spread_limit is not None and dens["spread"] is not None:
        ok &= dens["spread"] <= spread_limit
    result["ok"] = ok
    return result
