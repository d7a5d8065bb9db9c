"""meshtool batch over many small meshes (~1k faces each), generated under bench/out/batch/.

Targets (issue 16), wall and CPU time (children's rusage) of subprocesses, ratios 3 times (median, range):
  * `batch --jobs 2 -- normals` >= 5x faster than a shell loop calling `meshtool normals` per file;
  * `batch --scheduler local --jobs 2` (dask LocalCluster, 2 workers) within 1.5x of the local pool;
  * scheduling overhead per item (batch --jobs 1 wall - worker start - time in commands) / items <= 5 ms;
  * peak memory of the batch process flat over a 10,000-item run (the report is streamed).
BATCH_ITEMS (default 1000) and BATCH_BIG (default 10000) set the sizes.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import time

from .common import meshtool_command, out_path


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
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(cmd, shell=shell, capture_output=True, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    return wall, cpu, after.ru_maxrss


def run(report):
    n = int(os.environ.get("BATCH_ITEMS", "1000"))
    big = int(os.environ.get("BATCH_BIG", "10000"))
    folder, files = _meshes(n)
    exe = " ".join(meshtool_command())
    out = out_path("batch_out")
    loop = f"for f in {folder}/m*.obj; do {exe} normals $f -o {out}/loop.obj || exit 1; done"
    batch = [*meshtool_command(), "batch", str(folder), "--jobs", "2", "--progress", "none", "-q",
             "--out", f"{out}/pool/{{relpath}}", "--", "normals"]
    ratios, dask_ratios = [], []
    out.mkdir(parents=True, exist_ok=True)
    for _ in range(3):
        loop_wall, loop_cpu, _ = _timed(["bash", "-c", loop])
        pool_wall, pool_cpu, _ = _timed(batch)
        dask_wall, dask_cpu, _ = _timed(batch[:3] + ["--scheduler", "local"] + batch[3:])
        report.row(f"shell loop: meshtool normals x {n}", loop_wall, f"CPU {loop_cpu:.2f} s")
        report.row(f"batch --jobs 2 -- normals, {n} items", pool_wall, f"CPU {pool_cpu:.2f} s")
        report.row(f"batch --scheduler local --jobs 2, {n} items", dask_wall, f"CPU {dask_cpu:.2f} s")
        ratios.append(loop_wall / pool_wall)
        dask_ratios.append(dask_wall / pool_wall)
    report.line(f"shell loop / batch --jobs 2: median {statistics.median(ratios):.2f}x "
                f"(range {min(ratios):.2f}-{max(ratios):.2f}; target >= 5)")
    report.line(f"dask local / local pool: median {statistics.median(dask_ratios):.2f}x "
                f"(range {min(dask_ratios):.2f}-{max(dask_ratios):.2f}; target <= 1.5)")
    _overhead(report, folder, n, out)
    _memory(report, files[0], big, out)


def _overhead(report, folder, n, out):
    rep = out / "overhead.jsonl"
    cmd = [*meshtool_command(), "batch", str(folder), "--jobs", "1", "--progress", "none", "-q",
           "--report", str(rep), "--", "info", "--json"]
    start_wall, _, _ = _timed([*meshtool_command(), "batch", str(folder / "m00000.obj"), "--jobs", "1",
                               "-q", "--", "info"])
    wall, cpu, _ = _timed(cmd)
    inside = sum(json.loads(line)["seconds"] for line in rep.read_text().splitlines())
    per_item = (wall - start_wall - inside) / n
    report.line(f"scheduling overhead per item (jobs 1, info): {per_item * 1000:.2f} ms "
                f"(wall {wall:.2f} s, one-item run {start_wall:.2f} s, commands {inside:.2f} s, "
                f"CPU {cpu:.2f} s; target <= 5 ms)")


def _memory(report, mesh, big, out):
    listing = out / "big_list.txt"
    names = out / "big"
    names.mkdir(exist_ok=True)
    paths = []
    for i in range(big):   # the same small mesh behind 10,000 names (hard links)
        p = names / f"b{i:05d}.obj"
        if not p.exists():
            os.link(mesh, p)
        paths.append(str(p))
    listing.write_text("\n".join(paths) + "\n")
    rss = {}
    for count in (big // 10, big):
        listing.write_text("\n".join(paths[:count]) + "\n")
        cmd = ["/usr/bin/time", "-f", "%M", *meshtool_command(), "batch", "--from-list", str(listing),
               "--jobs", "2", "-q", "--report", str(out / "big.jsonl"), "--", "info"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        rss[count] = int(proc.stderr.strip().splitlines()[-1])
    report.line(f"batch process peak RSS: {rss[big // 10] / 1024:.1f} MB at {big // 10} items, "
                f"{rss[big] / 1024:.1f} MB at {big} items (target: flat)")
