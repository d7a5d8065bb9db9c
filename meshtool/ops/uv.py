"""UV checks for asset pipelines: `meshtool.uv_check(mesh, **options) -> dict`.

    mesh      Mesh with F faces (any degree), C corners, per-corner texcoords (corner_texcoord)
    returns   {"path": None, "faces": F, "ok": bool, "checks": {NAME: {"ok", "count", "severity", ...}}}
              NAME in missing, out_of_range, degenerate, flipped, overlap, seams, islands, stretch,
              and padding when `resolution` is given.

Definitions (every check looks only at faces whose corners all have texcoords, "UV faces"):

- UV coordinates are the first two texcoord components. Texcoords with equal (u, v) are the same
  UV point, and positions with equal (x, y, z) the same 3D point ("welded"), so files that split
  vertices at seams (or repeat texcoords) give the same answers as files that share them.
- island: faces connected through shared wedges: corners with the same (welded) 3D position and
  the same (welded) UV, as Blender's UV islands. Stacked copies or mirrored halves that only share
  UV space, not 3D points with their UVs, are separate islands; a face whose corners were
  permuted stays in its island (and is flipped), as long as one corner still matches.
- UV border: a half-edge is on its island's UV border when no other face has the same 3D edge with
  the same UVs at both ends (seams and open boundaries); borders give the padding gaps.
- winding: a face's 3D winding is its corner order, so its UV signed area (shoelace) is positive
  when the UV image keeps that winding. An island's reference winding is the sign of the sum of its
  faces' signed UV areas (the area-weighted majority). An island whose reference is negative is a
  mirrored island (legitimate; reported, never failed); a face whose sign differs from its island's
  reference is flipped.
- degenerate: a face with non-zero 3D area whose |UV area| / 3D area is at most
  `degenerate_tolerance` times its island's UV/3D area ratio. An island whose own ratio is at most
  that tolerance times the whole mesh's has collapsed as a whole: its faces are measured against
  the mesh's ratio (so they are all degenerate). Faces with zero 3D area (at most the tolerance
  times the mean face area) are counted as `zero_3d`, not failed.
- overlap: pairs of faces whose UV polygons share interior with area > 1e-9 x the smaller
  triangle's (polygons are triangulated internally: fan when convex in UV, ear cutting otherwise);
  the area is the exact polygon-clipping area, summed over the triangle pairs of the two faces.
  Faces touching along an edge or at a corner do not overlap. Polygons whose UV outline crosses
  itself are counted as `self_intersecting` (reported, not failed: the pairs are between faces).
- seams: 3D edges (welded) with two or more UV-face sides whose UV endpoints differ. `length_3d`
  is their total 3D length; `mismatched` counts seam edges whose UV lengths on the different sides
  differ by more than `seam_tolerance` x the longer one.
- stretch: per triangle, the Jacobian J of the map from the triangle's own 3D plane to UV, with
  singular values s1 >= s2, divided by the island's scale sqrt(island UV area / island 3D area) so
  that a uniformly scaled island has no stretch. stretch = max(s1, 1/s2) (the largest length
  distortion in any direction, >= 1), area distortion = max(s1 s2, 1/(s1 s2)), angle distortion =
  s1/s2. A polygon reports its worst triangle. Degenerate faces are left out (reported there).
- padding (needs `resolution`): the smallest distance between UV boundary edges of different
  islands, in pixels (0 when faces of different islands overlap); `count` is the number of island
  pairs closer than `padding` pixels. texel density per island = resolution x the island's scale.
- islands: their count and coverage = the area of the union of the UV faces inside the unit
  square, in [0, 1]: stacked or overlapping faces count once, however many stack (exact: see
  meshtool.ops.uv_coverage). With `udim`, the union inside each tile used, a face counting in the
  tile of its UV centroid (clipped to it), and coverage = the mean over those tiles.
- out_of_range: faces with a texcoord outside [0, 1] (by more than `range_tolerance`); with `udim`,
  faces whose corners are not all in the tile of their centroid, or whose tile is not a UDIM tile
  (u in [0, 10), v >= 0).

Severity: a check whose "severity" is "warning" never makes "ok" false at the top level. By
default seams and islands only warn; everything else is an error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.geometry import face_areas
from ..errors import InputError
from ..mesh import Mesh, gather_ranges
from . import uv_coverage, uv_overlap

CHECKS = ("missing", "out_of_range", "degenerate", "flipped", "overlap", "seams", "islands",
          "stretch", "padding")
DEFAULT_WARN = ("seams", "islands")
DEFAULTS = {
    "resolution": None,          # texture size in pixels; enables the padding check
    "padding": 4.0,              # smallest allowed gap between islands, pixels
    "udim": False,
    "max_stretch": 4.0,          # largest allowed per-face length distortion (1 = none)
    "warn": None,                # checks that only warn (default DEFAULT_WARN)
    "fail": None,                # checks that fail (overrides warn)
    "degenerate_tolerance": 1e-6,
    "seam_tolerance": 0.01,
    "range_tolerance": 1e-6,
    "min_coverage": 0.0,
    "max_density_spread": None,  # largest allowed max/min texel density over islands
    "max_listed": 100,           # face indices / pairs listed per check
}
_OVERLAP_REL_TOL = 1e-9


@dataclass
class UVAnalysis:
    """Everything uv-check computed, per face, for plots and cross-checks.

    report          the uv_check dict
    face_uv         bool (F,)   all corners have texcoords
    face_island     int64 (F,)  island of each UV face, -1 for the others
    face_area_uv    float64 (F,) signed UV area;  face_area_3d float64 (F,) 3D area
    face_degenerate, face_zero_3d, face_flipped, face_out_of_range, face_overlap, face_stretched
                    bool (F,)
    face_stretch    float64 (F,) stretch (nan where not measured)
    island_sign     int64 (I,) +1 or -1 (mirrored)
    tri_corner      int64 (K, 3) corner indices of the internal triangulation; tri_face int64 (K,)
    corner_uv       float64 (C, 2) UV of each corner (0 where it has none)
    overlap_pairs   int64 (P, 2) overlapping face pairs; overlap_area float64 (P,)
    border_corner   int64 (B,) corners whose outgoing edge is on an island's UV border
    """

    report: dict
    face_uv: np.ndarray
    face_island: np.ndarray
    face_area_uv: np.ndarray
    face_area_3d: np.ndarray
    face_degenerate: np.ndarray
    face_zero_3d: np.ndarray
    face_flipped: np.ndarray
    face_out_of_range: np.ndarray
    face_overlap: np.ndarray
    face_stretched: np.ndarray
    face_stretch: np.ndarray
    island_sign: np.ndarray
    tri_corner: np.ndarray
    tri_face: np.ndarray
    corner_uv: np.ndarray
    overlap_pairs: np.ndarray
    overlap_area: np.ndarray
    border_corner: np.ndarray
    options: dict = field(default_factory=dict)


def uv_check(mesh: Mesh, **options) -> dict:
    """The uv-check report of `mesh` (the object `meshtool uv-check --json` prints).

    options (see DEFAULTS): resolution, padding, udim, max_stretch, warn, fail,
    degenerate_tolerance, seam_tolerance, range_tolerance, min_coverage, max_density_spread,
    max_listed, path (copied into the report).
    """
    return analyze_uv(mesh, **options).report


def resolve_options(options: dict) -> dict:
    """DEFAULTS updated by `options`; unknown names or check names raise ValueError."""
    unknown = set(options) - set(DEFAULTS) - {"path"}
    if unknown:
        raise ValueError(f"unknown uv_check option(s): {', '.join(sorted(unknown))}")
    opts = {**DEFAULTS, "path": None, **options}
    for key in ("warn", "fail"):
        names = opts[key]
        if isinstance(names, str):
            names = [names]
        names = list(DEFAULT_WARN if (key == "warn" and names is None) else (names or ()))
        bad = [n for n in names if n not in CHECKS]
        if bad:
            raise ValueError(f"unknown check name(s) in {key}: {', '.join(bad)} (have: {', '.join(CHECKS)})")
        opts[key] = names
    if opts["resolution"] is not None and not opts["resolution"] > 0:
        raise ValueError("resolution must be positive")
    return opts


def analyze_uv(mesh: Mesh, **options) -> UVAnalysis:
    """Run every UV check; the report plus the per-face arrays behind it (see UVAnalysis)."""
    opts = resolve_options(options)
    _check_finite(mesh)
    listed = int(opts["max_listed"])
    nf = mesh.n_faces
    deg = mesh.face_degrees()
    ct = mesh.corner_texcoord
    corner_face = mesh.corner_face()

    # ------------------------------------------------------------------ missing
    has = ct >= 0
    if has.all():
        n_has = deg
    else:
        n_has = np.bincount(corner_face, weights=has, minlength=nf).astype(np.int64)
    face_uv = n_has == deg
    missing = ~face_uv
    partial = missing & (n_has > 0)

    uv_all = np.ascontiguousarray(mesh.texcoords[:, :2])
    if has.all():
        corner_uv = uv_all[ct]
    else:
        corner_uv = np.zeros((mesh.n_corners, 2))
        corner_uv[has] = uv_all[ct[has]]
    corner_next = mesh.corner_next()
    corner_uv_face = face_uv[corner_face] if nf else np.zeros(0, bool)
    triangle_mesh = mesh.is_triangle_mesh()

    # ------------------------------------------------------------------ areas, triangles
    if triangle_mesh:  # the shoelace of a triangle is its one triangle's signed area (below)
        tri_corner, tri_face, not_simple = _triangulate_uv(mesh, corner_uv, face_uv, None)
    else:
        area_uv = _face_signed_uv_areas(mesh, corner_uv, corner_next)
        area_uv[~face_uv] = 0.0
        tri_corner, tri_face, not_simple = _triangulate_uv(mesh, corner_uv, face_uv, area_uv)
    whole = triangle_mesh and len(tri_face) == nf  # every face a UV triangle: views, no copies
    tri_uv = corner_uv.reshape(-1, 3, 2) if whole else corner_uv[tri_corner]
    tri_signed, tri_dbl, tri_s1, tri_s2 = _triangle_measures(mesh, tri_uv, None if whole else tri_corner)
    if triangle_mesh:
        area_uv = np.zeros(nf)
        area_uv[tri_face] = tri_signed
        area_3d = np.zeros(nf)
        area_3d[tri_face] = 0.5 * tri_dbl
    else:
        area_3d = face_areas(mesh)

    # ------------------------------------------------------------------ islands, seams
    topo = _uv_edge_topology(mesh, uv_all, corner_next, corner_uv_face, corner_face)
    n_islands, face_island = topo.n_islands, topo.face_island
    w_abs = np.abs(area_uv)
    lab = face_island[face_uv]
    island_uv = np.bincount(lab, weights=w_abs[face_uv], minlength=n_islands)
    island_3d = np.bincount(lab, weights=area_3d[face_uv], minlength=n_islands)
    island_signed = np.bincount(lab, weights=area_uv[face_uv], minlength=n_islands)
    island_sign = np.where(island_signed >= 0, 1, -1).astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        island_ratio = np.where(island_3d > 0, island_uv / island_3d, 0.0)
    island_scale = np.sqrt(island_ratio)

    # ------------------------------------------------------------------ degenerate
    tol = float(opts["degenerate_tolerance"])
    total_uv, total_3d = float(w_abs[face_uv].sum()), float(area_3d[face_uv].sum())
    mesh_ratio = total_uv / total_3d if total_3d > 0 else 0.0
    mean_3d = total_3d / max(int(face_uv.sum()), 1)
    zero_3d = face_uv & (area_3d <= tol * mean_3d)
    ref_ratio = np.where(island_ratio > tol * mesh_ratio, island_ratio, mesh_ratio)
    face_ref = np.zeros(nf)
    face_ref[face_uv] = ref_ratio[lab]
    degenerate = face_uv & ~zero_3d & (w_abs <= tol * area_3d * face_ref)

    # ------------------------------------------------------------------ flipped / mirrored
    face_sign = np.zeros(nf, dtype=np.int64)
    face_sign[face_uv] = island_sign[lab]
    measurable = face_uv & ~zero_3d & ~degenerate
    flipped = measurable & (np.sign(area_uv) != face_sign) & (area_uv != 0)
    mirrored_islands = np.flatnonzero(island_sign < 0)
    mirrored_faces = int(np.isin(face_island, mirrored_islands).sum()) if len(mirrored_islands) else 0

    # ------------------------------------------------------------------ out of range
    out_of_range, range_details = _out_of_range(mesh, corner_uv, corner_face, face_uv, opts)

    # ------------------------------------------------------------------ stretch
    face_stretch, face_area_dist, face_angle_dist = _stretch(
        tri_s1, tri_s2, tri_dbl, tri_signed, tri_face, area_3d, area_uv, measurable, face_island,
        island_scale, nf, triangle_mesh)
    max_stretch = float(opts["max_stretch"])
    stretched = np.nan_to_num(face_stretch, nan=0.0) > max_stretch

    # ------------------------------------------------------------------ overlap
    # every pair that may share interior, within one face too (a self-intersecting polygon's
    # triangles may overlap: coverage needs them; the overlap check drops them)
    cand_i, cand_j = uv_overlap.candidate_pairs(tri_uv, np.arange(len(tri_face)), tri_signed)
    ti, tj, tri_area, poly, poly_n = uv_overlap.overlapping_triangles(
        tri_uv, tri_face, _OVERLAP_REL_TOL, signed_area=tri_signed, candidates=(cand_i, cand_j))
    pairs, pair_area = _face_pairs(tri_face[ti], tri_face[tj], tri_area, nf)
    face_overlap = np.zeros(nf, dtype=bool)
    face_overlap[pairs.ravel()] = True
    same_island = face_island[pairs[:, 0]] == face_island[pairs[:, 1]] if len(pairs) else np.zeros(0, bool)

    # ------------------------------------------------------------------ coverage
    coverage, tile_coverage = _coverage(corner_uv, tri_face, tri_uv, tri_signed, cand_i, cand_j, mesh,
                                        opts["udim"])

    checks = {}
    checks["missing"] = {"ok": not missing.any(), "count": int(missing.sum()),
                         "partial": int(partial.sum()), "faces": _first(missing, listed)}
    checks["out_of_range"] = {"ok": not out_of_range.any(), "count": int(out_of_range.sum()),
                              **range_details, "faces": _first(out_of_range, listed)}
    checks["degenerate"] = {"ok": not degenerate.any(), "count": int(degenerate.sum()),
                            "zero_3d": int(zero_3d.sum()), "tolerance": tol,
                            "faces": _first(degenerate, listed)}
    checks["flipped"] = {"ok": not flipped.any(), "count": int(flipped.sum()),
                         "mirrored_islands": int(len(mirrored_islands)), "mirrored_faces": mirrored_faces,
                         "faces": _first(flipped, listed)}
    checks["overlap"] = {"ok": len(pairs) == 0, "count": int(len(pairs)), "area": float(pair_area.sum()),
                         "within_island": int(same_island.sum()),
                         "between_islands": int(len(pairs) - same_island.sum()),
                         "face_count": int(face_overlap.sum()), "faces": _first(face_overlap, listed),
                         "self_intersecting": int(len(not_simple)),
                         "self_intersecting_faces": not_simple[:listed].tolist(),
                         "pairs": pairs[:listed].tolist()}
    seam_tol = float(opts["seam_tolerance"])
    mismatched = _seam_mismatch(topo, seam_tol)
    checks["seams"] = {"ok": not mismatched.any(), "count": topo.seam_count,
                       "length_3d": topo.seam_length, "mismatched": int(mismatched.sum()),
                       "tolerance": seam_tol,
                       "mismatched_edges": topo.seam_edges[mismatched][:listed].tolist()}
    min_cov = float(opts["min_coverage"])
    checks["islands"] = {"ok": coverage >= min_cov, "count": int(n_islands), "coverage": coverage,
                         "min_coverage": min_cov, "mirrored": int(len(mirrored_islands))}
    if tile_coverage is not None:
        checks["islands"]["tile_coverage"] = tile_coverage
    valid = np.isfinite(face_stretch)
    checks["stretch"] = {"ok": not stretched.any(), "count": int(stretched.sum()),
                         "max_stretch": max_stretch, **_stats(face_stretch[valid]),
                         "area": _stats(face_area_dist[valid]), "angle": _stats(face_angle_dist[valid]),
                         "faces": _first(stretched, listed)}
    if opts["resolution"] is not None:
        checks["padding"] = _padding(topo, corner_uv, corner_next, corner_face, face_island, n_islands,
                                     pairs, same_island, island_scale, island_uv, opts, listed)
    warn_only = set(opts["warn"]) - set(opts["fail"])
    for name, check in checks.items():
        check["ok"] = bool(check["ok"])
        check["severity"] = "warning" if name in warn_only else "error"
    ok = all(c["ok"] or c["severity"] == "warning" for c in checks.values())
    report = {"path": opts["path"], "faces": int(nf), "ok": bool(ok), "checks": checks}
    return UVAnalysis(report=report, face_uv=face_uv, face_island=face_island, face_area_uv=area_uv,
                      face_area_3d=area_3d, face_degenerate=degenerate, face_zero_3d=zero_3d,
                      face_flipped=flipped, face_out_of_range=out_of_range, face_overlap=face_overlap,
                      face_stretched=stretched, face_stretch=face_stretch, island_sign=island_sign,
                      tri_corner=tri_corner, tri_face=tri_face, corner_uv=corner_uv,
                      overlap_pairs=pairs, overlap_area=pair_area,
                      border_corner=topo.he_corner[~topo.he_interior], options=opts)


# ====================================================================================== helpers
_LARGEST = 1e100  # beyond this a coordinate is garbage, and grid arithmetic would overflow


def _check_finite(mesh: Mesh) -> None:
    """InputError naming the first texcoord / position that is not finite or absurdly large."""
    for name in ("texcoords", "positions"):
        values = getattr(mesh, name)
        bad = ~np.isfinite(values) | (np.abs(values) > _LARGEST)
        if bad.any():
            row = int(np.argmax(bad.any(axis=1)))
            raise InputError(f"{name}[{row}] = {values[row].tolist()} is not a usable coordinate")


def _first(mask: np.ndarray, n: int) -> list[int]:
    return np.flatnonzero(mask)[:n].tolist()


def _stats(values: np.ndarray) -> dict:
    if not len(values):
        return {"max": None, "mean": None, "p95": None}
    return {"max": float(values.max()), "mean": float(values.mean()),
            "p95": float(np.percentile(values, 95))}


def _cross_norm(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """float64 (K,) |e1 x e2| of rows of (K, 3) vectors (component-wise: cheaper than np.cross)."""
    cx = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    cy = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    cz = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    return np.sqrt(cx * cx + cy * cy + cz * cz)


def _face_signed_uv_areas(mesh: Mesh, corner_uv: np.ndarray, corner_next: np.ndarray) -> np.ndarray:
    """float64 (F,) shoelace area of each face's UV polygon (relative to its first corner)."""
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros(0)
    if mesh.is_triangle_mesh():
        t = corner_uv.reshape(-1, 3, 2)
        return uv_overlap.signed_areas(t)
    origin = np.repeat(corner_uv[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
    rel = corner_uv - origin
    rn = rel[corner_next]
    cross = rel[:, 0] * rn[:, 1] - rel[:, 1] * rn[:, 0]
    return 0.5 * np.add.reduceat(cross, mesh.face_start[:-1])


def _triangulate_uv(mesh: Mesh, corner_uv, face_uv, area_uv):
    """(tri_corner (K, 3), tri_face (K,), not_simple (S,)) triangles of the UV faces, as corner
    indices, and the faces whose UV polygon is self-intersecting (cut by the ear cutter's fallback).

    Triangles are themselves; a polygon convex in UV is a fan from its first corner; any other
    polygon is ear-cut in UV (meshtool.ops.triangulate.triangulate_polygon), so the triangles tile
    the UV polygon exactly.
    """
    nf = mesh.n_faces
    deg = mesh.face_degrees()
    start = mesh.face_start[:-1]
    if mesh.is_triangle_mesh():
        faces = np.flatnonzero(face_uv)
        return (start[faces, None] + np.arange(3)).astype(np.int64), faces.astype(np.int64), faces[:0]
    # convex in UV: every turn has the sign of the polygon's area (or is zero)
    corner_face = mesh.corner_face()
    nxt = mesh.corner_next()
    prv = mesh.corner_prev()
    e_in = corner_uv - corner_uv[prv]
    e_out = corner_uv[nxt] - corner_uv
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    sign = np.sign(area_uv)[corner_face]
    bad_turn = (turn * sign < 0) | ((sign == 0) & (turn != 0))
    concave = np.bincount(corner_face[bad_turn], minlength=nf) > 0
    fan_faces = np.flatnonzero(face_uv & ~(concave & (deg > 3)))
    counts = deg[fan_faces] - 2
    tri_face = np.repeat(fan_faces, counts)
    k = np.arange(len(tri_face)) - np.repeat(np.cumsum(counts) - counts, counts)
    first = start[tri_face]
    tri_corner = np.stack([first, first + k + 1, first + k + 2], axis=1)
    ear_faces = np.flatnonzero(face_uv & concave & (deg > 3))
    not_simple = np.zeros(0, dtype=np.int64)
    if len(ear_faces):
        from .triangulate import triangulate_corners

        # the concave UV polygons as a flat mesh (u, v, 0), cut all at once by the ear cutter
        ear_deg = deg[ear_faces]
        corners = gather_ranges(start[ear_faces], ear_deg)
        flat = Mesh.from_polygons(np.column_stack([corner_uv[corners], np.zeros(len(corners))]),
                                  np.split(np.arange(len(corners)), np.cumsum(ear_deg)[:-1]))
        cut, tri_count, bad = triangulate_corners(flat)
        not_simple = ear_faces[bad]
        tri_corner = np.concatenate([tri_corner, corners[cut]])
        tri_face = np.concatenate([tri_face, np.repeat(ear_faces, tri_count)])
        order = np.argsort(tri_face, kind="stable")
        tri_corner, tri_face = tri_corner[order], tri_face[order]
    return tri_corner.astype(np.int64), tri_face.astype(np.int64), not_simple


@dataclass
class _UVTopology:
    """Half-edges of UV faces grouped by welded 3D edge and by (3D edge, UV pair) (_uv_edge_topology).

    he_corner      int64 (H,) the corner owning each half-edge (half-edges of UV faces, real edges)
    he_interior    bool (H,) another half-edge has the same 3D edge and the same UVs (not a UV border)
    link_a, link_b int64 (L,) faces joined through a shared wedge (numpy path; empty when native)
    seam_he        int64 (Hs,) the half-edges of seam edges; seam_of int64 (Hs,) their seam number
    seam_edges     int64 (S, 2) position indices (sorted) of each seam edge
    seam_length    total 3D length of the seam edges
    """

    he_corner: np.ndarray
    he_interior: np.ndarray
    link_a: np.ndarray
    link_b: np.ndarray
    seam_he: np.ndarray
    seam_of: np.ndarray
    seam_edges: np.ndarray
    seam_length: float
    seam_uv_length: np.ndarray  # float64 (Hs,) UV length of each seam half-edge
    n_islands: int = 0
    face_island: np.ndarray | None = None  # int64 (F,) island of each UV face, -1 for the others

    @property
    def seam_count(self) -> int:
        return len(self.seam_edges)


def _weld(values: np.ndarray) -> np.ndarray:
    """int64 (N,) an id per row such that exactly equal rows (0.0 == -0.0) share an id."""
    if not len(values):
        return np.zeros(0, dtype=np.int64)
    try:  # the native hash table of the weld op: O(N)
        from ..core.rows import unique_rows

        return unique_rows(values)[0]
    except ImportError:
        order = np.lexsort(values.T[::-1])
        sv = values[order] + 0.0
        new = np.ones(len(sv), dtype=bool)
        new[1:] = (sv[1:] != sv[:-1]).any(axis=1)
        ids = np.empty(len(sv), dtype=np.int64)
        ids[order] = np.cumsum(new) - 1
        return ids


def _uv_edge_topology(mesh: Mesh, uv_all, corner_next, corner_uv_face, corner_face,
                      native: bool = True) -> _UVTopology:
    """Half-edges, seams and islands of the UV faces (native single pass, or the numpy path)."""
    pos_id = _weld(mesh.positions)
    uv_id = _weld(np.ascontiguousarray(uv_all))
    kernel = None
    if native:
        from ..core.native import load

        kernel = load("meshtool.ops._uv", required=False)  # not built: numpy gives the same result
    cp, ct = mesh.corner_position, mesh.corner_texcoord
    if kernel is None:
        return _uv_edge_topology_numpy(mesh, uv_all, pos_id, uv_id, corner_next, corner_uv_face, corner_face)
    corner_uv_id = uv_id[ct] if len(uv_id) else np.zeros(len(ct), np.int64)
    if not corner_uv_face.all():
        corner_uv_id = np.where(corner_uv_face, corner_uv_id, 0)  # -1 would wrap; masked anyway
    he_corner, he_interior, he_seam, seam_first, n_islands, face_island = kernel.uv_edge_topology(
        pos_id[cp], corner_uv_id, corner_next, corner_face, corner_uv_face.view(np.uint8), mesh.n_faces)
    seam_he = np.flatnonzero(he_seam >= 0)
    return _finish_topology(mesh, uv_all, corner_next, he_corner, he_interior, seam_he, he_seam[seam_he],
                            seam_first, np.zeros(0, np.int64), np.zeros(0, np.int64), n_islands, face_island)


def _finish_topology(mesh, uv_all, corner_next, he_corner, he_interior, seam_he, seam_of, seam_first,
                     link_a, link_b, n_islands, face_island) -> _UVTopology:
    cp, ct = mesh.corner_position, mesh.corner_texcoord
    first_corner = he_corner[seam_first]
    a_pos, b_pos = cp[first_corner], cp[corner_next[first_corner]]
    d3 = mesh.positions[a_pos] - mesh.positions[b_pos]
    seam_length = float(np.sqrt(np.einsum("ij,ij->i", d3, d3)).sum())
    sc = he_corner[seam_he]
    duv = uv_all[ct[corner_next[sc]]] - uv_all[ct[sc]]
    return _UVTopology(he_corner=he_corner, he_interior=he_interior, link_a=link_a, link_b=link_b,
                       seam_he=seam_he, seam_of=seam_of,
                       seam_edges=np.sort(np.stack([a_pos, b_pos], axis=1), axis=1),
                       seam_length=seam_length, seam_uv_length=np.sqrt(np.einsum("ij,ij->i", duv, duv)),
                       n_islands=int(n_islands), face_island=face_island)


def _uv_edge_topology_numpy(mesh, uv_all, pos_id, uv_id, corner_next, corner_uv_face, corner_face):
    corners = np.flatnonzero(corner_uv_face)
    nxt = corner_next[corners]
    pa = pos_id[mesh.corner_position[corners]]
    pb = pos_id[mesh.corner_position[nxt]]
    ua = uv_id[mesh.corner_texcoord[corners]]
    ub = uv_id[mesh.corner_texcoord[nxt]]
    real = pa != pb  # a repeated position in one face is no edge
    if not real.all():
        corners, nxt, pa, pb, ua, ub = corners[real], nxt[real], pa[real], pb[real], ua[real], ub[real]
    # undirected: order each half-edge's ends by welded position, its UVs along
    swap = pa > pb
    lo_p, hi_p = np.where(swap, pb, pa), np.where(swap, pa, pb)
    lo_u, hi_u = np.where(swap, ub, ua), np.where(swap, ua, ub)
    # ids are < 2**53, so float64 holds them exactly for the hash table
    edge_id, edge_first = _weld_ids(np.stack([lo_p, hi_p], axis=1))
    side_id, side_first = _weld_ids(np.stack([lo_p, hi_p, lo_u, hi_u], axis=1))
    # islands: faces join through a shared wedge (welded position and welded UV of a corner)
    uv_corners = np.flatnonzero(corner_uv_face)
    wedge_id, wedge_first = _weld_ids(np.stack([pos_id[mesh.corner_position[uv_corners]],
                                                uv_id[mesh.corner_texcoord[uv_corners]]], axis=1))
    joined = wedge_first[wedge_id] != np.arange(len(uv_corners))
    link_a = corner_face[uv_corners[joined]]
    link_b = corner_face[uv_corners[wedge_first[wedge_id[joined]]]]
    side_count = np.bincount(side_id, minlength=len(side_first))
    interior = side_count[side_id] >= 2
    # a 3D edge is a seam when its sides carry two or more distinct UV pairs
    distinct = np.bincount(edge_id[side_first], minlength=len(edge_first))
    seam_edge = distinct >= 2
    seam_number = np.cumsum(seam_edge) - 1
    seam_he = np.flatnonzero(seam_edge[edge_id])
    seam_of = seam_number[edge_id[seam_he]]
    nf = mesh.n_faces
    face_uv = np.zeros(nf, dtype=bool)
    face_uv[corner_face[corner_uv_face]] = True
    n_islands, face_island = _islands(nf, face_uv, link_a, link_b)
    return _finish_topology(mesh, uv_all, corner_next, corners, interior, seam_he, seam_of,
                            edge_first[seam_edge], link_a, link_b, n_islands, face_island)


def _weld_ids(rows: np.ndarray):
    """(id (N,), first (U,)) of equal integer rows, ids in first-occurrence order."""
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    try:
        from ..core.rows import unique_rows

        return unique_rows(rows)
    except ImportError:
        _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        order = np.argsort(first, kind="stable")
        rank[order] = np.arange(len(first))
        return rank[inverse.ravel()], first[order]


def _seam_mismatch(topo: _UVTopology, tolerance: float) -> np.ndarray:
    """bool (S,) seam edges whose sides' UV lengths differ by more than tolerance x the longest."""
    longest = np.full(topo.seam_count, -np.inf)
    shortest = np.full(topo.seam_count, np.inf)
    np.maximum.at(longest, topo.seam_of, topo.seam_uv_length)
    np.minimum.at(shortest, topo.seam_of, topo.seam_uv_length)
    return (longest - shortest) > tolerance * longest


def _islands(nf: int, face_uv: np.ndarray, link_a: np.ndarray, link_b: np.ndarray):
    """(count, face_island (F,)) islands numbered by their first face; -1 for non-UV faces."""
    face_island = np.full(nf, -1, dtype=np.int64)
    if not face_uv.any():
        return 0, face_island
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(link_a), dtype=np.int8), (link_a, link_b)), shape=(nf, nf))
    n_labels, labels = connected_components(graph, directed=False)
    uv_faces = np.flatnonzero(face_uv)
    lab = labels[uv_faces]
    # number the islands by their first face (lowest face index), without a sort
    first = np.full(n_labels, nf, dtype=np.int64)
    np.minimum.at(first, lab, uv_faces)
    present = first < nf
    rank = np.full(n_labels, -1, dtype=np.int64)
    by_first = np.full(nf, -1, dtype=np.int64)
    by_first[first[present]] = np.flatnonzero(present)
    ordered = by_first[by_first >= 0]
    rank[ordered] = np.arange(len(ordered))
    face_island[uv_faces] = rank[lab]
    return len(ordered), face_island


