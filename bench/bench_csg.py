"""meshtool csg: overhead around manifold3d, and the whole command against pyvista's boolean_difference.

Inputs: two overlapping closed UV spheres (lat-long grid + pole fans, a UV seam column, v/vt/vn on
every corner), 203,320 triangles each, written once to bench/out/csg_a.obj and csg_b.obj.

Targets (issue 7): meshtool's work around the manifold3d call (conversion in and out, attribute
mapping) at most 0.5x the boolean itself; the whole command against pyvista's boolean_difference
(time, and whether pyvista's result is closed).

What counts as whose (csg(timings=...)): meshtool's are the triangulation and input tests, the
(position, texcoord, normal) tuples and their property rows, the arrays handed to Mesh64 (already
of its dtypes, so its binding copies them once), and on the way out the conversion of manifold3d's
arrays and lists to numpy, the attribute mapping and the output Mesh. manifold3d's are the
Mesh64 + Manifold constructors (its own half-edge build and checks, which csg's input test reuses
through a count comparison), the boolean, and to_mesh64 with the reads of its fields (the binding
builds Python lists there). The ratio is printed both against the boolean alone (the issue's
wording) and against all of manifold3d's time.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from tests.primitives import uv_sphere

from .common import best_of, out_path, write_obj_fast

N_THETA, N_PHI = 300, 340  # 2 * 299 * 340 - 2 * 340 + 2 * 340 = 203,320 triangles


def inputs() -> tuple[Path, Path]:
    paths = []
    for name, center, radius in (("csg_a.obj", (0, 0, 0), 1.0), ("csg_b.obj", (0.5, 0.3, 0.2), 0.9)):
        path = out_path(name)
        if not path.exists():
            s = uv_sphere(N_THETA, N_PHI, center, radius)
            write_obj_fast(path.with_suffix(".tmp"), s.positions, s.texcoords, s.normals, s.triangles(),
                            s.corner_texcoord.reshape(-1, 3), s.corner_normal.reshape(-1, 3))
            os.replace(path.with_suffix(".tmp"), path)
        paths.append(path)
    return paths[0], paths[1]


def _pyvista_job(a: Path, b: Path, out: Path):
    """The same job with pyvista/VTK: read both OBJ, boolean_difference, write OBJ."""
    import pyvista as pv
    import vtk

    pa = pv.read(str(a)).triangulate()
    pb = pv.read(str(b)).triangulate()
    result = pa.boolean_difference(pb)
    writer = vtk.vtkOBJWriter()
    writer.SetFileName(str(out))
    writer.SetInputData(result)
    writer.Write()
    return result


def run(report):
    import meshtool
    from meshtool.core.geometry import signed_volume
    from meshtool.core.topology import topology_report
    from meshtool.ops.csg import csg

    a_path, b_path = inputs()
    a, b = meshtool.read_obj(a_path), meshtool.read_obj(b_path)
    report.line(f"inputs: 2 closed UV spheres, {a.n_faces:,} + {b.n_faces:,} triangles, v/vt/vn corners")

    # phases inside the op: the best of 7 runs for each phase (the machine is shared: minima are
    # the least disturbed figures of each phase), and each run's own ratio (its median below)
    best, t, run_ratios = float("inf"), {}, []
    for _ in range(7):
        phases = {}
        start = time.perf_counter()
        result = csg("difference", [a, b], timings=phases)
        best = min(best, time.perf_counter() - start)
        for name, seconds in phases.items():
            t[name] = min(t.get(name, float("inf")), seconds)
        run_ratios.append((phases["prepare"] + phases["assemble"]) / phases["boolean"])
    report.row("csg op total (difference)", best, f"{result.n_faces:,} triangles out")
    report.row("  meshtool: input checks, tuples, Mesh64 arrays", t["prepare"])
    report.row("  manifold3d: Mesh64 + Manifold x2 (its checks), volume", t["manifold_in"])
    report.row("  manifold3d: the boolean", t["boolean"])
    report.row("  manifold3d: to_mesh64 + reading its fields", t["manifold_out"])
    report.row("  meshtool: arrays out, attribute mapping, Mesh", t["assemble"])
    ours = t["prepare"] + t["assemble"]
    manifold = t["manifold_in"] + t["boolean"] + t["manifold_out"]
    # the target names "the boolean itself": strictly the boolean operation alone; also against
    # manifold3d's whole call (import, boolean, export)
    report.ratio("meshtool's own work / the boolean operation alone", ours, t["boolean"], "<= 0.5")
    report.line(f"  (the same ratio run by run: median {np.median(run_ratios):.2f}x, "
                f"range {min(run_ratios):.2f}-{max(run_ratios):.2f}x over {len(run_ratios)} runs)")
    report.ratio("meshtool's own work / all manifold3d (in+bool+out)", ours, manifold, "<= 0.5")

    # the boolean alone by trimesh (engine manifold3d, float32, positions only) on the same triangles
    import trimesh
    import trimesh.boolean

    ta, tb = (trimesh.Trimesh(m.positions, m.corner_position.reshape(-1, 3), process=False) for m in (a, b))
    tm_time, tm_result = best_of(lambda: trimesh.boolean.difference([ta, tb], engine="manifold"), 3)
    report.row("trimesh.boolean.difference (manifold engine, positions only)", tm_time,
               f"watertight {tm_result.is_watertight}, no uv/normals/materials")
    report.ratio("meshtool csg op / trimesh boolean", best, tm_time, "report")

    # the whole command, as a user runs it (read two OBJ, csg, write OBJ)
    exe = Path(sys.executable).with_name("meshtool")
    out = out_path("csg_out.obj")
    start = time.perf_counter()
    subprocess.run([str(exe), "-q", "csg", "difference", str(a_path), str(b_path), "-o", str(out)],
                   check=True)
    ours_cmd = report.row("meshtool csg difference a.obj b.obj -o out.obj", time.perf_counter() - start)
    mine = meshtool.read_obj(out)
    topo = topology_report(mine)
    report.line(f"meshtool's result: {'closed' if topo['watertight'] else 'OPEN'}, "
                f"{topo['boundary_edges']} boundary edges, volume {signed_volume(mine):.6f}, "
                f"{len(mine.texcoords):,} texcoords kept/interpolated")

    pv_out = out_path("csg_out_pyvista.obj")
    pv_time, pv_result = best_of(lambda: _pyvista_job(a_path, b_path, pv_out), 1)
    report.row("pyvista: read, boolean_difference, write OBJ", pv_time)
    report.line(f"pyvista's result: {'closed' if pv_result.n_open_edges == 0 else 'OPEN'}, "
                f"{pv_result.n_open_edges} open edges, manifold {pv_result.is_manifold}, "
                f"volume {pv_result.volume:.6f}, {pv_result.n_cells:,} cells, texcoords "
                f"{'kept' if pv_result.active_texture_coordinates is not None else 'lost'}")
    report.ratio("meshtool command / pyvista", ours_cmd, pv_time, "report")
