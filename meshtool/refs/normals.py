"""Reference normals for `normals --crosscheck`, the tests and the benchmark: libigl, VTK, trimesh.

    igl_vertex_normals(mesh, weight)       (V, 3) igl.per_vertex_normals (triangle meshes only)
    vtk_corner_normals(mesh, feature_angle) (C, 3) pyvista compute_normals(split_vertices=True)
                                            mapped back to corners by pyvistaOriginalPointIds
    trimesh_vertex_normals(mesh)            (V, 3) trimesh's Trimesh.vertex_normals
    crosscheck_normals(mesh, result, ..., ours)  list of crosscheck result dicts (common.print_crosscheck)

An independent oracle: nothing here uses meshtool's ops or core. The caller (cli/normals.py) hands
in what meshtool computed (`ours`: vertex normals per weighting, uniform split normals without
smoothing groups); the reference side is libigl, VTK and the few plain-numpy definitions below
(which faces are degenerate, which edges are crease ties), written here from the documented rules.
Positions are handed to the libraries at the exact power-of-two scale 2^-k that brings them to
unit size (refs.adapters): directions do not change, and nothing overflows at 1e77.

Where the definitions agree and where they do not:
- libigl per_vertex_normals has the same three weightings (uniform: unit face normals; area: unit
  normal x double area; angle: unit normal x interior angle from the law of cosines) on triangle
  meshes, in float64: compared to 1e-6 degrees. A face meshtool counts as degenerate (zero area
  or a Newell vector below rounding noise) gets a zero or noise normal in libigl, and a position
  no face uses gets NaN: vertices touching such faces are left out of the comparison (counted).
- VTK's vtkPolyDataNormals has no weighting choice: it sums unit face normals (uniform), splits
  where the normals of two faces meet at an angle >= FeatureAngle (meshtool: sharp when > crease,
  so only ties differ), at boundary and non-manifold edges (as meshtool), and knows no smoothing
  groups. It stores face and point normals as float32, so it is compared to 1e-4 degrees (the
  rounding of a float32 unit vector is ~6e-8 rad = 3.4e-6 degrees per step). meshtool's uniform
  split normals without smoothing groups at the same angle are what is compared. Left out (and
  counted): corners at vertices touching a degenerate face or a face that repeats the vertex, or
  an edge whose face normals' dot product is within 1e-6 of cos(crease): VTK decides on float32
  normals, so such a tie goes either way (about 1e-4 degrees at 30, 0.08 degrees at a crease of 0).
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh
from .adapters import Unusable, to_igl, to_pyvista, unit_exponent

WEIGHTS = ("uniform", "area", "angle")
IGL_TOLERANCE = 1e-6  # degrees: both float64, same formulas up to rounding
VTK_TOLERANCE = 1e-4  # degrees: VTK stores normals as float32
VTK_TIE_DOT = 1e-6    # edges this close to the crease (in cos) may go either way in VTK
DEGENERATE_SINE = 1e-12  # meshtool's documented degeneracy threshold (ops.normals docstring)


def igl_weighting(weight: str):
    import igl

    return {"uniform": igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_UNIFORM,
            "area": igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA,
            "angle": igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE}[weight]


def igl_vertex_normals(mesh: Mesh, weight: str = "angle") -> np.ndarray:
    """float64 (V, 3) libigl's per-vertex normals of a triangle mesh (NaN where no face)."""
    import igl

    V, F = to_igl(mesh, unit_exponent(mesh.positions))
    return igl.per_vertex_normals(V, F, igl_weighting(weight))


