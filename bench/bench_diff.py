"""meshtool diff on two ~1M-triangle meshes, against VTK and libigl on the same samples.

Targets (issue 14), one run, side by side:
  * the whole distance computation (compare(): sampling, both directions' closest points,
    attributes, stats) <= 0.5x VTK (vtkImplicitPolyDataDistance over the same sample points, both
    directions, locator build included) and <= 1.5x libigl's point_mesh_squared_distance called
    directly on the same points;
  * `meshtool diff` of two identical 100 MB files <= 2x `meshtool convert` of one (subprocesses).
B is A with every position moved by N(0, 1e-4) noise (the same topology and attributes).
"""

from __future__ import annotations

import time

import numpy as np

from .common import best_of, big_mesh, big_obj_path, meshtool_command, out_path, timed_command


def run(report):
    import meshtool
    from meshtool.mesh import Mesh
    from meshtool.ops.diff import compare
    from meshtool.refs.adapters import to_pyvista
    from meshtool.refs.diff import _igl, _vtk

    a = big_mesh()
    rng = np.random.default_rng(0)
    b = a.replace(positions=a.positions + rng.normal(0, 1e-4, a.positions.shape))
    samples = 1_000_000
    seconds, result = best_of(lambda: compare(a, b, samples=samples, structure=False), 2)
    r = result.report
    report.row("meshtool compare(): 1M samples + vertices, both directions", seconds,
               f"{r['distance']['a_to_b']['samples']} + {r['distance']['b_to_a']['samples']} samples, "
               f"hausdorff {r['distance']['hausdorff']:.3g}")
    q = result.queries
    t = time.perf_counter()
    _igl(q["a_points"], b.positions, q["b_triangles"])
    _igl(q["b_points"], a.positions, q["a_triangles"])
    igl_seconds = report.row("libigl point_mesh_squared_distance, same points, both ways",
                             time.perf_counter() - t)
    t = time.perf_counter()
    _vtk(q["a_points"], to_pyvista(Mesh.from_triangles(b.positions, q["b_triangles"])))
    _vtk(q["b_points"], to_pyvista(Mesh.from_triangles(a.positions, q["a_triangles"])))
    vtk_seconds = report.row("VTK vtkImplicitPolyDataDistance, same points, both ways",
                             time.perf_counter() - t)
    report.ratio("meshtool distance computation / VTK", seconds, vtk_seconds, "<= 0.5")
    report.ratio("meshtool distance computation / libigl direct", seconds, igl_seconds, "<= 1.5")

    path = big_obj_path()
    copy = out_path("diff_copy.obj")
    if not copy.exists() or copy.stat().st_size != path.stat().st_size:
        copy.write_bytes(path.read_bytes())
    converted = out_path("diff_convert.obj")
    best_convert = best_diff = float("inf")
    for _ in range(3):
        convert = meshtool_command() + ["convert", path, "-o", converted]
        best_convert = min(best_convert, timed_command(convert)[0])
        best_diff = min(best_diff, timed_command(meshtool_command() + ["diff", path, copy, "--json"])[0])
    report.row("meshtool convert big.obj (subprocess)", best_convert)
    report.row("meshtool diff big.obj copy.obj, identical (subprocess)", best_diff)
    report.ratio("diff identical / convert", best_diff, best_convert, "<= 2")
    del meshtool
