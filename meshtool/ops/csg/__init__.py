"""Boolean operations (union, intersection, difference) of closed meshes, keeping what the OBJ said.

manifold3d does the geometry; this module does everything around it that other tools lose: per-corner
texture coordinates and normals, and per-face objects, groups, materials and smoothing groups.

    csg(op, meshes, fix_orientation=False, sources=None, timings=None) -> Mesh
      op          "union" | "intersection" | "difference" (difference: the first minus all the rest)
      meshes      sequence of >= 1 Mesh, each a closed, consistently oriented 2-manifold by positions
                  (a UV or normal seam is not a hole); polygons are triangulated first
      sources     names for error messages (file names), default "input 1", "input 2", ...
      timings     optional dict that receives seconds per phase: prepare, manifold_in, boolean,
                  manifold_out, assemble
      returns     a closed triangle Mesh

How attributes travel. Every input corner is a (position, texcoord, normal) tuple; each unique tuple
becomes one manifold3d vertex whose properties are

    x y z | u v [w] | nx ny nz | r g b | tuple id
    (texcoord, normal and colour channels only when some input has them)

and manifold3d's merge vectors map the attribute-split copies of one position back to one vertex, so
the manifold is closed by positions while seams stay seams. manifold3d interpolates the properties on
the vertices it creates along the cut from the triangle they lie on (barycentrically, per side of
the cut: each side keeps its own normals, so the crease is sharp). The tuple id channel recognises
the vertices that came through unchanged (id integral and every other channel bit-identical to that
input tuple): their corners get the input's own texcoord and normal entries back, so the uncut part
keeps its exact values and its index structure. Each input gets its own original id (reserve_ids),
and each input triangle its face id, so every output triangle names the input face it came from and
takes that face's object, group, material and smoothing group.

Normals of faces from a subtracted mesh are flipped (they now face into the cavity). Normals created
along the cut are the interpolated normals of the face they came from, renormalised: unlike normals
recomputed from the cut faces' geometry, they continue the input's own smooth shading, and they are
split across the cut curve (one per side), so the crease is sharp. Faces from an input without
normals, in a result where other faces have them, get split normals computed over just those faces
(meshtool.ops.normals.corner_normals, crease FILL_CREASE_DEGREES), so the crease stays sharp there
too and every face of the result has normals.

How inputs are checked. A polygon input is checked as written, then triangulated and checked again
(half_edges_paired: every edge used exactly twice, once each way). A triangle input is checked by
manifold3d's own half-edge build, which runs anyway: it reports an open or inconsistently oriented
surface, and it repairs the rest (non-manifold edges, faces glued back to back) by changing the
counts, so no error and as many triangles, positions and 3F/2 edges as the input has means the
input passes (_manifold_kept). Whenever anything differs, the exact test runs and says what is
wrong (or that nothing is: two sheets touching at one position are accepted, as before).

Scale. manifold3d computes in float64 but its predicates multiply coordinates (and it
interpolates the properties barycentrically): with cubes at 1e77 or 1e-100 it returns wrong
triangles, at 1e150 NaN volumes, at 1e300 NaN texcoords. Inputs whose largest coordinate
magnitude lies outside [2^-32, 2^32] are therefore handed to it scaled by the power of two that
brings that magnitude into [0.5, 1), and the result is scaled back by the inverse power: both
exact (multiplying by 2^k rounds nothing), so a boolean at 1e300 is exactly the boolean at unit
scale, scaled. What scaling cannot fix is refused (InputError, exit 3): an input whose extent is
below MIN_RELATIVE_EXTENT (1e-9) of the largest coordinate magnitude of all inputs, where
manifold3d's precision (1e-12 of that magnitude: it merges and collapses below it) leaves it fewer
than three digits (a 1e-13 cube beside a unit one collapses).

Cost. Every pass over corners or property vertices is numpy or one of the loops in
meshtool.ops._csg (the base tuples, the half-edge test, the property rows, the pass-through test,
the stable face order and the corner labels); the arrays handed to manifold3d are of exactly the
dtypes its binding takes, and what it hands back as Python lists is packed with array.array.


Package layout (one job per module): checks (input checks, triangulation, scale), tuples (the
"prepare" phase: tuples and property rows), boolean (manifold3d in, the boolean, manifold3d out),
labels (where each result triangle and property vertex comes from; texcoord and normal tables),
assemble (the output Mesh), records (the records handed between them).
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import UsageError, warn
from ...mesh import Mesh
from .assemble import FILL_CREASE_DEGREES, _fill_missing_normals, assemble
from .boolean import as_arrays, export, run_boolean, to_manifolds
from .checks import (
    MIN_RELATIVE_EXTENT,
    SCALE_WINDOW,
    check_closed,
    closed_oriented,
    coordinate_exponent,
    flip_faces,
    half_edges_paired,
    prepare_input,
)
from .tuples import prepare_inputs

__all__ = ["OPS", "FILL_CREASE_DEGREES", "MIN_RELATIVE_EXTENT", "SCALE_WINDOW", "check_closed",
           "closed_oriented", "coordinate_exponent", "csg", "flip_faces", "half_edges_paired",
           "prepare_input"]

OPS = ("union", "intersection", "difference")


def csg(op: str, meshes, fix_orientation: bool = False, sources=None, timings: dict | None = None) -> Mesh:
    """Union, intersection or difference of closed meshes, keeping corner attributes and face names.

    op               "union" | "intersection" | "difference" (the first mesh minus all the others)
    meshes           sequence of Mesh (>= 1), each closed and oriented by positions
    fix_orientation  flip an inside-out input (negative signed volume) instead of rejecting it
    sources          names for messages, one per mesh (default "input 1", ...)
    timings          dict, if given, receives the seconds of each phase
    returns          closed triangle Mesh: positions shared per position (one per manifold vertex),
                     input texcoords/normals reused where a corner came through unchanged, new ones
                     for the corners created along the cut

    Raises UsageError (a ValueError) for an unknown op or no meshes, InputError for a bad input.
    """
    import manifold3d

    if op not in OPS:
        raise UsageError(f"unknown csg operation {op!r} (one of {', '.join(OPS)})")
    meshes = list(meshes)
    if not meshes:
        raise UsageError("csg needs at least one mesh")
    if sources is None:
        sources = [f"input {i + 1}" for i in range(len(meshes))]
    clock = time.perf_counter
    t0 = clock()
    prep = prepare_inputs(manifold3d, meshes, list(sources))
    t1 = clock()
    manifolds = to_manifolds(manifold3d, prep, fix_orientation)
    t2 = clock()
    result = run_boolean(manifold3d, op, manifolds)
    t3 = clock()
    exported = export(result)
    t4 = clock()
    mesh = _fill_missing_normals(assemble(prep, as_arrays(exported, prep)))
    if mesh.n_faces == 0:
        warn(f"the {op} is empty")
    if not len(mesh.positions):  # as an empty file reads back (OBJ cannot say zero rows had colours)
        mesh = mesh.replace(colors=None, position_w=None, texcoords=np.zeros((0, 2)))
    t5 = clock()
    if timings is not None:
        timings.update(prepare=t1 - t0, manifold_in=t2 - t1, boolean=t3 - t2, manifold_out=t4 - t3,
                       assemble=t5 - t4)
    return mesh