def _out_of_range(mesh, corner_uv, corner_face, face_uv, opts):
    nf = mesh.n_faces
    eps = float(opts["range_tolerance"])
    all_uv = bool(face_uv.all())
    uv_corners = face_uv[corner_face] if nf else np.zeros(0, bool)
    details = {"udim": bool(opts["udim"])}
    if uv_corners.any():
        used = corner_uv if all_uv else corner_uv[uv_corners]
        details["bounds"] = [uv_overlap.column_min(used).tolist(), uv_overlap.column_max(used).tolist()]
    else:
        details["bounds"] = None
    if not opts["udim"]:
        uv_all = mesh.texcoords[:, :2]
        tc_out = ((uv_all < -eps) | (uv_all > 1 + eps)).any(axis=1)
        if not tc_out.any():
            return np.zeros(nf, dtype=bool), details
        outside = np.zeros(len(corner_face), dtype=bool)
        outside[uv_corners] = tc_out[mesh.corner_texcoord[uv_corners]]
        bad = np.bincount(corner_face[outside], minlength=nf) > 0
        return bad & face_uv, details
    deg = mesh.face_degrees()
    centroid = np.zeros((nf, 2))
    if nf:
        centroid = np.add.reduceat(corner_uv, mesh.face_start[:-1], axis=0) / deg[:, None]
    tile = np.floor(centroid)
    ct = tile[corner_face]
    outside = ((corner_uv < ct - eps) | (corner_uv > ct + 1 + eps)).any(axis=1) & uv_corners
    straddle = np.bincount(corner_face[outside], minlength=nf) > 0
    not_udim = (tile[:, 0] < 0) | (tile[:, 0] > 9) | (tile[:, 1] < 0)
    ok_faces = face_uv & ~not_udim
    numbers = (1001 + tile[ok_faces, 0] + 10 * tile[ok_faces, 1]).astype(np.int64)
    details["tiles"] = np.unique(numbers).tolist()
    details["straddling"] = int((straddle & face_uv).sum())
    details["outside_udim"] = int((not_udim & face_uv).sum())
    return (straddle | not_udim) & face_uv, details


