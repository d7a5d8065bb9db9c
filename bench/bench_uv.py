"""uv-check on the ~1M-triangle UV-mapped OBJ, against `meshtool convert` of the same file.

Target (issue 8): all checks (with --resolution, so padding too) at most 2.5x the time of
`meshtool convert` (read + write), both timed as subprocesses, best of 3, interleaved so that load
from other processes hits both alike. Beside it: the in-process split (read / checks), libigl's
doublearea (the reference for flipped/degenerate) on the same triangles, and the exact brute-force
overlap reference on a window of the layout (all pairs: it cannot run on the whole mesh).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .common import best_of, big_mesh, big_obj_path, out_path


def _meshtool() -> list[str]:
    exe = Path(sys.executable).with_name("meshtool")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]


def _timed(cmd) -> tuple[float, bytes]:
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, check=False)
    seconds = time.perf_counter() - t
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    return seconds, proc.stdout


def run(report):
    path = big_obj_path()
    converted = out_path("uv_convert.obj")
    convert_cmd = _meshtool() + ["convert", str(path), "-o", str(converted)]
    check_cmd = _meshtool() + ["uv-check", str(path), "--resolution", "4096", "--json"]
    best_convert = best_check = float("inf")
    output = b""
    for _ in range(3):
        best_convert = min(best_convert, _timed(convert_cmd)[0])
        seconds, output = _timed(check_cmd)
        best_check = min(best_check, seconds)
    result = json.loads(output)
    report.row("meshtool convert big.obj (subprocess, read + write)", best_convert)
    report.row("meshtool uv-check big.obj --resolution 4096 (subprocess)", best_check,
               f"{result['faces']} faces, ok={result['ok']}")
    report.ratio("uv-check / convert", best_check, best_convert, "<= 2.5")

    # in process: where the time goes (numpy defaults, as a library user has them)
    import meshtool
    from meshtool.ops.uv import analyze_uv
    from meshtool.refs.uv import BRUTE_FORCE_LIMIT, brute_force_overlaps, igl_face_areas
    from meshtool.refs.uv import window as nearest

    t = time.perf_counter()
    meshtool.read_obj(path)
    report.row("  in process: meshtool.read_obj", time.perf_counter() - t)
    mesh = big_mesh()
    ours, analysis = best_of(lambda: analyze_uv(mesh, resolution=4096), 2)
    report.row("  in process: analyze_uv, all checks (best of 2)", ours)
    c = analysis.report["checks"]
    report.line(f"  found: {c['islands']['count']} island(s), {c['seams']['count']} seam edges, "
                f"{c['flipped']['count']} flipped, {c['degenerate']['count']} degenerate, "
                f"{c['overlap']['count']} overlapping pairs, stretch p95 {c['stretch']['p95']:.3g}")

    # libigl: signed double areas of the same UV and 3D triangles (flipped/degenerate reference)
    t = time.perf_counter()
    uv_area, _ = igl_face_areas(mesh, analysis)
    igl_seconds = time.perf_counter() - t
    same_sign = int((np.sign(uv_area) == np.sign(analysis.face_area_uv)).sum())
    report.row("  libigl doublearea of UV + 3D triangles (reference)", igl_seconds,
               f"same UV winding on {same_sign} of {mesh.n_faces} faces")

    # exact brute force on a window, plus a copy of it slid by a third of a triangle so that it
    # overlaps everywhere: what all pairs cost, vs the grid on the same triangles
    from meshtool.ops.uv.overlap import overlapping_triangles

    tri_uv = analysis.corner_uv[analysis.tri_corner]
    half = BRUTE_FORCE_LIMIT // 2
    window = nearest(tri_uv, np.median(tri_uv.reshape(-1, 2), axis=0), half)
    step = float(np.abs(tri_uv[window, 1] - tri_uv[window, 0]).max()) / 3.0
    tris = np.concatenate([tri_uv[window], tri_uv[window] + step])
    faces = np.concatenate([analysis.tri_face[window], analysis.tri_face[window] + mesh.n_faces])
    t = time.perf_counter()
    reference = brute_force_overlaps(tris, faces)
    brute = time.perf_counter() - t
    t = time.perf_counter()
    ti, tj, area, _, _ = overlapping_triangles(tris, faces)
    grid = time.perf_counter() - t
    same = set(zip(ti.tolist(), tj.tolist(), strict=True)) == set(reference)
    dev = abs(float(area.sum()) - sum(reference.values())) / max(sum(reference.values()), 1e-300)
    report.row(f"  overlap, {len(tris)} triangles (window + shifted copy): exact all-pairs reference",
               brute, f"{len(reference)} pairs")
    report.row(f"  overlap, {len(tris)} triangles (window + shifted copy): meshtool grid + clipping",
               grid, f"{len(ti)} pairs, same pairs: {same}, area deviation {dev:.2g}")
