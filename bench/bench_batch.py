"""meshtool batch over many small meshes, generated deterministically under bench/out/ (cached).

Targets (issue 16), wall and CPU time (children's rusage: the batch process and its workers):
  * `batch --jobs 2 -- normals` over BATCH_ITEMS (1,000) meshes of 1,104 triangles >= 5x faster than
    a shell loop calling `meshtool normals` per file. The shell loop runs ONCE (~0.3 s a file); the
    batch runs 3 times and each of its times is divided into that one loop time (median, range).
  * `batch --scheduler local --jobs 2` (a dask LocalCluster of 2 workers) within 1.5x of the local
    pool: 3 runs of each, paired (median, range).
  * scheduling overhead per item <= 5 ms, defined as what batch adds per item to running the same
    command in one process:  (T_batch(N) - T_batch(1)) / (N - 1)  -  T_loop(N) / N
    where T_batch(k) is `batch --jobs 1 --report R.jsonl -- info --json` over k of the meshes (so
    N - 1 more items than the 1-item run, whose time is the start-up and shut-down of the batch
    process and its one worker) and T_loop(N) is one Python process calling meshtool.cli.main on
    the same N files one after another (stdout captured, as a worker does), timed around the loop
    only. Measured on wall time and on CPU time (batch process + worker vs the loop process),
    3 times, median and range. --jobs 1: the overhead is not hidden behind a second worker.
  * memory flat over a BATCH_BIG (10,000)-item run, against a run of a tenth of it: `batch --jobs 2
    --progress plain --report --junit -- info --json` over a tiny mesh (data/cube.obj) behind
    BATCH_BIG hard-linked names. The batch process runs inside a small harness that reports its
    peak RSS (VmHWM) and samples its workers' VmHWM every 0.1 s (their rusage maxrss would count the
    batch process's own memory: it is copied in at spawn).
The machine may be loaded by other work: wall-time ratios are then noisy, CPU times less so.
While iterating: BATCH_PARTS=speed (of speed,overhead,memory) runs only some parts, BATCH_LOOP=0
leaves out the shell loop (`make bench` runs everything).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time

from .common import meshtool_command, out_path

# one Python process running the command N times in-process (the baseline of the overhead)
LOOP = """
import glob, io, resource, sys, time
import meshtool.cli
from meshtool.batch.worker import run_main
files, cmd = sys.argv[2:2 + int(sys.argv[1])], sys.argv[2 + int(sys.argv[1]):]
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
t, c = time.perf_counter(), cpu()
for f in files:
    saved, sys.stdout = sys.stdout, io.TextIOWrapper(io.BytesIO(), encoding="utf-8", write_through=True)
    try:
        run_main(meshtool.cli.main, [*cmd, f])
    finally:
        sys.stdout.detach()
        sys.stdout = saved
print(time.perf_counter() - t, cpu() - c)
"""

# the batch process with its peak RSS and its workers' (sampled from /proc)
HARNESS = """
import json, os, sys, threading, time
from meshtool.cli import main
peak, done = {}, threading.Event()
def hwm(pid):
    try:
        with open(f"/proc/{pid}/status") as fh:
            return next(int(l.split()[1]) for l in fh if l.startswith("VmHWM"))
    except (OSError, StopIteration):
        return 0
def sample():
    while not done.wait(0.1):
        for task in os.listdir("/proc/self/task"):
            try:
                with open(f"/proc/self/task/{task}/children") as fh:
                    pids = fh.read().split()
            except OSError:
                continue
            for pid in pids:
                peak[pid] = max(peak.get(pid, 0), hwm(pid))
threading.Thread(target=sample, daemon=True).start()
t = time.perf_counter()
try:
    code = main.main(sys.argv[1:], prog_name="meshtool")
except SystemExit as exc:
    code = exc.code
done.set()
print(json.dumps({"exit": code, "seconds": time.perf_counter() - t, "parent_kb": hwm(os.getpid()),
                  "worker_kb": max(peak.values(), default=0), "workers": len(peak)}))
"""


def _meshes(n: int):
    import meshtool
    from meshtool.mesh import Mesh

    folder = out_path("batch")
    folder.mkdir(parents=True, exist_ok=True)
    existing = sorted(folder.glob("m*.obj"))
    if len(existing) >= n:
        return folder, existing[:n]
    pos, faces = _sphere()
    data = meshtool.format_obj(Mesh.from_triangles(pos, faces))
    for i in range(len(existing), n):
        (folder / f"m{i:05d}.obj").write_bytes(data)
    return folder, sorted(folder.glob("m*.obj"))[:n]


def _sphere():
    import numpy as np

    n_theta, n_phi = 23, 24   # 23 * 24 * 2 = 1104 triangles, minus the poles' slivers
    theta = np.linspace(0.1, np.pi - 0.1, n_theta + 1)
    phi = np.linspace(0, 2 * np.pi, n_phi, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    pos = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    idx = np.arange(len(pos)).reshape(n_theta + 1, n_phi)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = idx[1:], np.roll(idx[1:], -1, axis=1)
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return pos, faces


def _timed(cmd, shell=False):
    """(wall, CPU of the process and its children, stdout) of one run; raises unless it exits 0."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(cmd, shell=shell, capture_output=True, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    return wall, cpu, proc.stdout


def _spread(values, unit="x", scale=1.0):
    v = [x * scale for x in values]
    return f"median {statistics.median(v):.2f}{unit} (range {min(v):.2f}-{max(v):.2f})"


def _load() -> str:
    with open("/proc/loadavg") as fh:
        return "load average " + " ".join(fh.read().split()[:3])