_CHUNK = 1 << 16  # triangles per chunk: temporaries stay in cache-sized, reused buffers


def _triangle_measures(mesh: Mesh, tri_uv: np.ndarray, tri_corner: np.ndarray | None):
    """Per triangle (K,): signed UV area, twice the 3D area, singular values s1 >= s2 of the
    Jacobian of the map from the triangle's own 3D plane to UV (nan where the 3D triangle has no
    area). tri_corner None means triangle k is corners 3k..3k+2.

    Computed in chunks, so that a million triangles do not allocate dozens of full-size temporaries.
    """
    k = len(tri_uv)
    signed, dbl, s1, s2 = np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    cp = mesh.corner_position
    for lo in range(0, k, _CHUNK):
        hi = min(lo + _CHUNK, k)
        corners = (np.arange(3 * lo, 3 * hi).reshape(-1, 3) if tri_corner is None else tri_corner[lo:hi])
        p = mesh.positions[cp[corners]]
        t = tri_uv[lo:hi]
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        signed[lo:hi] = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        two_area = _cross_norm(e1, e2)
        dbl[lo:hi] = two_area
        # the triangle in its own plane: e1 along x, e2 = (x2, y2); J = [d1 d2] [[l1 x2] [0 y2]]^-1
        l1 = np.sqrt(np.einsum("ij,ij->i", e1, e1))
        with np.errstate(divide="ignore", invalid="ignore"):
            x2 = np.einsum("ij,ij->i", e1, e2) / l1
            y2 = two_area / l1
            inv00, inv01, inv11 = 1.0 / l1, -x2 / (l1 * y2), 1.0 / y2
            a = d1[:, 0] * inv00
            b = d1[:, 0] * inv01 + d2[:, 0] * inv11
            c = d1[:, 1] * inv00
            d = d1[:, 1] * inv01 + d2[:, 1] * inv11
            # singular values of [[a, b], [c, d]] in closed form
            q = np.hypot(0.5 * (a + d), 0.5 * (c - b))
            r = np.hypot(0.5 * (a - d), 0.5 * (c + b))
        s1[lo:hi] = q + r
        s2[lo:hi] = np.abs(q - r)
    return signed, dbl, s1, s2


