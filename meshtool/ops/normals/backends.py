"""The numpy/native choice of ops.normals, and the calls into the native kernel (_normals.pyx).

    resolve(backend) -> module|None meshtool.core.native.backend_module of the kernel: the compiled
                                    kernel for "auto" (when built) and "native" (an ImportError
                                    saying how to build it when it is not), None for "numpy"
                                    (the whole-array numpy + topology definitions)
    vertex_normals_native(kernel, mesh, weight)
        -> (normals (V, 3), only_degenerate (V,) bool, cancelled, degenerate faces)
    fans_native(kernel, mesh, weight, crease, smoothing_groups, dedup, geom=None, corner_rows=False,
                threads=0) -> (normals (n, 3), row (C,) int64, stats dict)

The kernel exports its weight codes (WEIGHT_UNIFORM, ...) and the names of its stats (STATS):
they are read from it, never copied here.
"""

from __future__ import annotations

import numpy as np

from ...core.geometry import FaceGeometry
from ...core.native import backend_module
from ...mesh import Mesh
from .geometry import WEIGHTS, smoothing_groups_of, unit_positions

STATS = ("fans", "cancelled", "fallback", "sharp_edges", "boundary_edges", "nonmanifold_edges",
         "degenerate_faces")


def resolve(backend: str):
    """The native kernel module for backend "auto" / "native", or None (numpy)."""
    return backend_module("meshtool.ops.normals._normals", backend, _same_stats)


def _same_stats(kernel) -> None:
    assert tuple(kernel.STATS) == STATS, "ops/normals/_normals.pyx reports other stats"


def weight_code(kernel, weight: str) -> int:
    """The kernel's code for a weighting name (its WEIGHT_UNIFORM / WEIGHT_AREA / WEIGHT_ANGLE)."""
    assert weight in WEIGHTS
    return getattr(kernel, f"WEIGHT_{weight.upper()}")


def vertex_normals_native(kernel, mesh: Mesh, weight: str):
    """(normals, only_degenerate, cancelled, degenerate faces): one native pass over the faces
    (face geometry and weighted vertex sums fused, no per-face array) and one over the vertices."""
    out, only_degenerate, cancelled, degenerate_faces = kernel.vertex_normals(
        mesh.corner_position, mesh.face_start, unit_positions(mesh), weight_code(kernel, weight))
    return out, only_degenerate.view(bool), cancelled, degenerate_faces


def fans_native(kernel, mesh: Mesh, weight: str, crease: float, smoothing_groups: bool, dedup: bool,
                geom: FaceGeometry | None = None, corner_rows: bool = False, threads: int = 0):
    """(normals (n, 3), row (C,) int64, stats) from the native kernel.

    geom None: the kernel computes the face geometry itself, in its first pass. dedup: normals
    holds each distinct normal once (-0 as 0), else one row per fan. corner_rows: normals is
    each corner's normal (C, 3), row is empty. threads: 0 lets the kernel choose (1 or 2); the
    result does not depend on it.
    """
    groups = smoothing_groups_of(mesh) if smoothing_groups else None
    if geom is None:
        record, degenerate, angles = np.zeros((0, 4)), np.zeros(0, np.uint8), np.zeros(0)
    else:
        record, degenerate = geom.record, geom.degenerate.view(np.uint8)
        angles = np.ascontiguousarray(geom.angles) if weight == "angle" else np.zeros(0)
    row, table, stats = kernel.corner_fans(
        mesh.corner_position, mesh.face_start, unit_positions(mesh), record, degenerate, angles,
        np.zeros(0, np.int32) if groups is None else np.ascontiguousarray(groups, np.int32),
        float(np.cos(np.radians(crease))), crease < 180.0, weight_code(kernel, weight), dedup,
        threads, corner_rows)
    return table, row, stats
