"""Shared benchmark helpers: deterministic inputs, timing, and the report table.

    big_obj_path()       ~1M-triangle OBJ (v/vt/vn corners, ~100 MB, '%.6f' numbers as exporters
                         write them), generated once into bench/out/big.obj
    big_mesh()           that file read by meshtool (cached per process)
    best_of(fn, n)       (best seconds, last result) over n runs
    write_obj_fast(path, pos, tex, nrm, faces_p, faces_t, faces_n)
                         an OBJ by numpy's text formatting (independent of meshtool's writer)
    Report               one table per benchmark: report.row(what, seconds, **extra); ratio() lines
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from functools import cache
from pathlib import Path

import numpy as np

OUT = Path(__file__).parent / "out"


def out_path(name: str) -> Path:
    OUT.mkdir(exist_ok=True)
    return OUT / name


def print_machine():
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}")


def best_of(fn, n: int = 3):
    best, result = float("inf"), None
    for _ in range(n):
        t = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t)
    return best, result


def best_of_pair(ours, theirs, n: int = 5):
    """((best time, result) of ours, of theirs), the two run alternately n times each: on this
    machine memory freed a moment ago is cheap to touch again and memory idle for a second is not
    (the VM gives it back to the host), so whichever of two back-to-back best_of blocks ran first
    would pay for the fresh memory of both."""
    best = [float("inf"), float("inf")]
    results = [None, None]
    for _ in range(n):
        for k, fn in enumerate((ours, theirs)):
            t = time.perf_counter()
            results[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t)
    return (best[0], results[0]), (best[1], results[1])


def grid_sphere_arrays(n_theta: int, n_phi: int):
    """A UV sphere as a (lat-long) grid: positions (V,3), texcoords (T,2), normals (V,3), quads (F,4)
    as position indices and texcoord indices (the seam column duplicated in UV space)."""
    theta = np.linspace(0.0, np.pi, n_theta + 1)
    phi = np.linspace(0.0, 2 * np.pi, n_phi + 1)
    st, ct = np.sin(theta), np.cos(theta)
    # positions: poles collapse is avoided by keeping the grid (rings of identical points at poles
    # would be degenerate), so use a slightly bumpy closed-in-phi grid without poles
    tt, pp = np.meshgrid(theta[1:-1], phi[:-1], indexing="ij")
    r = 1.0 + 0.05 * np.sin(5 * tt) * np.cos(3 * pp)
    pos = np.stack([r * np.sin(tt) * np.cos(pp), r * np.sin(tt) * np.sin(pp), r * np.cos(tt)], -1)
    pos = pos.reshape(-1, 3)
    uu, vv = np.meshgrid(phi / (2 * np.pi), 1 - theta[1:-1] / np.pi, indexing="xy")
    tex = np.stack([uu, vv], -1).reshape(-1, 2)
    del st, ct
    rows, cols = n_theta - 1, n_phi
    i = np.arange(rows - 1)[:, None]
    j = np.arange(cols)[None, :]
    jn = (j + 1) % cols
    quads = np.stack([i * cols + j, (i + 1) * cols + j, (i + 1) * cols + jn, i * cols + jn], -1)
    quads = quads.reshape(-1, 4)
    tcols = cols + 1
    tquads = np.stack([i * tcols + j, (i + 1) * tcols + j, (i + 1) * tcols + j + 1, i * tcols + j + 1],
                      -1).reshape(-1, 4)
    normals = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    return pos, tex, normals, quads, tquads


def write_obj_fast(path: Path, pos, tex, nrm, faces_p, faces_t, faces_n):
    """Write an OBJ with numpy's text formatting (independent of meshtool's writer)."""
    k = faces_p.shape[1]
    with open(path, "w") as fh:
        np.savetxt(fh, pos, fmt="v %.6f %.6f %.6f")
        np.savetxt(fh, tex, fmt="vt %.6f %.6f")
        np.savetxt(fh, nrm, fmt="vn %.6f %.6f %.6f")
        corners = np.stack([faces_p + 1, faces_t + 1, faces_n + 1], -1).reshape(len(faces_p), -1)
        np.savetxt(fh, corners, fmt="f " + " ".join(["%d/%d/%d"] * k))


def big_obj_path() -> Path:
    """~1M triangles, v/vt/vn on every corner: a bumpy sphere band (open at the poles), UV seam."""
    path = out_path("big.obj")
    if not path.exists():
        pos, tex, nrm, quads, tquads = grid_sphere_arrays(708, 708)
        tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        ttri = np.concatenate([tquads[:, [0, 1, 2]], tquads[:, [0, 2, 3]]])
        write_obj_fast(path.with_suffix(".tmp"), pos, tex, nrm, tri, ttri, tri)
        os.replace(path.with_suffix(".tmp"), path)
    return path


def big_quad_obj_path() -> Path:
    """~500k quads with v/vt/vn (a polygon mesh for the I/O benchmark)."""
    path = out_path("big_quads.obj")
    if not path.exists():
        pos, tex, nrm, quads, tquads = grid_sphere_arrays(708, 708)
        write_obj_fast(path.with_suffix(".tmp"), pos, tex, nrm, quads, tquads, quads)
        os.replace(path.with_suffix(".tmp"), path)
    return path


@cache
def big_mesh():
    import meshtool

    return meshtool.read_obj(big_obj_path())


class Report:
    def __init__(self, name: str):
        self.name = name
        self.rows: list[tuple[str, float, str]] = []
        print(f"\n== {name} ==")

    def row(self, what: str, seconds: float, note: str = "") -> float:
        self.rows.append((what, seconds, note))
        print(f"  {what:<58} {seconds:9.3f} s  {note}", flush=True)
        return seconds

    def ratio(self, what: str, ours: float, theirs: float, target: str = "") -> float:
        r = ours / theirs if theirs > 0 else float("inf")
        extra = f"  (target: {target})" if target else ""
        print(f"  ratio {what:<52} {r:9.2f} x{extra}", flush=True)
        return r

    def line(self, text: str):
        print(f"  {text}", flush=True)

    def close(self):
        pass


def meshtool_command() -> list[str]:
    """The installed `meshtool` console script (or `python -m meshtool`)."""
    import sys

    exe = Path(sys.executable).with_name("meshtool")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]


def timed_command(cmd, ok_codes=(0, 1)) -> tuple[float, bytes]:
    """(wall seconds, stdout) of one subprocess run; raises if it exits with another code."""
    import subprocess

    t = time.perf_counter()
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, check=False)
    seconds = time.perf_counter() - t
    if proc.returncode not in ok_codes:
        command = " ".join(map(str, cmd))
        raise RuntimeError(f"{command} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    return seconds, proc.stdout


MESHTOOL = str(Path(sys.executable).with_name("meshtool"))

# The child's peak resident set as the kernel keeps it (ru_maxrss) carries over an exec, and a
# process started by vfork/fork starts from its parent's: measured directly, `meshtool` would report
# at least this (large) benchmark process. So a small Python launcher forks and execs `meshtool` and
# reports, for that grandchild alone (it starts from the launcher's few MiB): wall seconds, CPU
# seconds (user + system, os.wait4), peak resident bytes and the exit status.
_LAUNCH = """import os, sys, time
t = time.perf_counter()
pid = os.fork()
if pid == 0:
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.execv(sys.argv[1], sys.argv[1:])
_, status, usage = os.wait4(pid, 0)
print(time.perf_counter() - t, usage.ru_utime + usage.ru_stime, usage.ru_maxrss * 1024,
      os.waitstatus_to_exitcode(status))
"""


def launch_measured(args: list[str]) -> tuple[float, float, int, int]:
    """(wall s, CPU s, peak resident bytes, exit status) of one `meshtool ARGS` run, stdout
    discarded; exit statuses other than 0 and 1 raise."""
    proc = subprocess.run([sys.executable, "-c", _LAUNCH, MESHTOOL, *args], capture_output=True, text=True)
    wall, cpu, peak, code = proc.stdout.split()
    if int(code) not in (0, 1):
        raise RuntimeError(f"meshtool {' '.join(args)} exited {code}: {proc.stderr[-2000:]}")
    return float(wall), float(cpu), int(peak), int(code)