def vtk_corner_normals(mesh: Mesh, feature_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """(normals (C, 3) float64 from float32, original position (C,) of each corner's output point).

    VTK splits points at feature edges; pyvistaOriginalPointIds maps each output point back to
    the input position, and the output faces keep the input's order and corner order (consistency
    and auto-orientation off), so corner c of the output is corner c of the input.
    """
    poly = to_pyvista(mesh, unit_exponent(mesh.positions))
    out = poly.compute_normals(cell_normals=False, point_normals=True, split_vertices=True,
                               consistent_normals=False, auto_orient_normals=False,
                               feature_angle=float(feature_angle))
    flat = np.asarray(out.faces)
    corner_at = np.arange(mesh.n_corners) + np.repeat(np.arange(mesh.n_faces) + 1, mesh.face_degrees())
    point_of_corner = flat[corner_at]
    normals = np.asarray(out.point_data["Normals"], dtype=np.float64)[point_of_corner]
    original = np.asarray(out.point_data["pyvistaOriginalPointIds"], dtype=np.int64)[point_of_corner]
    return normals, original


def trimesh_vertex_normals(mesh: Mesh) -> np.ndarray:
    """float64 (V, 3) trimesh's vertex normals (its own weighting) of a triangle mesh."""
    import trimesh

    tm = trimesh.Trimesh(mesh.positions, mesh.triangles(), process=False)
    return np.asarray(tm.vertex_normals)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """float64 (n,) degrees between the rows of a and b (atan2 of |a x b| and a.b: exact near 0)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    cr = np.cross(a, b)
    return np.degrees(np.arctan2(np.sqrt(np.einsum("ij,ij->i", cr, cr)), np.einsum("ij,ij->i", a, b)))


def _result(what, reference, deviation, tolerance, note=""):
    deviation = float(deviation)
    return {"what": what, "reference": reference, "deviation": deviation, "tolerance": tolerance,
            "ok": bool(np.isfinite(deviation) and deviation <= tolerance), "note": note}


def _max(values) -> float:
    return float(values.max()) if len(values) else 0.0


# ---- plain-numpy definitions of where meshtool and the references are not comparable ----------
def _face_newell(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(Newell vectors (F, 3), rounding bound (F,): sum of |r_i| |r_i+1|, r relative to the face's
    first corner; for a triangle that is |e1| |e2|), at unit scale."""
    k = unit_exponent(mesh.positions)
    p = np.ldexp(np.asarray(mesh.positions, dtype=np.float64), -k)[mesh.corner_position]
    first = np.repeat(mesh.face_start[:-1], np.diff(mesh.face_start))
    rel = p - p[first]
    ci = np.arange(mesh.n_corners)
    nxt = np.where(ci + 1 < np.repeat(mesh.face_start[1:], np.diff(mesh.face_start)), ci + 1, first)
    vec = np.add.reduceat(np.cross(rel, rel[nxt]), mesh.face_start[:-1], axis=0)
    r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    return vec, np.add.reduceat(r * r[nxt], mesh.face_start[:-1])


def _degenerate_vertices(mesh: Mesh) -> np.ndarray:
    """bool (V,) positions touching a degenerate face (|Newell vector| <= 1e-12 x its rounding
    bound, the documented rule) or a face that repeats a position."""
    bad = np.zeros(len(mesh.positions), dtype=bool)
    if mesh.n_faces == 0:
        return bad
    vec, bound = _face_newell(mesh)
    degenerate = ~(np.sqrt(np.einsum("ij,ij->i", vec, vec)) > DEGENERATE_SINE * bound)
    bad_corner = degenerate[np.repeat(np.arange(mesh.n_faces), np.diff(mesh.face_start))]
    nxt, prv = mesh.corner_next(), mesh.corner_prev()
    repeated = mesh.corner_position == mesh.corner_position[nxt]
    bad_corner = bad_corner | repeated | repeated[prv]
    bad[mesh.corner_position[bad_corner]] = True
    return bad


def _tie_vertices(mesh: Mesh, crease: float) -> np.ndarray:
    """bool (V,) positions on an edge whose face normals' dot is within VTK_TIE_DOT of cos(crease)."""
    vec, _ = _face_newell(mesh)
    length = np.sqrt(np.einsum("ij,ij->i", vec, vec))
    unit = np.divide(vec, length[:, None], out=np.zeros_like(vec), where=length[:, None] > 0)
    cp = mesh.corner_position
    end = cp[mesh.corner_next()]
    nv = max(len(mesh.positions), 1)
    key = np.minimum(cp, end) * nv + np.maximum(cp, end)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    same = np.flatnonzero(sk[1:] == sk[:-1])
    h1, h2 = order[same], order[same + 1]
    face = np.repeat(np.arange(mesh.n_faces), np.diff(mesh.face_start))
    # VTK decides on the dot of float32 unit normals (rounding ~1e-7), so compare in dot space:
    # near a crease of 0 a dot within 1e-6 of 1 is an angle of up to 0.08 degrees
    dot = np.einsum("ij,ij->i", unit[face[h1]], unit[face[h2]])
    tie = np.abs(dot - np.cos(np.radians(crease))) <= VTK_TIE_DOT
    bad = np.zeros(len(mesh.positions), dtype=bool)
    bad[cp[h1[tie]]] = True
    bad[end[h1[tie]]] = True
    return bad


# ---- the crosschecks ---------------------------------------------------------------------------
def crosscheck_igl(mesh: Mesh, ours: dict, result: Mesh | None = None, mode: str = "corner",
                   weight: str = "angle", keep: bool = False) -> list[dict]:
    """meshtool's vertex normals (ours[w], each weighting w) vs igl.per_vertex_normals, on a
    triangle mesh. With mode "vertex" (and no --keep) the normals written to the result's corners
    are compared too, for the weighting used."""
    if not mesh.is_triangle_mesh():
        return [_result("vertex normals", "libigl per_vertex_normals", 0.0, IGL_TOLERANCE,
                        "skipped: libigl needs a triangle mesh (run triangulate first)")]
    used = np.zeros(len(mesh.positions), dtype=bool)
    used[mesh.corner_position] = True
    left_out = _degenerate_vertices(mesh) & used
    compare = used & ~left_out
    note = f"{int(compare.sum())} vertices"
    if left_out.any():
        note += f", {int(left_out.sum())} touching degenerate faces left out"
    out = []
    for w in WEIGHTS:
        try:
            theirs = igl_vertex_normals(mesh, w)
        except Unusable as exc:
            return [_result("vertex normals", "libigl per_vertex_normals", 0.0, IGL_TOLERANCE,
                            f"skipped: {exc}")]
        dev = angle_between(ours[w][compare], theirs[compare])
        out.append(_result(f"vertex normals ({w} weights, degrees)", "libigl per_vertex_normals",
                           _max(dev), IGL_TOLERANCE, note))
        if result is not None and mode == "vertex" and not keep and w == weight:
            written = result.normals[result.corner_normal]
            corner_ok = compare[mesh.corner_position]
            dev = angle_between(written[corner_ok], theirs[mesh.corner_position[corner_ok]])
            out.append(_result(f"written corner normals ({w}, degrees)", "libigl per_vertex_normals",
                               _max(dev), IGL_TOLERANCE, f"{int(corner_ok.sum())} corners"))
    return out


def crosscheck_vtk(mesh: Mesh, split: np.ndarray, result: Mesh | None = None, mode: str = "corner",
                   weight: str = "angle", crease: float = 180.0, smoothing_groups: bool = True,
                   keep: bool = False) -> list[dict]:
    """meshtool's uniform split normals without smoothing groups (split (C, 3)) vs VTK's, corner
    by corner; the corners written to result too when they are the same computation."""
    if mesh.n_faces == 0:
        return [_result("split normals", "pyvista compute_normals", 0.0, VTK_TOLERANCE,
                        "skipped: no faces")]
    try:
        theirs, original = vtk_corner_normals(mesh, crease)
    except Unusable as exc:
        return [_result("split normals", "pyvista compute_normals", 0.0, VTK_TOLERANCE, f"skipped: {exc}")]
    if not np.array_equal(original, mesh.corner_position):
        bad = int((original != mesh.corner_position).sum())
        return [_result("split normals: corner mapping", "pyvista compute_normals", float("inf"),
                        VTK_TOLERANCE, f"{bad} corners map back to another position")]
    # leave out the corners where the definitions differ (module docstring)
    bad_vertex = _degenerate_vertices(mesh) | _tie_vertices(mesh, crease)
    corner_ok = ~bad_vertex[mesh.corner_position]
    note = f"uniform weights, feature angle {crease:g}, no smoothing groups; {int(corner_ok.sum())} corners"
    if not corner_ok.all():
        note += f", {int((~corner_ok).sum())} at degenerate faces or crease ties left out"
    dev = angle_between(split[corner_ok], theirs[corner_ok])
    out = [_result("split normals (degrees)", "pyvista compute_normals", _max(dev), VTK_TOLERANCE, note)]
    # every face in group 0 says nothing (no `s` at all): the groups do not change the fans then
    groups_matter = smoothing_groups and bool(np.any(mesh.face_smoothing))
    if result is not None and mode == "corner" and weight == "uniform" and not groups_matter and not keep:
        written = result.normals[result.corner_normal]
        dev = angle_between(written[corner_ok], theirs[corner_ok])
        out.append(_result("written corner normals (degrees)", "pyvista compute_normals", _max(dev),
                           VTK_TOLERANCE, f"{int(corner_ok.sum())} corners"))
    return out


def crosscheck_normals(mesh: Mesh, result: Mesh, ours: dict, weight: str = "angle",
                       crease: float = 180.0, smoothing_groups: bool = True, mode: str = "corner",
                       keep: bool = False) -> list[dict]:
    """All comparisons for `meshtool normals --crosscheck` (see the module docstring).

    ours: {"vertex": {weight: (V, 3) for each of WEIGHTS}, "split": (C, 3) uniform split normals
    at `crease` without smoothing groups} as meshtool computed them ("vertex" may be missing for
    a mesh that is not all triangles: libigl is skipped there).
    """
    return (crosscheck_igl(mesh, ours.get("vertex", {}), result, mode, weight, keep)
            + crosscheck_vtk(mesh, ours["split"], result, mode, weight, crease, smoothing_groups, keep))
