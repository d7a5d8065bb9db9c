"""meshtool lint (default rules) on the ~1M-triangle OBJ, against `meshtool convert` of the same file.

Target (issue 15): lint <= 2x convert (read + write), both as subprocesses, best of 3, interleaved.
The machine may be shared, so the CPU time of each child (user + system, from
resource.getrusage(RUSAGE_CHILDREN) deltas) is reported beside the wall time.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

from .common import big_obj_path, out_path


def _meshtool() -> list[str]:
    exe = Path(sys.executable).with_name("meshtool")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]


def _timed(cmd) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def run(report):
    path = big_obj_path()
    convert_cmd = _meshtool() + ["convert", str(path), "-o", str(out_path("lint_convert.obj"))]
    lint_cmd = _meshtool() + ["lint", str(path), "--format", "json", "-o", str(out_path("lint_report.json"))]
    best = {"convert": [float("inf")] * 2, "lint": [float("inf")] * 2}
    for _ in range(3):
        for name, cmd in (("convert", convert_cmd), ("lint", lint_cmd)):
            wall, cpu = _timed(cmd)
            best[name] = [min(best[name][0], wall), min(best[name][1], cpu)]
    report.row("meshtool convert big.obj (subprocess, read + write)", best["convert"][0],
               f"cpu {best['convert'][1]:.3f} s")
    report.row("meshtool lint big.obj (default rules, subprocess)", best["lint"][0],
               f"cpu {best['lint'][1]:.3f} s")
    report.ratio("lint / convert (wall)", best["lint"][0], best["convert"][0], "<= 2")
    report.ratio("lint / convert (cpu)", best["lint"][1], best["convert"][1], "<= 2")