def run(report):
    n = int(os.environ.get("BATCH_ITEMS", "1000"))
    big = int(os.environ.get("BATCH_BIG", "10000"))
    _, files = _meshes(n)
    parts = os.environ.get("BATCH_PARTS", "speed,overhead,memory").split(",")
    report.line(f"{n} meshes of 1,104 triangles; {_load()} at the start")
    if "speed" in parts:
        _speed(report, files, loop=os.environ.get("BATCH_LOOP", "1") != "0")
    if "overhead" in parts:
        _overhead(report, files)
    if "memory" in parts:
        _memory(report, big)
    report.line(f"{_load()} at the end")


def _speed(report, files, loop=True):
    n, out = len(files), out_path("batch_out")
    out.mkdir(parents=True, exist_ok=True)
    if loop:
        exe = " ".join(meshtool_command())
        script = f'for f in "$@"; do {exe} normals "$f" -o {out}/loop.obj || exit 1; done'
        loop_wall, loop_cpu, _ = _timed(["bash", "-c", script, "loop", *map(str, files)])
        report.row(f"shell loop: meshtool normals x {n} (once)", loop_wall, f"CPU {loop_cpu:.2f} s")
    listing = out / "list.txt"
    listing.write_text("".join(f"{f}\n" for f in files))
    head = [*meshtool_command(), "batch", "--from-list", str(listing), "--jobs", "2", "--progress", "none"]
    tail = ["-q", "--out", f"{out}/pool/{{relpath}}", "--", "normals"]
    batch, dask = head + tail, head + ["--scheduler", "local"] + tail
    pool_walls, dask_ratios, dask_cpu_ratios = [], [], []
    for _ in range(3):   # interleaved: pool, dask, pool, dask...
        pool_wall, pool_cpu, _ = _timed(batch)
        dask_wall, dask_cpu, _ = _timed(dask)
        report.row(f"batch --jobs 2 -- normals, {n} items", pool_wall, f"CPU {pool_cpu:.2f} s")
        report.row(f"batch --scheduler local --jobs 2, {n} items", dask_wall,
                   f"CPU {dask_cpu:.2f} s; {_load()}")
        pool_walls.append(pool_wall)
        dask_ratios.append(dask_wall / pool_wall)
        dask_cpu_ratios.append(dask_cpu / pool_cpu)
    if loop:
        ratios = [loop_wall / t for t in pool_walls]
        report.line(f"shell loop (1 run) / batch --jobs 2 (3 runs): {_spread(ratios)}; target >= 5")
    report.line(f"dask local / local pool (3 paired runs), wall: {_spread(dask_ratios)}; target <= 1.5")
    report.line(f"dask local / local pool (3 paired runs), CPU:  {_spread(dask_cpu_ratios)}")


def _overhead(report, files):
    n, out = len(files), out_path("batch_out")
    command = ["info", "--json"]

    def batch(k):
        rep = out / "overhead.jsonl"
        return _timed([*meshtool_command(), "batch", *map(str, files[:k]), "--jobs", "1", "--progress",
                       "none", "-q", "--report", str(rep), "--", *command])[:2]

    walls, cpus = [], []
    for _ in range(3):
        one_wall, one_cpu = batch(1)
        all_wall, all_cpu = batch(n)
        _, _, stdout = _timed([sys.executable, "-c", LOOP, str(n), *map(str, files), *command])
        loop_wall, loop_cpu = map(float, stdout.split())
        walls.append((all_wall - one_wall) / (n - 1) - loop_wall / n)
        cpus.append((all_cpu - one_cpu) / (n - 1) - loop_cpu / n)
        report.line(f"info --json x {n}: batch --jobs 1 {all_wall:.2f} s (CPU {all_cpu:.2f}), 1 item "
                    f"{one_wall:.2f} s (CPU {one_cpu:.2f}), in one process {loop_wall:.2f} s "
                    f"(CPU {loop_cpu:.2f})")
    report.line(f"scheduling overhead per item, wall: {_spread(walls, ' ms', 1000)}; target <= 5 ms")
    report.line(f"scheduling overhead per item, CPU:  {_spread(cpus, ' ms', 1000)}")


def _memory(report, big):
    folder = out_path("batch_big")
    folder.mkdir(parents=True, exist_ok=True)
    tiny = folder / "tiny.obj"
    if not tiny.exists():
        from pathlib import Path

        tiny.write_bytes((Path(__file__).resolve().parent.parent / "data" / "cube.obj").read_bytes())
    paths = []
    for i in range(big):   # the same tiny mesh behind `big` names (hard links)
        p = folder / f"b{i:05d}.obj"
        if not p.exists():
            os.link(tiny, p)
        paths.append(str(p))
    out = out_path("batch_out")
    for count in (big // 10, big):
        listing = out / f"big_list_{count}.txt"
        listing.write_text("\n".join(paths[:count]) + "\n")
        cmd = [sys.executable, "-c", HARNESS, "batch", "--from-list", str(listing), "--jobs", "2",
               "--progress", "plain", "--report", str(out / "big.jsonl"), "--junit", str(out / "big.xml"),
               "--", "info", "--json"]
        wall, cpu, stdout = _timed(cmd)
        got = json.loads(stdout.splitlines()[-1])
        report.row(f"batch --jobs 2 -- info --json, {count} items", wall,
                   f"CPU {cpu:.2f} s; peak RSS: batch process {got['parent_kb'] / 1024:.1f} MB, "
                   f"workers {got['worker_kb'] / 1024:.1f} MB (max of {got['workers']})")
