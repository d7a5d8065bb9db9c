"""analyze_uv / uv_check: run the registry's checks on one UVContext (definitions: meshtool.ops.uv)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...mesh import Mesh
from .checks_faces import degeneracy, flipped_faces, out_of_range_faces
from .checks_layout import candidates, overlaps
from .checks_stretch import stretch_faces, stretched_faces
from .context import UVContext
from .options import resolve_options
from .registry import REGISTRY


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
    overlap_tri_pairs  int64 (T, 2) overlapping triangle pairs (ti < tj, sorted; indices into
                    tri_corner); overlap_tri_area float64 (T,) their areas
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
    overlap_tri_pairs: np.ndarray
    overlap_tri_area: np.ndarray
    border_corner: np.ndarray
    options: dict = field(default_factory=dict)


def uv_check(mesh: Mesh, backend: str = "auto", **options) -> dict:
    """The uv-check report of `mesh` (the object `meshtool uv-check --json` prints).

    options (see DEFAULTS): resolution, padding, udim, max_stretch, warn, fail,
    degenerate_tolerance, seam_tolerance, range_tolerance, min_coverage, max_density_spread,
    max_listed, path (copied into the report). backend: "auto" | "native" | "numpy", the native
    passes or numpy's (meshtool.core.native; the same report).
    """
    return analyze_uv(mesh, backend, **options).report


def analyze_uv(mesh: Mesh, backend: str = "auto", **options) -> UVAnalysis:
    """Run every UV check; the report plus the per-face arrays behind it (see UVAnalysis)."""
    opts = resolve_options(options)
    ctx = UVContext(mesh, opts, meanwhile=(candidates, out_of_range_faces), backend=backend)
    warn_only = set(opts["warn"]) - set(opts["fail"])
    checks = {}
    for name, check in REGISTRY.items():
        result = check.run(ctx)
        if result is None:
            continue
        result["ok"] = bool(result["ok"])
        result["severity"] = "warning" if name in warn_only else "error"
        checks[name] = result
    ok = all(c["ok"] or c["severity"] == "warning" for c in checks.values())
    report = {"path": opts["path"], "faces": int(ctx.nf), "ok": bool(ok), "checks": checks}
    return _analysis(ctx, report)


def _analysis(ctx: UVContext, report: dict) -> UVAnalysis:
    d, o = degeneracy(ctx), overlaps(ctx)
    return UVAnalysis(report=report, face_uv=ctx.face_uv, face_island=ctx.face_island,
                      face_area_uv=ctx.area_uv, face_area_3d=ctx.area_3d, face_degenerate=d.degenerate,
                      face_zero_3d=d.zero_3d,
                      face_flipped=flipped_faces(ctx)[0], face_out_of_range=out_of_range_faces(ctx)[0],
                      face_overlap=o.face, face_stretched=stretched_faces(ctx),
                      face_stretch=stretch_faces(ctx)[0], island_sign=ctx.island_sign,
                      tri_corner=ctx.tri_corner, tri_face=ctx.tri_face, corner_uv=ctx.corner_uv,
                      overlap_pairs=o.pairs, overlap_area=o.area, overlap_tri_pairs=o.tri_pairs,
                      overlap_tri_area=o.tri_area, border_corner=ctx.topo.border_corner, options=ctx.opts)
