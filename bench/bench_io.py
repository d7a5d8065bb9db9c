"""OBJ read/write throughput: meshtool against trimesh, libigl and pyvista (VTK), in one run.

Inputs (generated once under bench/out/): the ~100 MB ~1M-triangle v/vt/vn file (big_obj_path), the
~500k-quad polygon file (big_quad_obj_path), and a file of the same triangles whose numbers have
17 significant digits (the reader's strtod path, and the writer's full-precision path).
Read MB/s = input bytes / seconds; write MB/s = bytes that library wrote / seconds (each library
writes what it read). The machine is shared, so every row gives wall time (best of n) and the
process CPU time of that run; the ratios use CPU time, which load on other cores does not inflate
(all of these readers and writers run on one thread). Targets (issue 2): read >= 300 MB/s,
write >= 200 MB/s. Also: meshtool's peak memory during a read (tracemalloc, input bytes
excluded) relative to the arrays it returns.
"""

from __future__ import annotations

import os
import time
import tracemalloc

import numpy as np

from .common import big_obj_path, big_quad_obj_path, out_path

READ_TARGET = 300.0
WRITE_TARGET = 200.0


def _mb(n_bytes: int) -> float:
    return n_bytes / 1e6


def best_of(fn, n: int = 3):
    """(best wall seconds, CPU seconds of that run, result) over n runs."""
    best, best_cpu, result = float("inf"), float("inf"), None
    for _ in range(n):
        c, t = time.process_time(), time.perf_counter()
        result = fn()
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        if wall < best:
            best, best_cpu = wall, cpu
    return best, best_cpu, result


def _row(report, what, timing, n_bytes, note=""):
    wall, cpu = timing
    report.row(what, wall, f"{_mb(n_bytes) / wall:7.1f} MB/s wall, {_mb(n_bytes) / cpu:7.1f} MB/s CPU"
               + (f"  {note}" if note else ""))
    return _mb(n_bytes) / cpu


def _seventeen_digit_path():
    """The big triangle mesh's arrays written with '%.17g' (every float needs ~17 digits)."""
    import meshtool

    path = out_path("big17.obj")
    if not path.exists():
        mesh = meshtool.read_obj(big_obj_path())
        rng = np.random.default_rng(17)
        # perturb so that the values really need 17 digits (the file's own have 6 decimals)
        mesh.positions = mesh.positions * (1 + rng.uniform(-1e-9, 1e-9, mesh.positions.shape))
        mesh.texcoords = mesh.texcoords * (1 + rng.uniform(-1e-9, 1e-9, mesh.texcoords.shape))
        mesh.normals = mesh.normals * (1 + rng.uniform(-1e-9, 1e-9, mesh.normals.shape))
        tmp = path.with_suffix(".tmp")
        with open(tmp, "w") as fh:
            np.savetxt(fh, mesh.positions, fmt="v %.17g %.17g %.17g")
            np.savetxt(fh, mesh.texcoords, fmt="vt %.17g %.17g")
            np.savetxt(fh, mesh.normals, fmt="vn %.17g %.17g %.17g")
            corners = np.stack([mesh.corner_position + 1, mesh.corner_texcoord + 1,
                                mesh.corner_normal + 1], -1).reshape(mesh.n_faces, -1)
            np.savetxt(fh, corners, fmt="f " + " ".join(["%d/%d/%d"] * 3))
        os.replace(tmp, path)
    return path


def _arrays_nbytes(mesh) -> int:
    total = 0
    for value in vars(mesh).values():
        if isinstance(value, np.ndarray):
            total += value.nbytes
    return total


def _meshtool(report, path, label, runs=3):
    import meshtool

    data = path.read_bytes()
    size = len(data)
    *t_read, mesh = best_of(lambda: meshtool.parse_obj(data, str(path)), runs)
    *t_file, _ = best_of(lambda: meshtool.read_obj(path), 1)
    out = out_path(f"meshtool_{path.name}")
    *t_format, text = best_of(lambda: meshtool.format_obj(mesh), runs)
    *t_write, _ = best_of(lambda: meshtool.write_obj(mesh, out), 1)
    lossless = meshtool.parse_obj(text).differences(mesh) == []
    read_mbs = _row(report, f"meshtool read  {label} (parse_obj, bytes in memory)", t_read, size)
    _row(report, f"meshtool read  {label} (read_obj, from the file)", t_file, size)
    write_mbs = _row(report, f"meshtool write {label} (format_obj)", t_format, len(text),
                     f"({_mb(len(text)):.0f} MB, read back equal: {lossless})")
    _row(report, f"meshtool write {label} (write_obj, atomic to a file)", t_write, len(text))
    out.unlink(missing_ok=True)
    return mesh, read_mbs, write_mbs, size