def _stretch(s1, s2, dbl, tri_signed, tri_face, area_3d, area_uv, measurable, face_island,
             island_scale, nf, triangle_mesh):
    """Per face (F,): stretch, area distortion, angle distortion (nan where not measured).

    s1, s2 (K,) singular values of each triangle's Jacobian (_triangle_measures), dbl (K,) twice
    its 3D area, tri_signed (K,) its signed UV area; island_scale (I,) sqrt(UV area / 3D area).
    """
    face_stretch = np.full(nf, np.nan)
    face_area = np.full(nf, np.nan)
    face_angle = np.full(nf, np.nan)
    keep = measurable[tri_face]
    if not triangle_mesh:
        # a polygon's sliver triangles (collinear corners) carry none of its area: leave them out
        keep &= dbl > 2e-3 * area_3d[tri_face]
        keep &= np.abs(tri_signed) > 1e-3 * np.abs(area_uv[tri_face])
    tf = tri_face
    if not keep.all():
        s1, s2, dbl, tf = s1[keep], s2[keep], dbl[keep], tf[keep]
    if not len(tf):
        return face_stretch, face_area, face_angle
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        scale = island_scale[face_island[tf]]
        n1 = s1 / scale
        n2 = s2 / scale
        stretch = np.maximum(n1, 1.0 / n2)
        area_ratio = n1 * n2
        area_dist = np.maximum(area_ratio, 1.0 / area_ratio)
        angle_dist = s1 / s2
    good = np.isfinite(stretch) & np.isfinite(angle_dist) & (dbl > 0)
    if not good.all():
        tf, stretch, area_dist, angle_dist = tf[good], stretch[good], area_dist[good], angle_dist[good]
    for out, vals in ((face_stretch, stretch), (face_area, area_dist), (face_angle, angle_dist)):
        if triangle_mesh:  # one triangle per face
            out[tf] = vals
        else:  # a polygon reports its worst triangle
            acc = np.full(nf, -np.inf)
            np.maximum.at(acc, tf, vals)
            seen = np.isfinite(acc)
            out[seen] = acc[seen]
    return face_stretch, face_area, face_angle


