"""Welding the ~1M-triangle soup: meshtool vs libigl and trimesh, plus `meshtool convert` as users run it.

The soup is bench.common.big_mesh() made into a soup by meshtool's own convert(index="soup"):
2,999,088 corners, each with its own position, texcoord and normal. Every library gets the same
arrays; only the merge itself is timed (building a trimesh.Trimesh is set-up, not merging).

Target (issue 3): welding faster than both trimesh's merge_vertices and igl.remove_duplicate_vertices.
"""

from __future__ import annotations

import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from .common import best_of, big_mesh, big_obj_path, out_path


def _trimesh(positions, triangles, uv=None, normals=None):
    import trimesh

    kw = {}
    if uv is not None:
        kw["visual"] = trimesh.visual.TextureVisuals(uv=uv)
    if normals is not None:
        kw["vertex_normals"] = normals
    return trimesh.Trimesh(vertices=positions, faces=triangles, process=False, validate=False, **kw)


def _time_trimesh(make, n, **merge_kw):
    """Best time of trimesh's merge_vertices over n fresh meshes (it merges in place)."""
    best, count = float("inf"), None
    for _ in range(n):
        mesh = make()
        t = time.perf_counter()
        mesh.merge_vertices(**merge_kw)
        best = min(best, time.perf_counter() - t)
        count = len(mesh.vertices)
    return best, count


def run(report):
    import igl

    from meshtool.core.rows import weld_rows
    from meshtool.ops.index import convert

    big = big_mesh()
    t_soup, soup = best_of(lambda: convert(big, index="soup"), 1)
    report.row(f"meshtool convert(index='soup') of big_mesh ({big.n_faces} triangles)", t_soup,
               f"{len(soup.positions)} corners")
    V = soup.positions
    F = soup.corner_position.reshape(-1, 3)
    UV = soup.texcoords
    N = soup.normals
    runs = 3

    # ---- positions only, exact duplicates: the job all three do the same way
    def ours_positions():
        inverse, first = weld_rows(V)
        return V[first], inverse[F]

    t_ours, (sv, _) = best_of(ours_positions, runs)
    report.row("meshtool weld positions (exact) + remap faces", t_ours, f"{len(sv)} positions")
    t_igl, res = best_of(lambda: igl.remove_duplicate_vertices(V, F, 0.0), runs)
    report.row("igl.remove_duplicate_vertices(V, F, 0)", t_igl, f"{len(res[0])} positions")
    t_tm, n_tm = _time_trimesh(lambda: _trimesh(V, F), runs, merge_tex=True, merge_norm=True)
    report.row("trimesh merge_vertices (positions only, 8 digits)", t_tm, f"{n_tm} positions")
    assert len(sv) == len(res[0]) == n_tm, "libraries disagree on the merged count"
    report.ratio("meshtool / igl, positions", t_ours, t_igl, "< 1")
    report.ratio("meshtool / trimesh, positions", t_ours, t_tm, "< 1")

    # ---- the whole mesh: soup -> multi-indexed (positions, texcoords, normals, faces remapped)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_full, multi = best_of(lambda: convert(soup, weld=True), runs)
    report.row("meshtool convert(soup, weld=True): v, vt, vn + faces", t_full,
               f"{len(multi.positions)} / {len(multi.texcoords)} / {len(multi.normals)}")
    t_igl3, res3 = best_of(lambda: [igl.remove_duplicate_vertices(A, F, 0.0) for A in (V, UV, N)], runs)
    report.row("igl.remove_duplicate_vertices on v, vt, vn (3 calls)", t_igl3,
               " / ".join(str(len(r[0])) for r in res3))
    report.ratio("meshtool / igl, v + vt + vn", t_full, t_igl3, "< 1")

    # ---- single-indexed: one vertex per distinct (v, vt, vn), what trimesh's merge does with uv+normals
    t_single, single = best_of(lambda: convert(soup, index="single"), runs)
    report.row("meshtool convert(soup, index='single')", t_single, f"{len(single.positions)} vertices")
    t_tm3, n_tm3 = _time_trimesh(lambda: _trimesh(V, F, UV, N), runs, merge_tex=False, merge_norm=False,
                                 digits_vertex=8, digits_uv=8, digits_norm=8)
    report.row("trimesh merge_vertices with uv + normals (8 digits)", t_tm3, f"{n_tm3} vertices")
    report.ratio("meshtool / trimesh, (v, vt, vn) tuples", t_single, t_tm3, "< 1")

    # ---- welding within a tolerance (meshtool: distance; igl / trimesh: grid snapping)
    tol = 1e-6
    t_tol, (inv, first) = best_of(lambda: weld_rows(V + 0.0, tol), runs)
    report.row(f"meshtool weld positions within {tol:g}", t_tol, f"{len(first)} positions")
    t_igl_tol, res_tol = best_of(lambda: igl.remove_duplicate_vertices(V, F, tol), runs)
    report.row(f"igl.remove_duplicate_vertices(V, F, {tol:g})", t_igl_tol, f"{len(res_tol[0])} positions")
    t_tm_tol, n_tm_tol = _time_trimesh(lambda: _trimesh(V, F), runs, merge_tex=True, merge_norm=True,
                                       digits_vertex=6)
    report.row("trimesh merge_vertices (digits_vertex=6)", t_tm_tol, f"{n_tm_tol} positions")
    report.ratio("meshtool / igl, tolerance", t_tol, t_igl_tol, "< 1")
    report.ratio("meshtool / trimesh, tolerance", t_tol, t_tm_tol, "< 1")

    # ---- the I/O path as users see it: a process that reads and writes the big OBJ
    src = big_obj_path()
    dst = out_path("convert_out.obj")
    exe = Path(sys.executable).with_name("meshtool")
    cmd = [str(exe), "convert", str(src), "-o", str(dst)]

    def convert_process():
        subprocess.run(cmd, check=True)

    t_cli, _ = best_of(convert_process, 2)
    size_mb = src.stat().st_size / 1e6
    report.row(f"meshtool convert big.obj -o out.obj (subprocess, {size_mb:.0f} MB)", t_cli,
               f"{2 * size_mb / t_cli:.0f} MB/s read+write")
    dst.unlink(missing_ok=True)
    np.testing.assert_equal(len(multi.positions), len(big.positions))
