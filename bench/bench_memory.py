"""Peak memory of each command relative to its input: `python -m bench memory`.

Every row runs the `meshtool` command as a subprocess and reads its peak resident set (ru_maxrss
from os.wait4, through a small launcher: see bench.common.launch_measured; the figure
`/usr/bin/time -v` prints as "Maximum resident set size"). The interpreter and the command's
imports cost a fixed baseline, measured as the same command on the 8-vertex data/cube.obj (convert
~32 MiB); every row gives the raw ratio peak / input size and the ratio with the baseline
subtracted, (peak - baseline) / input size. Each row is the median of REPEAT runs
(MESHTOOL_BENCH_REPEAT, default 3).

Inputs (generated once under bench/out/):
  big.obj          the ~100 MB ~1M-triangle v/vt/vn file (bench.common.big_obj_path)
  faces10m.obj     10^7 copies of one face `f 1 2 3` (3 positions): the per-face cost of info
  vonly.obj        ~100 MB of `v` lines only (short numbers): the writer's per-row reservation
Targets (issue 11 item 14): convert and info <= 3x the input, baseline included.
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

import numpy as np

from .common import big_obj_path, launch_measured, out_path

ROOT = Path(__file__).resolve().parent.parent
REPEAT = int(os.environ.get("MESHTOOL_BENCH_REPEAT", "3"))
N_FACES = 10 ** 7
V_ROWS = 5 * 10 ** 6


def peak_rss(args: list[str]) -> tuple[int, int]:
    """(peak resident bytes, exit status) of `meshtool ARGS` (stdout discarded)."""
    _, _, peak, code = launch_measured(args)
    return peak, code


def median_peak(args: list[str], repeat: int = REPEAT) -> int:
    return int(statistics.median(peak_rss(args)[0] for _ in range(repeat)))


def faces_path() -> Path:
    """10^7 copies of `f 1 2 3` after three positions (80 MB)."""
    path = out_path("faces10m.obj")
    if not path.exists():
        tmp = path.with_suffix(".tmp")
        with open(tmp, "wb") as fh:
            fh.write(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n")
            block = b"f 1 2 3\n" * 100_000
            for _ in range(N_FACES // 100_000):
                fh.write(block)
        os.replace(tmp, path)
    return path


def v_only_path() -> Path:
    """5 * 10^6 `v` lines of short (3-decimal) numbers, no elements (about 100 MB)."""
    path = out_path("vonly.obj")
    if not path.exists():
        rng = np.random.default_rng(14)
        tmp = path.with_suffix(".tmp")
        with open(tmp, "w") as fh:
            for s in range(0, V_ROWS, 10 ** 6):
                rows = np.round(rng.uniform(-10, 10, (min(10 ** 6, V_ROWS - s), 3)), 3)
                np.savetxt(fh, rows, fmt="v %.3f %.3f %.3f")
        os.replace(tmp, path)
    return path


def cases(workdir: str) -> list[tuple[str, list[str], Path]]:
    """(label, meshtool arguments with "{in}" for the input, input path) of every row."""
    big, faces, vonly = big_obj_path(), faces_path(), v_only_path()
    out = os.path.join(workdir, "out.obj")
    return [
        ("info big.obj", ["info", "{in}"], big),
        ("convert big.obj -o out.obj", ["convert", "{in}", "-o", out], big),
        ("normals big.obj -o out.obj", ["normals", "{in}", "-o", out], big),
        ("uv-check big.obj", ["uv-check", "{in}"], big),
        ("triangulate big.obj -o out.obj", ["triangulate", "{in}", "-o", out], big),
        ("info faces10m.obj (10^7 x 'f 1 2 3')", ["info", "{in}"], faces),
        ("convert vonly.obj -o out.obj (only v lines)", ["convert", "{in}", "-o", out], vonly),
    ]


def run(report):
    cube = str(ROOT / "data" / "cube.obj")
    report.line(f"median of {REPEAT} runs per row; baseline = the same command on the 8-vertex "
                f"data/cube.obj (the interpreter and the command's imports)")
    report.line(f"{'command':<46} {'input':>8} {'peak':>8} {'baseline':>8} {'raw':>7} {'-baseline':>10}")
    baselines: dict[str, int] = {}
    with tempfile.TemporaryDirectory(prefix="meshtool-bench-memory-") as workdir:
        for label, args, path in cases(workdir):
            size = path.stat().st_size
            if args[0] not in baselines:
                baselines[args[0]] = median_peak([cube if a == "{in}" else a for a in args])
            base = baselines[args[0]]
            peak = median_peak([str(path) if a == "{in}" else a for a in args])
            mib = [f"{n / 2 ** 20:6.0f}Mi" for n in (size, peak, base)]
            report.line(f"{label:<46} {' '.join(mib)} {peak / size:6.2f}x {(peak - base) / size:9.2f}x")