def _face_pairs(fa, fb, area, nf):
    """Triangle pairs -> unique face pairs (P, 2) (a < b) with summed areas (P,)."""
    if not len(fa):
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    a, b = np.minimum(fa, fb), np.maximum(fa, fb)
    key = a * max(nf, 1) + b
    uniq, inverse = np.unique(key, return_inverse=True)
    total = np.bincount(inverse.ravel(), weights=area, minlength=len(uniq))
    return np.stack([uniq // max(nf, 1), uniq % max(nf, 1)], axis=1).astype(np.int64), total


def _coverage(corner_uv, tri_face, tri_uv, tri_signed, cand_i, cand_j, mesh, udim):
    """(coverage, tile coverage dict or None): the area of the union of the UV triangles inside the
    unit square; with udim, inside the tile of each face's UV centroid, per UDIM tile used, and
    their mean. cand_i, cand_j: every pair of triangles that may share interior."""
    if not len(tri_face):
        return 0.0, ({} if udim else None)
    if not udim:
        area = uv_coverage.union_areas(tri_uv, tri_signed, np.zeros(len(tri_face), np.int64),
                                       np.zeros((1, 2)), cand_i, cand_j)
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
    area = uv_coverage.union_areas(tri_uv, tri_signed, tri_tile, tile_lo, cand_i, cand_j)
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
