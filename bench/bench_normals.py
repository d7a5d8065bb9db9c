"""Normals on the ~1M-triangle mesh: meshtool vs libigl, VTK (pyvista), trimesh; the whole command.

Targets (issue 4):
  vertex normals per weighting       <= 2x igl.per_vertex_normals (C++)
  split / vertex normals             >= 3x faster than pyvista compute_normals and trimesh
  `meshtool normals big.obj -o out`  <= 0.4x the wall time of the same job in pyvista
                                     (read, compute_normals, save) in one Python process
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from .common import best_of, best_of_pair, big_mesh, big_obj_path, out_path

PYVISTA_JOB = """
import sys, pyvista as pv
mesh = pv.read(sys.argv[1])
mesh = mesh.compute_normals(split_vertices=True, feature_angle=float(sys.argv[3]),
                            consistent_normals=False)
mesh.save(sys.argv[2])
"""


def _wall(cmd) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def run(report):
    import igl
    import pyvista as pv
    import trimesh

    from meshtool.ops import normals as ops
    from meshtool.ops.normals.backends import fans_native, resolve
    from meshtool.refs.adapters import to_pyvista
    from meshtool.refs.normals import igl_weighting

    mesh = big_mesh()
    V, F = mesh.positions, mesh.triangles()
    report.line(f"mesh: {len(V)} positions, {len(F)} triangles")

    for weight in ops.WEIGHTS:
        w = igl_weighting(weight)
        theirs, _ = best_of(lambda w=w: igl.per_vertex_normals(V, F, w), 3)
        ours, _ = best_of(lambda weight=weight: ops.vertex_normals(mesh, weight), 3)
        report.row(f"igl.per_vertex_normals ({weight})", theirs)
        report.row(f"meshtool vertex_normals ({weight})", ours)
        report.ratio(f"meshtool / igl ({weight})", ours, theirs, "<= 2")

    poly = to_pyvista(mesh)
    for crease in (30.0, 180.0):
        (theirs, _), (ours, _) = best_of_pair(lambda c=crease: poly.compute_normals(
            split_vertices=True, feature_angle=c, consistent_normals=False),
            lambda c=crease: ops.corner_normals(mesh, "uniform", c), 3)
        (theirs_op, _), (full, _) = best_of_pair(lambda c=crease: poly.compute_normals(
            split_vertices=True, feature_angle=c, consistent_normals=False),
            lambda c=crease: ops.normals(mesh, weight="uniform", crease=c), 3)
        theirs = min(theirs, theirs_op)
        report.row(f"pyvista compute_normals (split, feature angle {crease:g})", theirs)
        report.row(f"meshtool corner_normals (uniform, crease {crease:g})", ours)
        report.row(f"meshtool normals() op incl. dedup (crease {crease:g})", full)
        report.ratio(f"pyvista / meshtool corner_normals ({crease:g})", theirs, ours, ">= 3")
        report.ratio(f"pyvista / meshtool normals() op ({crease:g})", theirs, full, ">= 3")
        native = resolve("auto")
        if native is not None:  # for the record: the split-normal kernel on one thread
            one, _ = best_of(lambda c=crease, k=native: fans_native(
                k, mesh, "uniform", c, True, True, threads=1), 3)
            report.row(f"meshtool split-normal kernel, one thread (crease {crease:g})", one)

    default, _ = best_of(lambda: ops.normals(mesh), 3)
    report.row("meshtool normals() op, command defaults (angle, crease 180)", default)
    report.ratio("pyvista (feature angle 180) / meshtool default op", theirs, default, ">= 3")
    # as pyvista users call it: its defaults also re-orient faces consistently (more work)
    as_called, _ = best_of(lambda: poly.compute_normals(split_vertices=True), 3)
    report.row("pyvista compute_normals(split_vertices=True), its defaults", as_called)
    report.ratio("pyvista as called / meshtool default op", as_called, default, ">= 3")

    def trimesh_normals():
        tm = trimesh.Trimesh(V, F, process=False)
        return tm.vertex_normals

    theirs, _ = best_of(trimesh_normals, 2)
    ours, _ = best_of(lambda: ops.vertex_normals(mesh, "angle"), 3)
    report.row("trimesh Trimesh(process=False).vertex_normals (angle)", theirs)
    report.ratio("trimesh / meshtool vertex_normals (angle)", theirs, ours, ">= 3")
    del pv

    # the whole command, as a user runs it, against the same job in one pyvista process
    src = str(big_obj_path())
    exe = Path(sys.executable).with_name("meshtool")
    ours_out, theirs_out = str(out_path("normals_meshtool.obj")), str(out_path("normals_pyvista.obj"))
    env_cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]
    ours_cmd = env_cmd + ["normals", src, "-o", ours_out]
    theirs_cmd = [sys.executable, "-c", PYVISTA_JOB, src, theirs_out, "180"]
    ours = min(_wall(ours_cmd) for _ in range(2))
    theirs = min(_wall(theirs_cmd) for _ in range(2))
    report.row("meshtool normals big.obj -o out.obj (wall)", ours)
    report.row("pyvista read + compute_normals + save .obj (wall)", theirs)
    report.ratio("meshtool / pyvista whole job", ours, theirs, "<= 0.4")
    for path in (ours_out, theirs_out):
        try:
            os.unlink(path)
        except OSError:
            pass
