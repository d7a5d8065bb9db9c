"""triangulate: meshtool vs pyvista (VTK) on a 1M-quad mesh and a mixed 5..12-gon mesh, and vs
mapbox_earcut on single concave 100,000-corner polygons.

Every library is timed on its own in-memory representation, built once before timing:
meshtool.triangulate(Mesh) -> Mesh (positions, corner indices and face attributes carried), pyvista
PolyData.triangulate() -> PolyData, mapbox_earcut.triangulate_float64(xy, rings) -> indices,
meshtool.triangulate_polygon(xy) -> (n-2, 3) indices. Best of 3 runs each.
"""

from __future__ import annotations

import numpy as np

from bench.common import best_of, best_of_pair


def quad_grid(n: int = 1000):
    """n x n quads on a gently curved sheet; every vertex (3i, 3j) pushed 0.6 along the diagonal
    into its quad, which makes 1 quad in 9 concave (a dart)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    push = 0.6 * ((i % 3 == 0) & (j % 3 == 0) & (i < n) & (j < n))
    x, y = i + push, j + push
    z = 0.05 * np.sin(0.05 * x) * np.cos(0.07 * y)
    positions = np.stack([x, y, z], -1).reshape(-1, 3)
    a = (i[:n, :n] * (n + 1) + j[:n, :n]).ravel()
    return positions, np.stack([a, a + n + 1, a + n + 2, a + 1], 1)


def mixed_polygons(count: int = 100_000, seed: int = 5):
    """`count` star-shaped (mostly concave) polygons of 5..12 corners on a tilted plane, each with
    its own corners; returns positions (C, 3) and the polygons as a list of index arrays."""
    rng = np.random.default_rng(seed)
    degrees = rng.integers(5, 13, count)
    start = np.concatenate([[0], np.cumsum(degrees)])
    local = np.arange(start[-1]) - np.repeat(start[:-1], degrees)
    angle = 2 * np.pi * (local + 0.4 * rng.random(start[-1])) / np.repeat(degrees, degrees)
    radius = np.where(local % 2 == 0, 1.0, 0.45) * (0.8 + 0.4 * rng.random(start[-1]))
    cx = np.repeat(3.0 * (np.arange(count) % 400), degrees)
    cy = np.repeat(3.0 * (np.arange(count) // 400), degrees)
    x, y = cx + radius * np.cos(angle), cy + radius * np.sin(angle)
    positions = np.stack([x, y, 0.2 * x - 0.1 * y], -1)
    return positions, start


def spiral_band(n: int = 100_000):
    """A 5-turn spiral band outline of n corners (deep nested concavity), counter-clockwise."""
    k = n // 2
    s = np.linspace(0, 10 * np.pi, k)
    outer = np.stack([(1 + s) * np.cos(s), (1 + s) * np.sin(s)], 1)
    inner = np.stack([(1.6 + s) * np.cos(s), (1.6 + s) * np.sin(s)], 1)[::-1]
    xy = np.concatenate([outer, inner])
    x, y = xy[:, 0], xy[:, 1]
    if np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) < 0:
        xy = xy[::-1].copy()
    return xy


def random_star(n: int = 100_000, seed: int = 0):
    """A star of n corners alternating between radius ~1 and ~0.5 (random within 30 %)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = np.where(np.arange(n) % 2 == 0, 1.0, 0.5) * (1 + 0.3 * rng.random(n))
    return np.stack([r * np.cos(t), r * np.sin(t)], 1)


def gear_outline(n: int = 100_000):
    """A wavy round outline of n corners (1000 shallow teeth): concave everywhere but mildly."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.05 * np.sin(1000 * t) + 0.02 * np.sin(37 * t)
    return np.stack([r * np.cos(t), r * np.sin(t)], 1)


def _vtk_cells(start, corners):
    deg = np.diff(start)
    return np.insert(corners, start[:-1], deg)


def run(report):
    import warnings

    warnings.simplefilter("ignore")
    _quads(report)
    _mixed(report)
    for name, xy in (("spiral band", spiral_band()), ("random star", random_star()),
                     ("gear outline", gear_outline())):
        _big_polygon(report, name, xy)


def _quads(report):
    import pyvista as pv

    from meshtool import Mesh
    from meshtool.ops.triangulate import triangulate

    positions, quads = quad_grid(1000)
    mesh = Mesh.from_polygons(positions, quads)
    poly = pv.PolyData(positions, _vtk_cells(np.arange(0, 4 * len(quads) + 1, 4), quads.ravel()))
    (ours, out), (theirs, ref) = best_of_pair(lambda: triangulate(mesh), lambda: poly.triangulate())
    assert out.n_faces == ref.n_cells == 2 * len(quads)
    report.row(f"meshtool triangulate, {len(quads):,} quads (1 in 9 concave)", ours)
    report.row("pyvista PolyData.triangulate, same quads", theirs)
    ours_q, _ = best_of(lambda: triangulate(mesh, quality=True))
    report.row("meshtool triangulate --quality, same quads", ours_q)
    report.ratio("meshtool / pyvista, 1M quads", ours, theirs, "<= 1.0")


def _mixed(report):
    import pyvista as pv

    from meshtool import Mesh
    from meshtool.ops.triangulate import triangulate

    positions, start = mixed_polygons()
    corners = np.arange(start[-1])
    mesh = Mesh.from_polygons(positions, np.split(corners, start[1:-1]))
    poly = pv.PolyData(positions, _vtk_cells(start, corners))
    ours, out = best_of(lambda: triangulate(mesh))
    theirs, ref = best_of(lambda: poly.triangulate())
    assert out.n_faces == ref.n_cells == int(start[-1]) - 2 * (len(start) - 1)
    report.row(f"meshtool triangulate, {len(start) - 1:,} mixed 5..12-gons", ours)
    report.row("pyvista PolyData.triangulate, same polygons", theirs)
    ours_q, _ = best_of(lambda: triangulate(mesh, quality=True))
    report.row("meshtool triangulate --quality, same polygons", ours_q)
    report.ratio("meshtool / pyvista, mixed 5..12-gons", ours, theirs, "no target")


def _big_polygon(report, name, xy):
    import mapbox_earcut

    from meshtool.ops.triangulate import triangulate_polygon

    n = len(xy)
    rings = np.array([n], dtype=np.uint32)
    ours, tri = best_of(lambda: triangulate_polygon(xy))
    theirs, ref = best_of(lambda: mapbox_earcut.triangulate_float64(xy, rings))
    assert tri.shape == (n - 2, 3)
    report.row(f"meshtool triangulate_polygon, {name} of {n:,} corners", ours)
    report.row(f"mapbox_earcut.triangulate_float64, same {name}", theirs, f"({len(ref) // 3:,} triangles)")
    ours_q, _ = best_of(lambda: triangulate_polygon(xy, quality=True))
    report.row(f"meshtool triangulate_polygon quality=True, same {name}", ours_q)
    report.ratio(f"meshtool / mapbox_earcut, {name}", ours, theirs, "<= 1.5")