def _peak_memory(report, path):
    import meshtool

    data = path.read_bytes()
    tracemalloc.start()
    mesh = meshtool.parse_obj(data)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    arrays = _arrays_nbytes(mesh)
    report.line(f"meshtool read peak memory: {peak / 1e6:.0f} MB for {arrays / 1e6:.0f} MB of arrays "
                f"returned = {peak / arrays:.2f}x (target <= ~3x; input bytes {len(data) / 1e6:.0f} MB "
                "not counted)")


def _trimesh(path, size):
    import trimesh

    *t_read, tm = best_of(lambda: trimesh.load(path, process=False, force="mesh"), 1)
    out = out_path("trimesh_out.obj")
    *t_write, _ = best_of(lambda: tm.export(out), 1)
    written = out.stat().st_size
    out.unlink()
    note = f"{len(tm.vertices)} vertices (meshtool: positions are not split at seams)"
    return t_read, t_write, written, note


def _igl(path, size):
    import igl

    try:
        *t_read, arrays = best_of(lambda: igl.readOBJ(str(path)), 1)
    except Exception as exc:  # libigl raises for what it cannot hold in (F, k) arrays
        return None, None, 0, f"readOBJ failed: {type(exc).__name__}: {exc}"
    V, TC, N, F, FTC, FN = arrays[:6]
    note = f"F {np.asarray(F).shape}"
    if np.asarray(F).size == 0:
        return t_read, None, 0, "readOBJ returned no faces"
    out = out_path("igl_out.obj")
    *t_write, _ = best_of(lambda: igl.writeOBJ(str(out), V, F, N, FN, TC, FTC), 1)
    written = out.stat().st_size
    out.unlink()
    return t_read, t_write, written, note


def _pyvista(path, size):
    import pyvista

    *t_read, poly = best_of(lambda: pyvista.read(str(path)), 1)
    out = out_path("pyvista_out.obj")
    try:
        *t_write, _ = best_of(lambda: poly.save(str(out)), 1)
    except Exception as exc:
        return t_read, None, 0, f"save failed: {type(exc).__name__}: {exc}"
    written = out.stat().st_size
    out.unlink()
    return t_read, t_write, written, f"{poly.n_points} points (VTK duplicates points at seams)"


def run(report):
    inputs = [("triangles", big_obj_path()), ("quads", big_quad_obj_path())]
    results = {}
    for label, path in inputs:
        _, read_mbs, write_mbs, size = _meshtool(report, path, label)
        results[label] = (read_mbs, write_mbs)
        report.ratio(f"meshtool read {label} CPU MB/s vs target 300", read_mbs, READ_TARGET, ">= 1")
        report.ratio(f"meshtool write {label} CPU MB/s vs target 200", write_mbs, WRITE_TARGET, ">= 1")
        for name, fn in (("trimesh", _trimesh), ("libigl", _igl), ("pyvista", _pyvista)):
            try:
                t_read, t_write, written, note = fn(path, size)
            except Exception as exc:
                report.line(f"{name} on {label}: failed: {type(exc).__name__}: {exc}")
                continue
            if t_read is not None:
                their_read = _row(report, f"{name:<8} read  {label}", t_read, size, note)
                report.ratio(f"meshtool / {name} read {label} (CPU MB/s)", read_mbs, their_read)
            else:
                report.line(f"{name:<8} read  {label}: {note}")
            if t_write is not None:
                their_write = _row(report, f"{name:<8} write {label}", t_write, written)
                report.ratio(f"meshtool / {name} write {label} (CPU MB/s)", write_mbs, their_write)
    _peak_memory(report, big_obj_path())

    path17 = _seventeen_digit_path()
    _, read17, write17, _ = _meshtool(report, path17, "17 digits", runs=2)
    report.ratio("meshtool read 17-digit file CPU MB/s vs target 300", read17, READ_TARGET,
                 "the strtod fallback path")
    report.ratio("meshtool write 17-digit values CPU MB/s vs target 200", write17, WRITE_TARGET)
