"""Crosscheck of `meshtool csg` against manifold3d, trimesh and libigl (none of meshtool's code).

    crosscheck_csg(op, meshes, result, sources=None) -> list[dict]
      op, meshes   what csg combined: the inputs as it triangulated them (outward; a polygon mesh
                   is fanned here); an inside-out input is flipped by manifold3d's volume sign
      result       the Mesh csg returned
      returns      crosscheck records for common.print_crosscheck, in order:
        result volume     trimesh's volume of the result's own triangles against manifold3d's
                          boolean of the inputs (positions only) and its volume()
        vol(A|B)+vol(A&B) against vol(A)+vol(B), all by manifold3d, for the first two inputs
        closed            trimesh: the result is watertight, its winding consistent, its Euler
                          characteristic that of manifold3d's boolean
        re-imported       manifold3d takes the result (status NoError), its volume() the result's
        on the surfaces   libigl point_mesh_squared_distance: every result position lies on an
                          input's surface (a boolean creates no point off them)
        inside/outside    libigl fast winding numbers of 4000 seeded random points in the inputs'
                          bounding box: the result's answer against the boolean of the inputs'

Everything runs in coordinates scaled by 2^-k (adapters.unit_exponent over the inputs and the
result: exact), so 1e300 and 1e-300 meshes are checked like unit ones. Deviations are relative:
volumes to U^3, lengths to U, U the largest coordinate magnitude (in [0.5, 1) scaled).

Tolerances (eps = 2.2e-16, F the number of triangles entering the compared volumes):
- One volume of F triangles with coordinates at most U: each term det(a, b, c) / 6 has |a||b||c| <=
  (sqrt 3 U)^3 and ~5 roundings, <= 4.5 eps U^3; numpy's pairwise sum adds <= log2(F) eps per
  term, <= 28 eps U^3 for F <= 2^32: <= 32 eps F U^3, two volumes compared: ROUNDING_C = 64.
- A boolean's volume also moves by its new vertices (intersections rounded to float64, vertices
  manifold3d merges within its precision) and by how it resolves coincident or folded input
  faces: BOOLEAN_C = 256, 4x the rounding bound (the worst case measured: 29 eps F U^3, a union of
  the beast corpus mesh, whose fallback-triangulated polygons fold, with a translated copy).
  A vertex moved by 1e-6 U on a 1000-triangle sphere moves the volume by ~3e-8 U^3, 30x the
  tolerance; on large meshes the surface check below catches what the volume cannot.
- Surface distance: manifold3d merges and collapses within 1e-12 U (kPrecision): SURFACE_TOL
  = 4e-12 (the beast union measures 1.5e-16).
- Winding numbers: 0.002 of the points, those within the fast winding number's approximation error
  of a surface.
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh
from .adapters import Unusable, fan_triangles, to_igl, to_manifold, to_trimesh, unit_exponent

EPS = float(np.finfo(np.float64).eps)
ROUNDING_C = 64
BOOLEAN_C = 256
SURFACE_TOL = 4e-12
WINDING_TOL = 0.002


def _skipped(what: str, reference: str, why: Unusable) -> dict:
    return {"what": what, "reference": reference, "deviation": 0.0, "tolerance": 0.0, "ok": True,
            "skipped": True, "note": f"skipped: {why}"}


def _volume_record(what, reference, ours, theirs, n_tri, c, u3, note="") -> dict:
    dev = abs(ours - theirs) / u3
    tol = c * EPS * n_tri
    return {"what": what, "reference": reference, "deviation": dev, "tolerance": tol, "ok": dev <= tol,
            "note": f"{ours / u3:.12g} vs {theirs / u3:.12g} U^3" + (f"; {note}" if note else "")}


def crosscheck_csg(op: str, meshes, result: Mesh, fix_orientation: bool = False, sources=None) -> list[dict]:
    """See the module docstring (fix_orientation and sources are accepted for the CLI's call)."""
    import manifold3d

    meshes = list(meshes)
    k = unit_exponent(result.positions, *[m.positions for m in meshes])
    u3 = float(np.ldexp(_unit_top(result, meshes), -k)) ** 3 or 1.0
    try:
        imported = [to_manifold(m, k) for m in meshes]
    except Unusable as why:
        return [_skipped("csg result", "manifold3d", why)]
    bad = [i for i, (_, error) in enumerate(imported) if error]
    if bad:
        return [{"what": f"input {bad[0] + 1}", "reference": "manifold3d", "deviation": 1.0,
                 "tolerance": 0.0, "ok": False, "note": f"status {imported[bad[0]][1]}"}]
    inputs = [man for man, _ in imported]
    flipped = [i for i, m in enumerate(inputs) if m.volume() < 0]
    for i in flipped:  # inside out: the same surface, outward
        inputs[i] = to_manifold(_flipped(meshes[i]), k)[0]
    optype = {"union": manifold3d.OpType.Add, "intersection": manifold3d.OpType.Intersect,
              "difference": manifold3d.OpType.Subtract}[op]
    reference = manifold3d.Manifold.batch_boolean(inputs, optype) if len(inputs) > 1 else inputs[0]
    records = []
    tm = to_trimesh(result, k)
    ours = float(tm.volume) if result.n_faces else 0.0
    n_res = len(fan_triangles(result))
    records.append(_volume_record("result volume (trimesh)", "manifold3d boolean of the inputs",
                                  ours, reference.volume(), n_res + reference.num_tri(), BOOLEAN_C, u3))
    if len(inputs) >= 2:
        a, b = inputs[0], inputs[1]
        u, i = a + b, a ^ b
        n = a.num_tri() + b.num_tri() + u.num_tri() + i.num_tri()
        records.append(_volume_record("vol(A|B) + vol(A&B)", "vol(A) + vol(B) (manifold3d)",
                                      u.volume() + i.volume(), a.volume() + b.volume(), n, BOOLEAN_C, u3))
    records.append(_closed_record(tm, result, reference))
    records.append(_reimport_record(result, k, ours, reference, n_res, u3))
    records.append(_surface_record(meshes, result, k))
    records.append(_winding_record(op, meshes, flipped, result, k))
    return records


def _unit_top(result: Mesh, meshes) -> float:
    """U: the largest coordinate magnitude of the inputs and the result."""
    arrays = [result.positions] + [m.positions for m in meshes]
    return max((float(np.abs(p).max()) for p in arrays if p.size), default=0.0)


def _flipped(mesh: Mesh) -> Mesh:
    tri = fan_triangles(mesh)[:, ::-1]
    return Mesh.from_polygons(mesh.positions, tri)


def _closed_record(tm, result: Mesh, reference) -> dict:
    """trimesh: watertight, consistently wound, and the Euler characteristic of manifold3d's own
    boolean (its genus() is 1 - chi / 2 over all components)."""
    if result.n_faces == 0:
        ok = reference.num_tri() == 0
        return {"what": "result watertight, wound consistently, euler", "reference": "trimesh",
                "deviation": 0.0 if ok else 1.0, "tolerance": 0.0, "ok": ok, "note": "empty"}
    watertight, consistent = bool(tm.is_watertight), bool(tm.is_winding_consistent)
    chi, chi_ref = int(tm.euler_number), 2 - 2 * int(reference.genus())
    ok = watertight and consistent and chi == chi_ref
    return {"what": "result watertight, wound consistently, euler", "reference": "trimesh",
            "deviation": float(abs(chi - chi_ref) + (not watertight) + (not consistent)),
            "tolerance": 0.0, "ok": ok,
            "note": f"watertight {watertight}, winding consistent {consistent}, euler {chi} "
                    f"(manifold3d boolean {chi_ref})"}


def _reimport_record(result: Mesh, k: int, ours: float, reference, n_res: int, u3) -> dict:
    what, ref = "result re-imported", "manifold3d"
    if result.n_faces == 0:
        ok = reference.num_tri() == 0
        return {"what": what, "reference": ref, "deviation": 0.0 if ok else 1.0, "tolerance": 0.0,
                "ok": ok, "note": f"empty result, reference has {reference.num_tri()} triangles"}
    man, error = to_manifold(result, k)
    if error:
        return {"what": what, "reference": ref, "deviation": 1.0, "tolerance": 0.0, "ok": False,
                "note": f"status {error}"}
    # manifold3d repairs what it imports (collapses slivers, unfolds folds), so its genus may differ
    # from the result's own by such repairs: shown, not compared
    return _volume_record(what + ": volume", ref, ours, man.volume(), n_res + man.num_tri(), BOOLEAN_C,
                          u3, note=f"status NoError, genus {man.genus()}")


def _surface_record(meshes, result: Mesh, k: int) -> dict:
    what, ref = "result positions on the input surfaces", "libigl point_mesh_squared_distance"
    try:
        query, _ = to_igl(result, k)
        arrays = [to_igl(m, k) for m in meshes]
    except Unusable as why:
        return _skipped(what, ref, why)
    import igl

    dist = np.full(len(query), np.inf)
    used = np.zeros(len(query), dtype=bool)
    used[result.corner_position] = True
    q = np.ascontiguousarray(query[used])
    for v, f in arrays:
        if len(f) and len(q):
            d2 = igl.point_mesh_squared_distance(q, v, f)[0]
            dist[used] = np.minimum(dist[used], np.sqrt(d2))
    top = max(float(np.abs(query).max()) if len(query) else 0.0, 0.5)
    dev = float(dist[used].max()) / top if used.any() else 0.0
    worst = int(np.flatnonzero(used)[np.argmax(dist[used])]) + 1 if used.any() else 0
    return {"what": what, "reference": ref, "deviation": dev, "tolerance": SURFACE_TOL,
            "ok": dev <= SURFACE_TOL, "note": f"largest distance at position {worst} (relative to U)"}


def _winding_record(op: str, meshes, flipped, result: Mesh, k: int, n_points: int = 4000) -> dict:
    what, ref = "inside/outside of the result", "libigl fast winding numbers"
    try:
        arrays = [to_igl(m, k) for m in meshes]
        res_v, res_f = to_igl(result, k)
    except Unusable as why:
        return _skipped(what, ref, why)
    import igl

    lo = np.min([v[f].reshape(-1, 3).min(axis=0) for v, f in arrays if len(f)], axis=0)
    hi = np.max([v[f].reshape(-1, 3).max(axis=0) for v, f in arrays if len(f)], axis=0)
    rng = np.random.default_rng(20240611)
    q = lo + rng.random((n_points, 3)) * (hi - lo)

    def inside(v, f) -> np.ndarray:
        if len(f) == 0:
            return np.zeros(len(q), dtype=bool)
        return np.abs(igl.fast_winding_number(v, f, q)) > 0.5  # |w|: an inside-out input counts

    each = [inside(v, f) for v, f in arrays]
    if op == "union":
        expected = np.logical_or.reduce(each)
    elif op == "intersection":
        expected = np.logical_and.reduce(each)
    else:
        expected = each[0] & ~np.logical_or.reduce(each[1:]) if len(each) > 1 else each[0]
    got = inside(res_v, res_f)
    wrong = int((got != expected).sum())
    frac = wrong / n_points
    return {"what": what, "reference": ref, "deviation": frac, "tolerance": WINDING_TOL,
            "ok": frac <= WINDING_TOL,
            "note": f"{wrong} of {n_points} random points disagree, {int(expected.sum())} inside"}
