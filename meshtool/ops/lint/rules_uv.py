"""uv-check's checks as lint rules (UV0xx): the same engine (meshtool.ops.uv.analyze_uv), the same
numbers, severities from uv-check's registry of checks (meshtool.ops.uv.registry: seams and islands warn,
the rest fail).

They apply where texcoords exist: a mesh without any texcoord passes them all, unless the
configuration says `require-texcoords = true`. UV001 (missing) is in the default selection; UV002 to
UV009 cost a whole uv-check run (about as much as reading the file twice), so they run when selected
(`extend-select = ["UV"]`, `--select ALL`) or when `require-texcoords = true`.
uv-check's options are the `[...lint.uv]` table.
"""

from __future__ import annotations

import numpy as np

from ..uv.registry import default_severity as _severity
from .model import Hit, Many, rule


def _analysis(ctx, full: bool = True):
    if not ((ctx.mesh.corner_texcoord >= 0).any() or ctx.options["require_texcoords"]):
        return None
    if ctx.mesh.n_faces == 0:
        return None
    return ctx.uv if full else True


def _faces(ctx, mask, message, data):
    bad = np.flatnonzero(mask)
    return Many("face", bad, lambda k: Hit("face", int(bad[k]), message(int(bad[k])), data(int(bad[k]))))


@rule("UV001", "uv-missing", _severity("missing"), "a face has no texcoords (uv-check: missing)")
def uv_missing(ctx):
    """uv-check's `missing`: a face some or all of whose corners have no texcoord, in a mesh where
    other faces have them (or with `require-texcoords = true`)."""
    if _analysis(ctx, full=False) is not None:  # the same definition as analyze_uv's face_uv
        yield _faces(ctx, ~ctx.has_texcoords, lambda f: "face has no texcoords", lambda f: {})


@rule("UV002", "uv-out-of-range", _severity("out_of_range"),
      "texcoords outside [0, 1] or straddling a UDIM tile (uv-check: out_of_range)", default=False)
def uv_out_of_range(ctx):
    """uv-check's `out_of_range`: a face with a texcoord outside [0, 1] (by more than
    `uv.range-tolerance`), or with `uv.udim = true` a face that straddles a tile."""
    a = _analysis(ctx)
    if a is None:
        return
    m = ctx.mesh

    def data(f):
        uv = a.corner_uv[m.face_start[f]:m.face_start[f + 1]]
        return {"min": uv.min(axis=0).tolist(), "max": uv.max(axis=0).tolist()}

    yield _faces(ctx, a.face_out_of_range, lambda f: f"texcoords span {data(f)['min']}..{data(f)['max']}",
                 data)


@rule("UV003", "uv-degenerate", _severity("degenerate"),
      "a face has zero UV area (uv-check: degenerate)", default=False)
def uv_degenerate(ctx):
    """uv-check's `degenerate`: a face with 3D area whose UV area is at most
    `uv.degenerate-tolerance` of what its island's texel density gives it."""
    a = _analysis(ctx)
    if a is not None:
        yield _faces(ctx, a.face_degenerate, lambda f: f"zero UV area ({a.face_area_uv[f]:.4g})",
                     lambda f: {"uv_area": float(a.face_area_uv[f]), "area": float(a.face_area_3d[f])})


@rule("UV004", "uv-flipped", _severity("flipped"),
      "a face's UVs wind against its island (uv-check: flipped)", default=False)
def uv_flipped(ctx):
    """uv-check's `flipped`: a face whose UV winding is opposite to the rest of its island."""
    a = _analysis(ctx)
    if a is not None:
        yield _faces(ctx, a.face_flipped, lambda f: f"UVs flipped in island {int(a.face_island[f])} "
                     f"(UV area {a.face_area_uv[f]:.4g})",
                     lambda f: {"uv_area": float(a.face_area_uv[f]), "island": int(a.face_island[f])})


@rule("UV005", "uv-overlap", _severity("overlap"),
      "two faces overlap in UV space (uv-check: overlap)", default=False)
