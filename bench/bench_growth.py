"""Growth rows (issue 13): every command's time and peak memory on the 1M- and the 4M-triangle torus.

Every command that takes a mesh runs as a `meshtool` subprocess on the single-index seam torus of
bench_speed (1416 x 1416 instead of 708 x 708 grid cells: 4.01M instead of 1.00M triangles,
443 MB instead of 105 MB), triangulate on its quad variant. Per command and size: the wall time and
the process CPU time (user + system, from wait4: on a shared machine wall time includes waiting
for a core, CPU time does not), median of RUNS_1M / RUNS_4M runs, and the peak resident set
(ru_maxrss, through a fork launcher as in bench_memory, so the figure is the command's own).

Printed per command: t(4M) / t(1M) (wall, with CPU beside it) and peak(4M) / peak(1M), against
the ratio of the input file sizes (~4.2x). Target: each ratio <= the size ratio x 1.15. The 15 %
is the noise allowance: repeated runs of one command on this machine spread by about 10 % in wall
time (more when other processes share the cores), and a 4M run touches four times the memory, so
it pays a little more in page faults and cache misses for the same work. Peak memory includes the
interpreter and the command's imports (a fixed 40-100 MB), so its ratio sits below the size ratio.

Commands: info, convert, transform --scale 2, normals --crease 30, triangulate (of the quads),
uv-check, lint, diff (the file against itself: both are read, sampled and compared), render (a
256 x 256 picture). package is left out: it copies the OBJ through the same reader and writer as
convert (plus MTL and texture files, which the torus does not have), so its row would repeat
convert's.

Inputs: bench/out/torus_seam.obj and torus_quads_seam.obj (bench_speed.torus_path), and the 4M
files torus4m_seam.obj, torus4m_quads_seam.obj (generated here once, ~1 minute, then cached).
MESHTOOL_BENCH_GROWTH_RUNS=N,M sets the runs (default 3,2); the whole benchmark took 133 s on the
2-core development machine (load average ~4), plus ~2 minutes once to write the 4M files.
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

import numpy as np

from .bench_speed import torus_arrays, torus_path
from .common import launch_measured, out_path, write_obj_fast

N_4M = 1416  # 2 x 1416^2 = 4.01M triangles (the 1M torus is 708 x 708: 1.0025M)
NOISE = 1.15  # the allowance on the size ratio (module docstring)


def _runs() -> tuple[int, int]:
    value = os.environ.get("MESHTOOL_BENCH_GROWTH_RUNS", "3,2").split(",")
    return int(value[0]), int(value[-1])


def torus_4m_path(quads: bool = False) -> Path:
    """The 4M-triangle seam torus (or its 2M quads), written like bench_speed.torus_path, cached."""
    path = out_path("torus4m_quads_seam.obj" if quads else "torus4m_seam.obj")
    if not path.exists():
        pos, tex, nrm, q = torus_arrays(N_4M, N_4M)
        faces = q if quads else np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
        tmp = path.with_suffix(".tmp")
        write_obj_fast(tmp, pos, tex, nrm, faces, faces, faces)
        os.replace(tmp, path)
    return path


def measure(args: list[str]) -> tuple[float, float, int]:
    """(wall s, CPU s, peak bytes) of one `meshtool ARGS` run (stdout discarded)."""
    return launch_measured(args)[:3]


def median_measure(args: list[str], runs: int) -> tuple[float, float, int]:
    results = [measure(args) for _ in range(runs)]
    return tuple(statistics.median(r[i] for r in results) for i in range(3))


def cases(out: str) -> list[tuple[str, list[str], bool]]:
    """(name, meshtool arguments with "{in}" for the input, whether the input is the quad torus)."""
    png = os.path.join(os.path.dirname(out), "out.png")
    return [
        ("info", ["info", "{in}"], False),
        ("convert", ["convert", "{in}", "-o", out], False),
        ("transform --scale 2", ["transform", "{in}", "--scale", "2", "-o", out], False),
        ("normals --crease 30", ["normals", "{in}", "--crease", "30", "-o", out], False),
        ("triangulate (quads)", ["triangulate", "{in}", "-o", out], True),
        ("uv-check", ["uv-check", "{in}"], False),
        ("lint", ["lint", "{in}"], False),
        ("diff (itself)", ["diff", "{in}", "{in}"], False),
        ("render 256x256", ["render", "{in}", "-o", png, "--size", "256,256"], False),
    ]


def run(report):
    runs_1m, runs_4m = _runs()
    inputs = {False: (torus_path(), torus_4m_path()),
              True: (torus_path(quads=True), torus_4m_path(quads=True))}
    for small, large in inputs.values():  # into the page cache before the first timed run
        for path in (small, large):
            with open(path, "rb") as fh:
                while fh.read(1 << 24):
                    pass
    report.line(f"wall and CPU: median of {runs_1m} runs (1M) / {runs_4m} (4M); peak RSS of the same runs; "
                f"target: each 4M/1M ratio <= the input size ratio x {NOISE} (noise allowance)")
    table = []
    with tempfile.TemporaryDirectory(prefix="meshtool-bench-growth-") as workdir:
        out = os.path.join(workdir, "out.obj")
        for name, args, quads in cases(out):
            small, large = inputs[quads]
            size_ratio = large.stat().st_size / small.stat().st_size
            limit = size_ratio * NOISE
            figures = []
            for path, runs, label in ((small, runs_1m, "1M"), (large, runs_4m, "4M")):
                wall, cpu, peak = median_measure([str(path) if a == "{in}" else a for a in args], runs)
                figures.append((wall, cpu, peak))
                report.row(f"{name} {label} (median of {runs})", wall,
                           f"CPU {cpu:.2f} s, peak {peak / 2 ** 20:.0f} MiB")
            (w1, c1, p1), (w4, c4, p4) = figures
            target = f"<= {limit:.2f} (size ratio {size_ratio:.2f} x {NOISE})"
            report.ratio(f"{name}: time 4M / 1M (wall)", w4, w1, target)
            report.ratio(f"{name}: peak RSS 4M / 1M", p4, p1, target)
            verdict = "ok" if max(w4 / w1, p4 / p1) <= limit else "OVER"
            if verdict == "OVER" and max(c4 / c1, p4 / p1) <= limit:
                verdict = "ok in CPU time (wall: a busy machine?)"
            table.append((name, w4 / w1, c4 / c1, p4 / p1, size_ratio, limit, verdict))
    report.line(f"{'command':<22} {'wall':>6} {'CPU':>6} {'peak':>6} {'size':>6} {'target':>7}")
    for name, wr, cr, pr, sr, limit, verdict in table:
        report.line(f"{name:<22} {wr:5.2f}x {cr:5.2f}x {pr:5.2f}x {sr:5.2f}x {limit:6.2f}x  {verdict}")
