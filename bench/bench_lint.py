"""meshtool lint (default rules) on the ~1M-triangle OBJ, against `meshtool convert` of the same file.

Target (issue 15): lint <= 2x convert (read + write), both as subprocesses; 3 interleaved
convert/lint pairs, the ratio's median and range.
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
    runs = []  # (convert wall, convert cpu, lint wall, lint cpu), the pair run back to back
    for _ in range(3):
        runs.append(_timed(convert_cmd) + _timed(lint_cmd))
    for k, (cw, cc, lw, lc) in enumerate(runs, 1):
        report.row(f"meshtool convert big.obj (subprocess, read + write), run {k}", cw, f"cpu {cc:.3f} s")
        report.row(f"meshtool lint big.obj (default rules, subprocess), run {k}", lw, f"cpu {lc:.3f} s")
    for label, (c, k) in (("wall", (0, 2)), ("cpu", (1, 3))):
        ratios = [r[k] / r[c] for r in runs]
        median = sorted(range(len(runs)), key=lambda i: ratios[i])[len(runs) // 2]
        report.line(f"lint / convert ({label}): median {ratios[median]:.2f}x "
                    f"(range {min(ratios):.2f}-{max(ratios):.2f}, 3 interleaved pairs; target <= 2)")
        # the ratio row is the median pair's (its ratio is the median of the three)
        report.ratio(f"lint / convert ({label}, median of 3)", runs[median][k], runs[median][c], "<= 2")
