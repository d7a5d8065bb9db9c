"""uv-check's stretch check (definition: meshtool.ops.uv): check_stretch(ctx) -> its report dict."""

from __future__ import annotations

import numpy as np

from .checks_faces import degeneracy
from .context import UVContext, once
from .overlap import measures_kernel


@once
def stretch_faces(ctx: UVContext):
    """(stretch, area distortion, angle distortion), float64 (F,) each, nan where not measured."""
    return _stretch(ctx.tri_s1, ctx.tri_s2, ctx.tri_dbl, ctx.tri_signed, ctx.tri_face, ctx.area_3d,
                    ctx.area_uv, degeneracy(ctx).measurable, ctx.face_island, ctx.island_scale, ctx.nf,
                    ctx.triangle_mesh, ctx.backend)


@once
def stretched_faces(ctx: UVContext) -> np.ndarray:
    """bool (F,) faces whose stretch exceeds max_stretch."""
    return np.nan_to_num(stretch_faces(ctx)[0], nan=0.0) > float(ctx.opts["max_stretch"])


def check_stretch(ctx: UVContext) -> dict:
    face_stretch, face_area_dist, face_angle_dist = stretch_faces(ctx)
    stretched = stretched_faces(ctx)
    valid = np.isfinite(face_stretch)
    return {"ok": not stretched.any(), "count": int(stretched.sum()),
            "max_stretch": float(ctx.opts["max_stretch"]), **_stats(face_stretch[valid]),
            "area": _stats(face_area_dist[valid]), "angle": _stats(face_angle_dist[valid]),
            "faces": ctx.first(stretched)}


def _stats(values: np.ndarray) -> dict:
    """max, mean, p95 of `values` (a copy of the caller's: the percentile reorders it in place)."""
    if not len(values):
        return {"max": None, "mean": None, "p95": None}
    return {"max": float(values.max()), "mean": float(values.mean()),
            "p95": float(np.percentile(values, 95, overwrite_input=True))}


def _stretch(s1, s2, dbl, tri_signed, tri_face, area_3d, area_uv, measurable, face_island,
             island_scale, nf, triangle_mesh, backend: str = "auto"):
    """Per face (F,): stretch, area distortion, angle distortion (nan where not measured).

    s1, s2 (K,) singular values of each triangle's Jacobian (_triangle_measures), dbl (K,) twice
    its 3D area, tri_signed (K,) its signed UV area; island_scale (I,) sqrt(UV area / 3D area).
    """
    face_stretch = np.full(nf, np.nan)
    face_area = np.full(nf, np.nan)
    face_angle = np.full(nf, np.nan)
    kernel = measures_kernel(backend) if triangle_mesh else None
    if kernel is not None:  # one pass over the triangles, the same values as below
        kernel.triangle_stretch(s1, s2, dbl, np.ascontiguousarray(tri_face, dtype=np.int64),
                                measurable.view(np.uint8), np.ascontiguousarray(face_island, dtype=np.int64),
                                np.ascontiguousarray(island_scale, dtype=np.float64), face_stretch, face_area,
                                face_angle)
        return face_stretch, face_area, face_angle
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
