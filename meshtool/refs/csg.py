"""Crosscheck of `meshtool csg` against manifold3d, trimesh and libigl.

    crosscheck_csg(op, meshes, result, fix_orientation=False, sources=None) -> list[dict]
      op, meshes       what csg was asked (the input Meshes, before triangulation)
      result           the Mesh csg returned
      returns          crosscheck records for common.print_crosscheck:
        volume identity   vol(A|B) + vol(A&B) = vol(A) + vol(B) for the first two inputs, by
                          meshtool's csg and signed volumes (relative, 1e-6)
        closed            the result's boundary + non-manifold + misoriented edges by meshtool's
                          topology (0 allowed)
        manifold3d        the result re-imported into manifold3d: status NoError, and its volume
                          against meshtool's signed volume (relative, 1e-9)
        trimesh           volume of trimesh.boolean on the same (triangulated) inputs (relative,
                          1e-6). NOTE: trimesh's only boolean engine here is manifold3d itself, so
                          this checks the plumbing (attributes, conversion), not the geometry
        winding numbers   the independent one: libigl fast winding numbers of 4000 seeded random
                          points in the inputs' bounding box decide inside/outside of every input
                          and of the result; the fraction where the result disagrees with the
                          boolean of the inputs' answers (0.002 allowed: points within the fast
                          winding number's approximation error of a surface)
"""

from __future__ import annotations

import warnings

import numpy as np

from ..core.geometry import signed_volume
from ..core.topology import EdgeTopology
from ..errors import MeshtoolWarning
from ..mesh import Mesh
from ..ops.csg import csg, prepare_input


def _rel(a: float, b: float) -> float:
    scale = max(abs(a), abs(b), 1e-300)
    return abs(a - b) / scale


def crosscheck_csg(op: str, meshes, result: Mesh, fix_orientation: bool = False, sources=None) -> list[dict]:
    meshes = list(meshes)
    if sources is None:
        sources = [f"input {i + 1}" for i in range(len(meshes))]
    with warnings.catch_warnings():
        # the csg run itself has said everything there is to say about these inputs
        warnings.simplefilter("ignore", MeshtoolWarning)
        tris = [prepare_input(m, s, fix_orientation) for m, s in zip(meshes, sources, strict=True)]
        # the volume identity on the first two inputs
        vu = signed_volume(csg("union", tris[:2]))
        vi = signed_volume(csg("intersection", tris[:2]))
    va, vb = signed_volume(tris[0]), signed_volume(tris[1])
    records = []
    volume = signed_volume(result)
    records.append({"what": "vol(A|B) + vol(A&B)", "reference": "vol(A) + vol(B)",
                    "deviation": _rel(vu + vi, va + vb), "tolerance": 1e-6,
                    "ok": _rel(vu + vi, va + vb) <= 1e-6,
                    "note": f"{vu + vi:.9g} vs {va + vb:.9g}"})

    # closedness by meshtool's own topology
    topo = EdgeTopology(result)
    bad = len(topo.boundary_edges()) + len(topo.nonmanifold_edges())
    if result.n_faces and not topo.consistently_oriented():
        bad += 1
    records.append({"what": "result boundary/non-manifold/misoriented edges",
                    "reference": "meshtool topology",
                    "deviation": float(bad), "tolerance": 0.0, "ok": bad == 0,
                    "note": f"{len(topo.edges)} edges"})

    # the result read back by manifold3d
    import manifold3d

    tri = result.corner_position.reshape(-1, 3)
    man = manifold3d.Manifold(manifold3d.Mesh64(np.ascontiguousarray(result.positions),
                                                np.ascontiguousarray(tri, dtype=np.uint64)))
    status = man.status()
    ok_status = status == manifold3d.Error.NoError
    dev = _rel(man.volume(), volume) if ok_status else float("inf")
    records.append({"what": "result volume", "reference": "manifold3d (result re-imported)",
                    "deviation": dev, "tolerance": 1e-9, "ok": ok_status and dev <= 1e-9,
                    "note": f"status {status.name}, genus {man.genus() if ok_status else '-'}"})

    # trimesh's boolean on the same inputs
    import trimesh
    import trimesh.boolean

    tmeshes = [trimesh.Trimesh(t.positions, t.corner_position.reshape(-1, 3), process=False) for t in tris]
    fn = {"union": trimesh.boolean.union, "intersection": trimesh.boolean.intersection,
          "difference": trimesh.boolean.difference}[op]
    engine = "manifold"
    tvol = float(fn(tmeshes, engine=engine).volume)
    dev = _rel(tvol, volume) if (tvol or volume) else 0.0
    records.append({"what": "result volume", "reference": f"trimesh.boolean (engine {engine})",
                    "deviation": dev, "tolerance": 1e-6, "ok": dev <= 1e-6,
                    "note": "same engine as meshtool (manifold3d): not an independent check"})

    # independent: inside/outside by winding numbers
    records.append(_winding_check(op, tris, result))
    return records


def _winding_check(op: str, tris: list[Mesh], result: Mesh, n_points: int = 4000) -> dict:
    import igl

    lo = np.min([t.positions[t.corner_position].min(axis=0) for t in tris], axis=0)
    hi = np.max([t.positions[t.corner_position].max(axis=0) for t in tris], axis=0)
    rng = np.random.default_rng(20240611)
    q = lo + rng.random((n_points, 3)) * (hi - lo)

    def inside(mesh: Mesh) -> np.ndarray:
        if mesh.n_faces == 0:
            return np.zeros(len(q), dtype=bool)
        f = np.ascontiguousarray(mesh.corner_position.reshape(-1, 3))
        return igl.fast_winding_number(np.ascontiguousarray(mesh.positions), f, q) > 0.5

    each = [inside(t) for t in tris]
    if op == "union":
        expected = np.logical_or.reduce(each)
    elif op == "intersection":
        expected = np.logical_and.reduce(each)
    else:
        expected = each[0] & ~np.logical_or.reduce(each[1:])
    got = inside(result)
    wrong = int((got != expected).sum())
    frac = wrong / n_points
    return {"what": "inside/outside of the result", "reference": "libigl fast winding numbers",
            "deviation": frac, "tolerance": 0.002, "ok": frac <= 0.002,
            "note": f"{wrong} of {n_points} random points disagree, {int(expected.sum())} inside"}
