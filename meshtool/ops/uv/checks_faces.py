"""uv-check's per-face checks: missing, out_of_range, degenerate, flipped (definitions: meshtool.ops.uv).

Each check_NAME(ctx) -> the check's report dict (without "severity", which analyze_uv adds).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import overlap as uv_overlap
from .context import UVContext, once


def check_missing(ctx: UVContext) -> dict:
    missing = ~ctx.face_uv
    partial = missing & (ctx.n_has > 0)
    return {"ok": not missing.any(), "count": int(missing.sum()), "partial": int(partial.sum()),
            "faces": ctx.first(missing)}


@once
def out_of_range_faces(ctx: UVContext):
    """(bool (F,) faces out of range, details dict) (see out_of_range in meshtool.ops.uv)."""
    return _out_of_range(ctx, ctx.mesh, ctx.corner_uv, ctx.face_uv, ctx.opts)


def check_out_of_range(ctx: UVContext) -> dict:
    bad, details = out_of_range_faces(ctx)
    return {"ok": not bad.any(), "count": int(bad.sum()), **details, "faces": ctx.first(bad)}


class Degeneracy(NamedTuple):
    zero_3d: np.ndarray     # bool (F,) UV faces of (nearly) zero 3D area: counted, not failed
    degenerate: np.ndarray  # bool (F,) UV area collapsed relative to the island's (or mesh's) ratio
    measurable: np.ndarray  # bool (F,) UV faces that are neither: winding and stretch are measured
    tolerance: float


@once
def degeneracy(ctx: UVContext) -> Degeneracy:
    tol = float(ctx.opts["degenerate_tolerance"])
    face_uv, w_abs, area_3d = ctx.face_uv, ctx.w_abs, ctx.area_3d
    total_uv, total_3d = float(w_abs[face_uv].sum()), float(area_3d[face_uv].sum())
    mesh_ratio = total_uv / total_3d if total_3d > 0 else 0.0
    mean_3d = total_3d / max(int(face_uv.sum()), 1)
    zero_3d = face_uv & (area_3d <= tol * mean_3d)
    ref_ratio = np.where(ctx.island_ratio > tol * mesh_ratio, ctx.island_ratio, mesh_ratio)
    face_ref = np.zeros(ctx.nf)
    face_ref[face_uv] = ref_ratio[ctx.lab]
    degenerate = face_uv & ~zero_3d & (w_abs <= tol * area_3d * face_ref)
    return Degeneracy(zero_3d, degenerate, face_uv & ~zero_3d & ~degenerate, tol)


def check_degenerate(ctx: UVContext) -> dict:
    d = degeneracy(ctx)
    return {"ok": not d.degenerate.any(), "count": int(d.degenerate.sum()), "zero_3d": int(d.zero_3d.sum()),
            "tolerance": d.tolerance, "faces": ctx.first(d.degenerate)}


@once
def flipped_faces(ctx: UVContext):
    """(bool (F,) flipped faces, int64 mirrored islands, number of faces in them)."""
    face_sign = np.zeros(ctx.nf, dtype=np.int64)
    face_sign[ctx.face_uv] = ctx.island_sign[ctx.lab]
    area_uv = ctx.area_uv
    flipped = degeneracy(ctx).measurable & (np.sign(area_uv) != face_sign) & (area_uv != 0)
    mirrored = np.flatnonzero(ctx.island_sign < 0)
    mirrored_faces = int(np.isin(ctx.face_island, mirrored).sum()) if len(mirrored) else 0
    return flipped, mirrored, mirrored_faces


def check_flipped(ctx: UVContext) -> dict:
    flipped, mirrored, mirrored_faces = flipped_faces(ctx)
    return {"ok": not flipped.any(), "count": int(flipped.sum()), "mirrored_islands": int(len(mirrored)),
            "mirrored_faces": mirrored_faces, "faces": ctx.first(flipped)}


def _out_of_range(ctx, mesh, corner_uv, face_uv, opts):
    nf = mesh.n_faces
    eps = float(opts["range_tolerance"])
    all_uv = bool(face_uv.all())
    details = {"udim": bool(opts["udim"])}
    if mesh.n_corners if all_uv else ctx.corner_uv_face.any():
        used = corner_uv if all_uv else corner_uv[ctx.corner_uv_face]
        details["bounds"] = [b.tolist() for b in uv_overlap.column_bounds(used)]
    else:
        details["bounds"] = None
    if not opts["udim"]:
        uv_all = mesh.texcoords[:, :2]
        tc_out = ((uv_all < -eps) | (uv_all > 1 + eps)).any(axis=1)
        if not tc_out.any():
            return np.zeros(nf, dtype=bool), details
        corner_face, uv_corners = ctx.corner_face, ctx.corner_uv_face
        outside = np.zeros(len(corner_face), dtype=bool)
        outside[uv_corners] = tc_out[mesh.corner_texcoord[uv_corners]]
        bad = np.bincount(corner_face[outside], minlength=nf) > 0
        return bad & face_uv, details
    deg = mesh.face_degrees()
    centroid = np.zeros((nf, 2))
    if nf:
        centroid = np.add.reduceat(corner_uv, mesh.face_start[:-1], axis=0) / deg[:, None]
    tile = np.floor(centroid)
    corner_face, uv_corners = ctx.corner_face, ctx.corner_uv_face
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

