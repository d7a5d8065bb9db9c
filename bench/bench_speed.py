"""Pipeline-grade speed (issue 13): thread scaling of the reader and the writer, whole-process
ratios against pyvista, start-up and a small pipeline.

Inputs (generated once under bench/out/): a ~1M-triangle single-index torus (every corner
`a/a/a`, v/vt/vn) and the same torus as ~500k quads. Every figure is the median of 3 runs (range
in brackets). The machine is shared: wall time includes waiting for a core, so the scaling rows
also give the process CPU time (a 2-thread run on a busy 2-core machine cannot get 2 cores).
The critical path (per thread CPU time of the chunks, see _critical_path) is the wall time
the same run takes with a free core per thread: on a loaded machine it is the figure that shows
how the work divides.

How the reader and writer are built to scale to 8-16 cores (docs/obj.md, Threads, says more):
- reading: the file is read in one piece per thread (pread); the bytes are split into 8 chunks per
  thread (at least 1 MiB each) at line breaks; pass 1 counts each chunk, prefix sums place every
  chunk in arrays allocated once, pass 2 parses each chunk into its slice, threads taking the
  next free chunk. No join, no per-thread buffers (memory per thread: its stack). Serial: the
  split, the prefix sums, the o/g/usemtl names: measured ~5 ms of ~285 ms one-thread CPU (1-2%,
  the `read: serial` line), so Amdahl allows ~7x on 8 threads and ~13x on 16; page faults of the
  output arrays (~15% of a read) and memory bandwidth are what is shared.
- writing: blocks of 32768 rows (element blocks at most 3 x 32768 corners) in a pipeline: each
  thread formats the next block into its own buffer and writes the blocks that are ready in file
  order, at most 2 blocks per thread in flight (~4 MB per thread). Serial: the Python planning of
  the o/g/usemtl/s lines (~10 ms) and Mesh.validate (~20 ms, overlapping the first blocks on the
  caller's thread, counted as serial in the projection): ~10% (the `format: serial` line), so ~5x
  on 8 threads and ~6.5x on 16; a chunked validate is what would lift that.

Targets: read and format >= 1.6x the one-thread figure on 2 threads; `convert` <= 0.4x pyvista
read + save; `normals --crease 30` <= 0.4x pyvista read + compute_normals(feature_angle=30) +
save; `triangulate` of 1M quads <= 0.6x pyvista; `uv-check` <= 2x `convert`; peak memory of
`convert` <= 3x the input; the pipeline triangulate | normals | uv-check <= 3.5x
`python -c 'import numpy, click'`.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .common import meshtool_command, out_path, write_obj_fast

ROOT = Path(__file__).resolve().parent.parent
RUNS = 3


def torus_arrays(n_u: int, n_v: int, big: float = 1.0, small: float = 0.35):
    """A torus grid as exporters write a single-index mesh: (n_u + 1) x (n_v + 1) vertices, the
    seam row and column duplicated (same position and normal, texcoord u = 1 / v = 1 instead of 0),
    so the UV layout is the unit square without wrap-around faces; positions, texcoords, normals
    (one per vertex) and quads."""
    u = np.linspace(0, 2 * np.pi, n_u + 1)
    v = np.linspace(0, 2 * np.pi, n_v + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    nrm = np.stack([np.cos(vv) * np.cos(uu), np.cos(vv) * np.sin(uu), np.sin(vv)], -1).reshape(-1, 3)
    ring = np.stack([np.cos(uu), np.sin(uu), np.zeros_like(uu)], -1).reshape(-1, 3)
    pos = big * ring + small * nrm
    tex = np.stack([uu / (2 * np.pi), vv / (2 * np.pi)], -1).reshape(-1, 2)
    cols = n_v + 1
    i = np.arange(n_u)[:, None]
    j = np.arange(n_v)[None, :]
    quads = np.stack([i * cols + j, (i + 1) * cols + j, (i + 1) * cols + j + 1, i * cols + j + 1],
                     -1).reshape(-1, 4)
    return pos, tex, nrm, quads


def torus_path(quads: bool = False) -> Path:
    path = out_path("torus_quads_seam.obj" if quads else "torus_seam.obj")
    if not path.exists():
        pos, tex, nrm, q = torus_arrays(708, 708)
        faces = q if quads else np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
        tmp = path.with_suffix(".tmp")
        write_obj_fast(tmp, pos, tex, nrm, faces, faces, faces)
        os.replace(tmp, path)
    return path


def _median(fn, runs=RUNS):
    """(median wall, median CPU, (min wall, max wall)) of fn() over runs."""
    walls, cpus = [], []
    for _ in range(runs):
        c, t = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), (min(walls), max(walls))


def _command(cmd, runs=RUNS, ok=(0,)):
    """(median wall seconds, (min, max)) of a subprocess (exit codes in `ok`)."""
    walls = []
    for _ in range(runs):
        t = time.perf_counter()
        proc = subprocess.run([str(c) for c in cmd], capture_output=True)
        walls.append(time.perf_counter() - t)
        if proc.returncode not in ok:
            raise RuntimeError(f"{cmd} failed ({proc.returncode}): {proc.stderr.decode()[-400:]}")
    return statistics.median(walls), (min(walls), max(walls))


def _threads_all() -> list[int]:
    from meshtool.obj.reader import thread_count

    return sorted({1, 2, thread_count()})


def _critical_path(fn):
    """(process CPU seconds, critical path seconds, serial CPU seconds) of one fn() run: the
    critical path is the busiest thread of each concurrent run (its CPU time: the reader's
    chunks; the writer's pipeline, whose caller thread's time includes the mesh.validate() it
    runs while the others format), summed, plus the CPU spent outside those runs (serial): the
    wall time with a free core per thread (what a busy machine does not show)."""
    from meshtool.core.native import load

    native = load("meshtool.obj._native")
    native.profile = []
    try:
        c = time.process_time()
        fn()
        cpu = time.process_time() - c
        runs: dict[int, dict[int, float]] = {}
        for run, _name, _j, seconds, thread in native.profile:
            per_thread = runs.setdefault(run, {})
            per_thread[thread] = per_thread.get(thread, 0.0) + seconds
    finally:
        native.profile = None
    inside = sum(sum(v.values()) for v in runs.values())
    serial = max(0.0, cpu - inside)
    return cpu, sum(max(v.values()) for v in runs.values()) + serial, serial


def _amdahl(serial: float, total: float, threads: int) -> float:
    return total / (serial + (total - serial) / threads)


def _scaling(report):
    import meshtool
    from meshtool.obj import format_obj, parse_obj

    data = torus_path().read_bytes()
    mesh = meshtool.parse_obj(data)
    mb = len(data) / 1e6
    base = {}
    # the writer's validate() overlaps the first blocks but is one thread's: on many threads it
    # bounds the format like serial work, so the projection counts it as serial
    validate = _median(mesh.validate)[1]
    for what in ("read", "format"):
        for threads in _threads_all():
            if what == "read":
                def fn(th=threads):
                    return parse_obj(data, threads=th)
            else:
                def fn(th=threads):
                    return format_obj(mesh, write=len, threads=th)
            wall, cpu, span = _median(fn)
            paths = [_critical_path(fn) for _ in range(RUNS)]
            crit = statistics.median(p[1] for p in paths)
            report.row(f"{what} torus, {threads} thread(s) (median of {RUNS})", wall,
                       f"{mb / wall:6.0f} MB/s wall [{span[0]:.3f}-{span[1]:.3f} s], "
                       f"{mb / cpu:6.0f} MB/s CPU, {mb / crit:6.0f} MB/s critical path")
            base.setdefault(what, (wall, crit, cpu))
            if threads > 1:
                report.ratio(f"{what} speed-up on {threads} threads (wall)", base[what][0], wall,
                             ">= 1.6 on 2")
                report.ratio(f"{what} speed-up on {threads} threads (critical path)", base[what][1],
                             crit, ">= 1.6 on 2")
            if threads == 2:
                serial = statistics.median(p[2] for p in paths) + (validate if what == "format" else 0)
                total = base[what][2]
                report.line(f"{what}: serial {serial * 1e3:.0f} ms of {total * 1e3:.0f} ms one-thread CPU "
                            f"({100 * serial / total:.1f}%): at most {_amdahl(serial, total, 8):.1f}x on 8 "
                            f"threads, {_amdahl(serial, total, 16):.1f}x on 16")


def _pyvista(script: str, *paths) -> list[str]:
    return [sys.executable, "-c", "import sys, pyvista\n" + script, *map(str, paths)]


def _ratios(report):
    mt = meshtool_command()
    tri, quads = torus_path(), torus_path(quads=True)
    out = out_path("speed_out.obj")
    rows = {}
    cases = [
        ("convert", [*mt, "convert", tri, "-o", out],
         _pyvista("pyvista.read(sys.argv[1]).save(sys.argv[2])", tri, out), 0.4),
        ("normals --crease 30", [*mt, "normals", "--crease", "30", tri, "-o", out],
         _pyvista("m = pyvista.read(sys.argv[1])\n"
                  "m.compute_normals(feature_angle=30).save(sys.argv[2])", tri, out), 0.4),
        ("triangulate quads", [*mt, "triangulate", quads, "-o", out],
         _pyvista("pyvista.read(sys.argv[1]).triangulate().save(sys.argv[2])", quads, out), 0.6),
    ]
    for name, ours, theirs, target in cases:
        t_ours, span_ours = _command(ours)
        t_theirs, span_theirs = _command(theirs)
        rows[name] = t_ours
        report.row(f"meshtool {name} (whole process)", t_ours, f"[{span_ours[0]:.2f}-{span_ours[1]:.2f}]")
        report.row(f"pyvista  {name}", t_theirs, f"[{span_theirs[0]:.2f}-{span_theirs[1]:.2f}]")
        report.ratio(f"meshtool / pyvista {name}", t_ours, t_theirs, f"<= {target}")
    t_uv, span = _command([*mt, "uv-check", tri], ok=(0, 1))
    report.row("meshtool uv-check torus", t_uv, f"[{span[0]:.2f}-{span[1]:.2f}]")
    report.ratio("uv-check / convert", t_uv, rows["convert"], "<= 2")
    _peak(report, [*mt, "convert", tri, "-o", out], tri.stat().st_size)
    out.unlink(missing_ok=True)


def _peak(report, cmd, size):
    code = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, "
            "capture_output=True); print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    kb = int(subprocess.run([sys.executable, "-c", code, *map(str, cmd)], check=True,
                            capture_output=True, text=True).stdout)
    report.line(f"convert peak RSS {kb / 1e3:.0f} MB for a {size / 1e6:.0f} MB input = "
                f"{kb * 1e3 / size:.2f}x (target <= 3x)")


def _startup(report):
    mt = meshtool_command()
    small = ROOT / "data" / "cube.obj"
    suzanne = ROOT / "data" / "suzanne.obj"
    if not suzanne.exists():
        suzanne = ROOT / "data" / "sphere.obj"
    t_info, span = _command([*mt, "info", small], runs=7)
    t_base, span_b = _command([sys.executable, "-c", "import numpy, click"], runs=7)
    report.row("meshtool info data/cube.obj (median of 7)", t_info, f"[{span[0]:.3f}-{span[1]:.3f}]")
    report.row("python -c 'import numpy, click' (median of 7)", t_base,
               f"[{span_b[0]:.3f}-{span_b[1]:.3f}]")
    report.ratio("info / import baseline", t_info, t_base)
    line = " ".join(map(str, mt))
    pipe = f"{line} triangulate {suzanne} | {line} normals | {line} uv-check"
    walls = []
    for _ in range(5):
        t = time.perf_counter()
        subprocess.run(["bash", "-c", pipe], capture_output=True)
        walls.append(time.perf_counter() - t)
    t_pipe = statistics.median(walls)
    report.row(f"triangulate {suzanne.name} | normals | uv-check (median of 5)", t_pipe,
               f"[{min(walls):.3f}-{max(walls):.3f}]")
    report.ratio("pipeline / import baseline", t_pipe, t_base, "<= 3.5")


def run(report):
    _scaling(report)
    _ratios(report)
    _startup(report)
