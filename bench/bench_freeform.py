"""Free-form evaluation and tessellation (issue 27): meshtool's native evaluation per point against
geomdl (NURBS-Python) and scipy.interpolate, and the Newell teapot tessellated at 1e-4 of its size.

Targets: evaluation >= 50x geomdl and >= 1x scipy.interpolate.BSpline per point (meshtool on
MESHTOOL_THREADS, 2 by default here), the teapot at a tolerance of 1e-4 x its bounding-box
diagonal in under 0.5 s. Each time is the median of 5 runs (the two sides of a comparison
alternate); geomdl, a pure-Python library, evaluates fewer points (per-point times are compared).
The machine may be loaded by other work: ratios are noisier than their medians suggest.
"""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RUNS = 5


def _median_pair(ours, theirs, n=RUNS):
    times = ([], [])
    for _ in range(n):
        for k, fn in enumerate((ours, theirs)):
            t = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t)
    return statistics.median(times[0]), statistics.median(times[1])


def _curve(n_control=40, p=3, seed=1):
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.random(n_control - p - 1))
    knots = np.concatenate([[0.0] * (p + 1), inner, [1.0] * (p + 1)])
    return knots, rng.normal(size=(n_control, 3)), p


def run(report):
    os.environ.setdefault("MESHTOOL_THREADS", "2")
    from scipy.interpolate import BSpline, NdBSpline

    from meshtool.ops.tessellate.basis import Direction, curve_points, surface_points

    knots, c, p = _curve()
    d = Direction("bspline", p, knots, len(c))
    t = np.linspace(0, 1, 1_000_000)
    spline = BSpline(knots, c, p)
    ours, theirs = _median_pair(lambda: curve_points(d, c, t, derivative=False), lambda: spline(t))
    report.row("meshtool cubic B-spline curve, 1,000,000 points", ours)
    report.row("scipy.interpolate.BSpline, same points", theirs)
    report.ratio("scipy / meshtool per point (curve)", theirs, ours, ">= 1.0")

    try:
        from geomdl import BSpline as GeoBSpline
    except ImportError:
        report.line("geomdl not installed: its comparison skipped")
        GeoBSpline = None
    if GeoBSpline is not None:
        curve = GeoBSpline.Curve(normalize_kv=False)
        curve.degree = p
        curve.ctrlpts = c.tolist()
        curve.knotvector = knots.tolist()
        few = np.linspace(0, 1, 5000)
        geo = statistics.median(_timed(lambda: curve.evaluate_list(few.tolist())) for _ in range(3))
        report.row("geomdl BSpline.Curve.evaluate_list, 5,000 points", geo)
        report.ratio("geomdl / meshtool per point (curve)", geo / len(few), ours / len(t), ">= 50")

    # a bicubic surface of 20 x 20 control points
    rng = np.random.default_rng(2)
    ks = np.concatenate([[0.0] * 4, np.linspace(0, 1, 18)[1:-1], [1.0] * 4])
    grid = rng.normal(size=(20, 20, 3))
    du = Direction("bspline", 3, ks, 20)
    u, v = rng.random(200_000), rng.random(200_000)
    nd = NdBSpline((ks, ks), grid.transpose(1, 0, 2), (3, 3))
    xi = np.column_stack([u, v])
    ours_s, theirs_s = _median_pair(lambda: surface_points(du, du, grid, u, v, derivatives=False),
                                    lambda: nd(xi))
    with_d = statistics.median(_timed(lambda: surface_points(du, du, grid, u, v))
                               for _ in range(RUNS))
    report.row("meshtool bicubic B-spline surface, 200,000 points", ours_s)
    report.row("meshtool, same points with Su and Sv", with_d)
    report.row("scipy.interpolate.NdBSpline, same points", theirs_s)
    report.ratio("scipy / meshtool per point (surface)", theirs_s, ours_s, ">= 1.0")
    if GeoBSpline is not None:
        surf = GeoBSpline.Surface(normalize_kv=False)
        surf.degree_u = surf.degree_v = 3
        surf.ctrlpts_size_u = surf.ctrlpts_size_v = 20
        surf.ctrlpts = grid.transpose(1, 0, 2).reshape(-1, 3).tolist()
        surf.knotvector_u = surf.knotvector_v = ks.tolist()
        pts = list(zip(u[:2000].tolist(), v[:2000].tolist(), strict=True))
        geo_s = statistics.median(_timed(lambda: surf.evaluate_list(pts)) for _ in range(3))
        report.row("geomdl BSpline.Surface.evaluate_list, 2,000 points", geo_s)
        report.ratio("geomdl / meshtool per point (surface)", geo_s / 2000, ours_s / len(u), ">= 50")

    _teapot(report)
    _trimmed(report)


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def _teapot(report):
    import warnings

    from meshtool.obj.reader import parse_obj
    from meshtool.ops.tessellate import tessellate

    warnings.simplefilter("ignore")
    mesh = parse_obj((ROOT / "data" / "freeform" / "teapot.obj").read_bytes())
    size = float(np.linalg.norm(mesh.positions.max(axis=0) - mesh.positions.min(axis=0)))
    times, triangles = [], 0
    for _ in range(RUNS):
        t = time.perf_counter()
        out, summary = tessellate(mesh, tolerance=1e-4 * size)
        times.append(time.perf_counter() - t)
        triangles = summary["triangles"]
    report.row(f"meshtool tessellate teapot, tolerance {1e-4 * size:.2g} (1e-4 of its size)",
               statistics.median(times), f"{triangles:,} triangles, range "
                                         f"{min(times):.3f}..{max(times):.3f} s")
    report.ratio("teapot time / 0.5 s", statistics.median(times), 0.5, "<= 1.0")


def _trimmed(report):
    """The trimmed barrel (two curved patches with a hole each) at 1e-4: the grid's cells kept,
    the band around each hole cut and refined (no target of its own: the cost of trimming)."""
    from meshtool.obj.reader import parse_obj
    from meshtool.ops.tessellate import tessellate

    data = (ROOT / "data" / "freeform" / "trimmed_barrel.obj").read_bytes()
    for name, text in (("trimmed barrel", data), ("same barrel untrimmed",
                                                  data.replace(b"hole 0 4 1\n", b""))):
        mesh = parse_obj(text)
        times = []
        for _ in range(RUNS):
            t = time.perf_counter()
            _, summary = tessellate(mesh, tolerance=1e-4)
            times.append(time.perf_counter() - t)
        report.row(f"meshtool tessellate {name}, tolerance 1e-4", statistics.median(times),
                   f"{summary['triangles']:,} triangles, range {min(times):.3f}..{max(times):.3f} s")
