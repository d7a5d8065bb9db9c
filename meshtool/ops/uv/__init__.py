"""UV checks for asset pipelines: `meshtool.uv_check(mesh, backend="auto", **options) -> dict`.

The package, one job per module:
    options     DEFAULTS, resolve_options (bad values raise meshtool.errors.UsageError)
    context     UVContext: corner UVs, UV faces, triangulation, UV topology, island areas, once
    geometry    UV triangulation and per-triangle measures
    topology    the UV half-edge grouping (borders, seams, islands)
    checks_*    one function per check (faces: missing, out_of_range, degenerate, flipped;
                layout: overlap, seams, islands, padding; stretch)
    registry    REGISTRY name -> (function, default severity), CHECKS, DEFAULT_WARN
    analysis    analyze_uv, uv_check, UVAnalysis
    overlap, coverage, plot   triangle overlap search, exact union area, the --plot PNG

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

from .analysis import UVAnalysis, analyze_uv, uv_check
from .checks_layout import OVERLAP_REL_TOL
from .options import DEFAULTS, resolve_options
from .registry import CHECKS, DEFAULT_WARN, REGISTRY, Check, default_severity

__all__ = ["CHECKS", "DEFAULTS", "DEFAULT_WARN", "OVERLAP_REL_TOL", "REGISTRY", "Check", "UVAnalysis",
           "analyze_uv", "default_severity", "resolve_options", "uv_check"]
