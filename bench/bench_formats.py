"""GLB, binary PLY and binary STL write/read of the ~1M-triangle mesh: meshtool against trimesh's
export/load and pyvista's (VTK's) save/read of the same mesh, in one run.

Targets (issue 17): GLB write and read >= 5x faster than trimesh; binary PLY and STL read and write
>= 3x faster than trimesh and >= 1x pyvista/VTK. Every ratio line says "theirs / meshtool" (so > 1:
meshtool faster) and its target as ">= N x (meshtool faster)". The write from the OBJ mesh has no
target: trimesh single-indexes the mesh in its OBJ load (not timed here), meshtool in the write,
so that row only shows what the conversion adds. The machine is shared, so each operation runs once
per round for ROUNDS rounds and every row gives the median wall and CPU seconds (process CPU time:
all of these run on one thread, so load on other cores does not inflate it); the ratios (theirs /
ours, > 1 = meshtool faster) are by CPU time, median and range over the rounds.

meshtool writes through meshtool.write (as `meshtool convert -o x.glb` does: loss check,
layout, format, atomic write) and reads through meshtool.read. Two sources for its writes:
the mesh as read from the OBJ (multi-indexed: the write includes ops.index's single-index
conversion, which trimesh did when it loaded the OBJ) and the same mesh single-indexed (read back
from the GLB: as trimesh and VTK hold it, so the write only formats). trimesh and pyvista get that
single-indexed mesh (positions, triangles, normals, texcoords), as a fresh object for every timed
call (building it is not timed).

Each write row writes over the file its library wrote in the previous round (as a user overwriting
an output does). The rows marked "[extra: previous file removed first, untimed]" are the same
writes with every library's previous file removed before the timer starts: what the format
costs without the file system's removal of the old file (no target: the issue's rows are the
others).
"""

from __future__ import annotations

import os
import statistics
import time
import warnings

import numpy as np

from .common import big_mesh, out_path

ROUNDS = 3


def _timed(fn):
    c, t = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t, time.process_time() - c


def _libraries(single):
    import pyvista as pv
    import trimesh

    tri = single.triangles()
    tm = trimesh.Trimesh(single.positions, tri, vertex_normals=single.normals,
                         visual=trimesh.visual.TextureVisuals(uv=single.texcoords), process=False)
    pd = pv.PolyData(single.positions, np.column_stack([np.full(len(tri), 3), tri]).ravel())
    pd.point_data["Normals"] = single.normals.astype(np.float32)
    pd.active_texture_coordinates = single.texcoords.astype(np.float32)  # VTK's PLY writer: float only
    return trimesh, pv, tm, pd


def _operations(obj_mesh, single):
    """{name: (meshtool, trimesh, pyvista or None)}: each a function of a fresh library object
    (trimesh caches face normals and more on its mesh: a second export of one object would time
    the cache, not the export a command does once)."""
    from meshtool import read as read_mesh
    from meshtool import write as write_mesh

    ops = {}
    for ext in ("glb", "ply", "stl"):
        ours, theirs = str(out_path(f"formats.{ext}")), str(out_path(f"formats_trimesh.{ext}"))
        vtk = str(out_path(f"formats_vtk.{ext}"))
        if ext == "glb":
            ops["glb write, from the OBJ mesh (meshtool incl. single-indexing)"] = (
                lambda libs, o=ours: write_mesh(obj_mesh, o), lambda libs, t=theirs: libs[2].export(t), None)
        ops[f"{ext} write"] = (lambda libs, o=ours: write_mesh(single, o),
                               lambda libs, t=theirs: libs[2].export(t),
                               None if ext == "glb" else (lambda libs, v=vtk: libs[3].save(v, binary=True)))
        # extra rows (not the issue's): the same writes with each library's previous file removed
        # first, untimed, so that neither pays the file system's removal of the old file (the
        # rows above write over the previous round's file: meshtool replaces it, trimesh and VTK
        # truncate it, and that removal is ~3 ms of CPU and ~10 ms of waiting on ext4 for either)
        ops[f"{ext} write{REMOVED}"] = tuple(None if fn is None else _removed_first(fn, path) for fn, path in
                                             zip(ops[f"{ext} write"], (ours, theirs, vtk), strict=True))
        ops[f"{ext} read"] = (lambda libs, o=ours: read_mesh(o),
                              lambda libs, t=theirs: libs[0].load(t, process=False, force="mesh"),
                              None if ext == "glb" else (lambda libs, v=vtk: libs[1].read(v)))
    return ops


REMOVED = " [extra: previous file removed first, untimed]"


def _removed_first(fn, path: str):
    """fn, with `path` removed before it runs (untimed: run() calls fn.before outside _timed)."""

    def write(libs):
        return fn(libs)

    write.before = lambda: os.path.exists(path) and os.unlink(path)
    return write


def run(report):
    from meshtool import read as read_mesh
    from meshtool import write as write_mesh

    obj_mesh = big_mesh()
    glb = str(out_path("formats.glb"))
    write_mesh(obj_mesh, glb)
    single = read_mesh(glb)
    report.line(f"mesh: {single.n_faces} triangles, {len(single.positions)} single-indexed vertices "
                f"(OBJ: {len(obj_mesh.positions)} positions, {len(obj_mesh.texcoords)} texcoords, "
                f"{len(obj_mesh.normals)} normals)")
    ops = _operations(obj_mesh, single)
    times = {name: [[], [], []] for name in ops}     # per library: [(wall, cpu), ...]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")           # STL: the loss listing
        for _ in range(ROUNDS):
            for name, fns in ops.items():
                for k, fn in enumerate(fns):
                    if fn is not None:
                        libs = _libraries(single)      # fresh objects, not timed
                        getattr(fn, "before", lambda: None)()   # not timed either
                        times[name][k].append(_timed(lambda fn=fn, libs=libs: fn(libs)))
    for name, (ours, tm, vtk) in times.items():
        for who, runs in (("meshtool", ours), ("trimesh", tm), ("pyvista/VTK", vtk)):
            if runs:
                wall = statistics.median(w for w, _ in runs)
                cpu = statistics.median(c for _, c in runs)
                report.row(f"{name}: {who}", wall, f"CPU {cpu:.3f} s (median of {len(runs)})")
        vtk_target = _target(name) if REMOVED in name else ">= 1 x (meshtool faster)"
        for who, runs, target in (("trimesh", tm, _target(name)), ("pyvista/VTK", vtk, vtk_target)):
            if not runs:
                continue
            ratios = sorted(c / max(o[1], 1e-9) for (_, c), o in zip(runs, ours, strict=True))
            walls = sorted(w / max(o[0], 1e-9) for (w, _), o in zip(runs, ours, strict=True))
            report.ratio(f"{name}: {who} CPU / meshtool CPU", statistics.median(ratios), 1.0, target)
            report.line(f"    range {ratios[0]:.2f} .. {ratios[-1]:.2f} (CPU); wall ratio median "
                        f"{statistics.median(walls):.2f}, range {walls[0]:.2f} .. {walls[-1]:.2f}")


def _target(name: str) -> str:
    """The issue's target for a row against trimesh (ratio theirs / meshtool)."""
    if "from the OBJ" in name:
        return "none: trimesh single-indexes in its OBJ load, not timed"
    if REMOVED in name:
        return "none: an extra row, the issue's is the one above"
    return ">= 5 x (meshtool faster)" if name.startswith("glb") else ">= 3 x (meshtool faster)"
