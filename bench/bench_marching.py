"""Marching cubes on a 256^3 grid against scikit-image and VTK flying edges; implicit() against numpy.

Targets (issue 6): marching cubes no slower than scikit-image, within 3x of VTK flying edges, peak
memory (tracemalloc) at most twice the field's; implicit() of a nontrivial expression compared with
evaluating the same expression in plain numpy.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from .common import best_of

N = 256
# a bumpy blob: a sphere with a product-of-sines relief (many cell configurations, ~320k triangles)
EXPR = "sqrt(x^2 + y^2 + z^2) - 0.7 + 0.08 * sin(9*x) * sin(7*y) * sin(8*z)"
# for implicit(): a smooth union of shapes with a relief
IMPLICIT_EXPR = ("smin(sphere(0, 0, 0, 0.55), torus(0, 0, 0, 0.7, 0.18), 0.1) "
                 "+ 0.03 * sin(11*x) * cos(9*y) * sin(13*z)")


def field():
    g = np.linspace(-1.0, 1.0, N)
    x, y, z = np.meshgrid(g, g, g, indexing="ij", sparse=True)
    f = np.sqrt(x ** 2 + y ** 2 + z ** 2) - 0.7 + 0.08 * np.sin(9 * x) * np.sin(7 * y) * np.sin(8 * z)
    return np.ascontiguousarray(f), g[1] - g[0]


def _numpy_implicit(x, y, z):
    """IMPLICIT_EXPR written out in numpy by hand."""
    a = np.sqrt(x * x + y * y + z * z) - 0.55
    ring = np.sqrt(x * x + y * y) - 0.7
    b = np.sqrt(ring * ring + z * z) - 0.18
    k = 0.1
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h) + 0.03 * np.sin(11 * x) * np.cos(9 * y) * np.sin(13 * z)


def run(report):
    from meshtool.ops.implicit import implicit
    from meshtool.ops.marching import cube_tables, marching_cubes

    cube_tables()  # built once per process (about 0.1 s), not part of the per-call cost
    f, h = field()
    report.line(f"field: {N}^3 float64 ({f.nbytes / 1e6:.0f} MB), {EXPR}")

    t_ours, mesh = best_of(lambda: marching_cubes(f, 0.0, (h, h, h), (-1, -1, -1)), 3)
    report.row("meshtool marching_cubes", t_ours, f"{mesh.n_faces} triangles, {len(mesh.positions)} vertices")

    from skimage import measure

    t_sk, (sk_v, sk_f, _, _) = best_of(lambda: measure.marching_cubes(f, 0.0, spacing=(h, h, h)), 3)
    report.row("scikit-image measure.marching_cubes (lewiner)", t_sk, f"{len(sk_f)} triangles")

    import pyvista as pv

    image = pv.ImageData(dimensions=f.shape, spacing=(h, h, h), origin=(-1, -1, -1))
    image.point_data["f"] = f.ravel(order="F")
    t_vtk, contour = best_of(lambda: image.contour([0.0], scalars="f", method="flying_edges"), 3)
    report.row("VTK flying edges (pyvista contour)", t_vtk, f"{contour.n_cells} triangles")

    try:
        import igl

        nx = f.shape[0]
        gi = np.arange(nx) * h - 1.0
        grid = np.stack([g.ravel(order="F") for g in np.meshgrid(gi, gi, gi, indexing="ij")], 1)
        s = f.ravel(order="F")
        t = time.perf_counter()
        igl_v, igl_f, _ = igl.marching_cubes(s, grid, nx, nx, nx, 0.0)
        report.row("libigl marching_cubes (one run)", time.perf_counter() - t, f"{len(igl_f)} triangles")
    except ImportError:
        pass

    report.ratio("meshtool / scikit-image", t_ours, t_sk, "<= 1")
    report.ratio("meshtool / VTK flying edges", t_ours, t_vtk, "<= 3")

    tracemalloc.start()
    marching_cubes(f, 0.0, (h, h, h), (-1, -1, -1))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    report.line(f"peak memory of marching_cubes (tracemalloc, result included): {peak / 1e6:.0f} MB = "
                f"{peak / f.nbytes:.2f} x the field (target: <= 2)")
    f = contour = image = None  # free the field before the implicit part

    # ---- implicit() against the same expression in numpy
    bounds = (-1, -1, -1, 1, 1, 1)
    t_impl, mesh = best_of(lambda: implicit(IMPLICIT_EXPR, bounds, N), 2)
    report.line(f"implicit: {IMPLICIT_EXPR}")
    report.row("meshtool implicit (evaluate in slabs + march)", t_impl,
               f"{mesh.n_faces} triangles")
    g = np.linspace(-1.0, 1.0, N)

    def dense():
        x, y, z = np.meshgrid(g, g, g, indexing="ij")
        return _numpy_implicit(x, y, z)

    def broadcast():
        x, y, z = np.meshgrid(g, g, g, indexing="ij", sparse=True)
        return _numpy_implicit(x, y, z)

    t_dense, values = best_of(dense, 2)
    report.row("numpy: evaluate on dense meshgrid arrays", t_dense)
    t_sparse, values = best_of(broadcast, 2)
    report.row("numpy: evaluate on broadcast (sparse) coordinates", t_sparse)
    t_mc, _ = best_of(lambda: marching_cubes(values, 0.0, (g[1] - g[0],) * 3, (-1, -1, -1)), 2)
    report.row("numpy broadcast evaluation + marching_cubes", t_sparse + t_mc)
    report.ratio("implicit / (numpy broadcast evaluation + marching_cubes)", t_impl, t_sparse + t_mc, "~1")
    report.ratio("implicit / numpy dense evaluation alone", t_impl, t_dense)
    field_bytes = values.nbytes
    values = None
    tracemalloc.start()
    implicit(IMPLICIT_EXPR, bounds, N)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    report.line(f"peak memory of implicit: {peak / 1e6:.0f} MB (the whole field would be "
                f"{field_bytes / 1e6:.0f} MB)")