def uv_overlap(ctx):
    """uv-check's `overlap`: a pair of faces whose UV triangles overlap with positive area (stacked
    UVs bake the same texels twice). Reported at the later face of each pair."""
    a = _analysis(ctx)
    if a is None or not len(a.overlap_pairs):
        return
    pairs, area = a.overlap_pairs, a.overlap_area
    yield Many("face", pairs[:, 1], lambda k: Hit(
        "face", int(pairs[k, 1]), f"overlaps face {int(pairs[k, 0])} in UV space (area {area[k]:.4g})",
        {"other_face": int(pairs[k, 0]), "area": float(area[k])}))


@rule("UV006", "uv-seam-mismatch", _severity("seams"),
      "a seam edge has different UV lengths on its two sides (uv-check: seams)", default=False)
def uv_seams(ctx):
    """uv-check's `seams`: a UV seam edge whose UV lengths on its two sides differ by more than
    `uv.seam-tolerance` (relative): the texture does not line up across the seam."""
    a = _analysis(ctx)
    if a is None:
        return
    check = a.report["checks"]["seams"]
    edges = np.asarray(check["mismatched_edges"], np.int64).reshape(-1, 2)
    if not len(edges):
        return
    topo = ctx.topo
    nv = max(len(ctx.mesh.positions), 1)
    keys = topo.edges[:, 0] * nv + topo.edges[:, 1]
    edge = np.searchsorted(keys, edges[:, 0] * nv + edges[:, 1])
    first_side = np.full(len(topo.edges), ctx.mesh.n_corners, np.int64)
    np.minimum.at(first_side, topo.half_edge_edge, np.arange(ctx.mesh.n_corners))
    faces = ctx.corner_face[first_side[edge]]
    yield Many("face", faces, lambda k: Hit(
        "face", int(faces[k]), f"seam edge {edges[k].tolist()}: UV lengths differ",
        {"positions": edges[k].tolist()},
        fingerprint=f"edge:{edges[k].tolist()}"))


@rule("UV007", "uv-coverage", _severity("islands"),
      "UV islands cover less than uv.min-coverage (uv-check: islands)", default=False)
def uv_islands(ctx):
    """uv-check's `islands`: the islands cover less of the unit square (or of each UDIM tile) than
    `uv.min-coverage` (default 0: never)."""
    a = _analysis(ctx)
    if a is None:
        return
    c = a.report["checks"]["islands"]
    if not c["ok"]:
        yield Hit(None, None, f"{c['count']} islands cover {100 * c['coverage']:.1f}% (min "
                  f"{100 * c['min_coverage']:.1f}%)", {"coverage": c["coverage"], "islands": c["count"]})


@rule("UV008", "uv-stretch", _severity("stretch"), "a face's UV map is stretched beyond uv.max-stretch "
      "(uv-check: stretch)", default=False)
def uv_stretch(ctx):
    """uv-check's `stretch`: a face whose UV map stretches or squashes some direction by more than
    `uv.max-stretch` (default 4) relative to its island's texel density."""
    a = _analysis(ctx)
    if a is not None:
        limit = a.options["max_stretch"]
        yield _faces(ctx, a.face_stretched, lambda f: f"UV stretch {a.face_stretch[f]:.4g} (max {limit:g})",
                     lambda f: {"stretch": float(a.face_stretch[f])})


@rule("UV009", "uv-padding", _severity("padding"), "two UV islands are closer than uv.padding pixels "
      "(uv-check: padding)", default=False)
def uv_padding(ctx):
    """uv-check's `padding` (only with `uv.resolution`): two islands closer than `uv.padding` pixels
    at that texture size bleed into each other when mipmapped. Reported at the first island's first face."""
    a = _analysis(ctx)
    if a is None or "padding" not in a.report["checks"]:
        return
    p = a.report["checks"]["padding"]
    first = np.full(max(int(a.face_island.max(initial=-1)) + 1, 1), ctx.mesh.n_faces, np.int64)
    on = a.face_island >= 0
    np.minimum.at(first, a.face_island[on], np.flatnonzero(on))
    for i, j in p["islands"]:
        yield Hit("face", int(first[i]), f"UV islands {i} and {j} are closer than {p['padding_px']:g} px",
                  {"islands": [i, j], "min_gap_px": p["min_gap_px"]}, fingerprint=f"islands:{i}:{j}")
    if p["count"] == 0 and not p["ok"]:
        spread = p["texel_density"]["spread"]
        yield Hit(None, None, f"texel density spread {spread:.4g} over islands exceeds "
                  f"{p.get('max_density_spread')}", {"spread": spread})
