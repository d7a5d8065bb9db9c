"""Reference checks for `contour --crosscheck` and `implicit --crosscheck`.

    crosscheck_marching(volume, iso, spacing, origin, mesh) -> list of crosscheck result dicts
        against libigl's marching_cubes, scikit-image's measure.marching_cubes (Lewiner) and VTK's
        flying edges (pyvista contour)
    crosscheck_squares(image, iso, spacing, origin, mesh) -> list of result dicts
        against scikit-image's measure.find_contours
    crosscheck_implicit(expr, volume, spacing, origin, iso, mesh) -> list
        the field meshtool sampled (passed in as data) against an independent interpreter of the
        formula (refs.expr: Python's ast, the math module) at 2000 grid points, then
        crosscheck_marching on that field

What is compared, and where the definitions differ:
- libigl and VTK use the classic case table, whose vertices are the same as meshtool's (one per
  crossing edge, linear interpolation) and whose triangles meshtool uses wherever the table is
  consistent. So: the vertex sets agree to 1e-9 (VTK's float32 points to 1e-6), and on grids with
  no ambiguous cell face the triangle count, the triangles themselves (libigl), the surface area
  and the enclosed volume agree to 1e-6 relative. In a cell with an ambiguous face meshtool follows
  the asymptotic decider where the classic table can crack; the deviation allowed there is what
  those cells can account for: 12 triangles per cell, their share of the area, their volume.
- scikit-image's Lewiner table splits the same vertex loops along other diagonals and returns
  float32 vertices, so its area and volume differ at the order of the grid's curvature error;
  the tolerance is 1e-3 relative (plus the ambiguous-cell allowance).
- VTK orients its triangles toward decreasing values, meshtool and libigl toward increasing
  ones: volumes are compared in absolute value for VTK and scikit-image.
- A grid value exactly equal to iso is inside for libigl, outside for meshtool and VTK; libigl
  then makes zero-area triangles on that point (not counted) and may triangulate the cells around
  it differently: those cells get the same allowance as ambiguous ones. A vertex that meshtool
  nudges off a grid point (see meshtool.ops.marching) is excluded from the 1e-9 vertex comparison
  and counted in the note.
"""

from __future__ import annotations

import numpy as np

from .expr import reference_function
from .topology import closed_triangles

VERTEX_TOLERANCE = 1e-9
RELATIVE_TOLERANCE = 1e-6
SKIMAGE_TOLERANCE = 1e-3


def _result(what, reference, deviation, tolerance, note=""):
    deviation = float(deviation)
    return {"what": what, "reference": reference, "deviation": deviation, "tolerance": float(tolerance),
            "ok": bool(deviation <= tolerance), "note": note}


def _area_volume(positions, triangles):
    if len(triangles) == 0:
        return 0.0, 0.0
    centre = 0.5 * (positions.min(axis=0) + positions.max(axis=0))
    p = positions[triangles] - centre
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    area = 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross)).sum()
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    return float(area), float(volume)


def _set_deviation(a, b):
    """Largest distance from a point of either set to the nearest point of the other."""
    from scipy.spatial import cKDTree

    if len(a) == 0 or len(b) == 0:
        return 0.0 if len(a) == len(b) else float("inf")
    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return float(max(da.max(), db.max()))


def ambiguous_cells(volume, iso):
    """int64 (n, 3) index of every cell with a face whose corners alternate inside/outside
    (computed here from scratch, independent of meshtool.ops.marching)."""
    inside = volume < iso
    found = np.zeros(tuple(n - 1 for n in volume.shape), dtype=bool)
    for axis in range(3):
        b, c = [a for a in range(3) if a != axis]
        # faces normal to `axis`: corners (0,0) (1,0) (1,1) (0,1) in the (b, c) plane
        s00 = _shifted(inside, {b: 0, c: 0})
        s10 = _shifted(inside, {b: 1, c: 0})
        s11 = _shifted(inside, {b: 1, c: 1})
        s01 = _shifted(inside, {b: 0, c: 1})
        face = (s00 == s11) & (s10 == s01) & (s00 != s10)   # shape: n along axis, n - 1 along b, c
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        found |= face[tuple(lo)] | face[tuple(hi)]
    return np.argwhere(found)


def exact_cells(volume, iso):
    """int64 (n, 3) every cell with a corner exactly at iso."""
    points = np.argwhere(volume == iso)
    if len(points) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    offsets = np.array([(a, b, c) for a in (-1, 0) for b in (-1, 0) for c in (-1, 0)])
    cells = (points[:, None, :] + offsets[None]).reshape(-1, 3)
    ok = ((cells >= 0) & (cells < np.array(volume.shape) - 1)).all(axis=1)
    return np.unique(cells[ok], axis=0)


def _not_in_cells(positions, triangles, cells, origin, spacing, shape):
    """bool per triangle: its centroid is not in one of `cells`."""
    if len(cells) == 0 or len(triangles) == 0:
        return np.ones(len(triangles), dtype=bool)
    cell = _cell_of(positions[triangles].mean(axis=1), origin, spacing, shape)
    key = (cell[:, 0] * shape[1] + cell[:, 1]) * shape[2] + cell[:, 2]
    wanted = (cells[:, 0] * shape[1] + cells[:, 1]) * shape[2] + cells[:, 2]
    return ~np.isin(key, wanted)


def _shifted(a, offsets):
    index = []
    for d in range(3):
        if d in offsets:
            index.append(slice(offsets[d], a.shape[d] - 1 + offsets[d]))
        else:
            index.append(slice(None))
    return a[tuple(index)]


def _cell_of(points, origin, spacing, shape):
    cell = np.floor((points - origin) / spacing).astype(np.int64)
    return np.clip(cell, 0, np.array(shape) - 2)


def _area_in_cells(positions, triangles, cells, origin, spacing, shape):
    """Area of the triangles whose centroid lies in one of `cells`."""
    if len(triangles) == 0 or len(cells) == 0:
        return 0.0
    centroid = positions[triangles].mean(axis=1)
    cell = _cell_of(centroid, origin, spacing, shape)
    key = (cell[:, 0] * shape[1] + cell[:, 1]) * shape[2] + cell[:, 2]
    wanted = (cells[:, 0] * shape[1] + cells[:, 1]) * shape[2] + cells[:, 2]
    sel = np.isin(key, wanted)
    p = positions[triangles[sel]]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return float(0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross)).sum())


def _edge_vertex_classes(positions, origin, spacing):
    """(on_edge, nudged) bool arrays: vertices on a grid edge; of those, the ones meshtool nudged."""
    u = (positions - origin) / spacing
    frac = np.abs(u - np.round(u))
    on_line = frac < 1e-7
    on_edge = on_line.sum(axis=1) >= 2
    along = np.where(on_line, np.inf, frac).min(axis=1)
    nudged = on_edge & (on_line.sum(axis=1) == 2) & (along < 1e-5)
    return on_edge, nudged


def crosscheck_marching(volume, iso, spacing, origin, mesh):
    volume = np.asarray(volume, dtype=np.float64)
    g = _Grid(volume, float(iso), np.asarray(spacing, dtype=np.float64), np.asarray(origin, dtype=np.float64),
              mesh)
    results, igl_v, igl_f = _libigl_results(g)
    references = [("libigl marching_cubes", igl_v, igl_f, False, RELATIVE_TOLERANCE, "")]
    vtk_result, others = _vtk_and_skimage(g)
    results.append(vtk_result)
    references += others
    results += _area_volume_results(g, references)
    if not g.ours_closed:
        results[-1]["note"] = (results[-1]["note"] + "; " if results[-1]["note"] else "") + \
            "surface open at the grid's border: volumes not compared"
    return results


class _Grid:
    """What every reference of crosscheck_marching compares against: meshtool's mesh, its area,
    volume and closedness, the cells allowed to differ, the vertices compared."""

    def __init__(self, volume, iso, spacing, origin, mesh):
        self.volume, self.iso, self.spacing, self.origin = volume, iso, spacing, origin
        self.shape = volume.shape
        self.ours_v, self.ours_f = mesh.positions, mesh.triangles()
        self.scale = max(1.0, float(np.abs(self.ours_v).max()) if len(self.ours_v) else 1.0)
        self.ours_area, self.ours_volume = _area_volume(self.ours_v, self.ours_f)
        self.ours_closed = closed_triangles(self.ours_f)
        self.amb = ambiguous_cells(volume, iso)
        # libigl counts a value equal to iso as inside, meshtool (and VTK) as outside: the cells
        # around such grid points may be triangulated differently (the vertices coincide either way)
        self.tie = exact_cells(volume, iso)
        self.special = np.unique(np.concatenate([self.amb, self.tie]), axis=0) if len(self.tie) else self.amb
        on_edge, self.nudged = _edge_vertex_classes(self.ours_v, origin, spacing)
        self.n_centre = int((~on_edge).sum())
        self.compared = self.ours_v[on_edge & ~self.nudged]
        note = []
        if self.n_centre:
            note.append(f"{self.n_centre} extra cell vertices of decider-resolved cells not compared")
        if self.nudged.any():
            note.append(f"{int(self.nudged.sum())} vertices nudged off grid points not compared")
        self.vertex_note = "; ".join(note)

    def not_special(self, positions, triangles):
        return _not_in_cells(positions, triangles, self.special, self.origin, self.spacing, self.shape)


def _libigl_results(g):
    """(results, igl_v, igl_f): vertices, triangle count and oriented triangles against libigl."""
    import igl
    from scipy.spatial import cKDTree

    nx, ny, nz = g.shape   # libigl: grid points in x-fastest order
    gi, gj, gk = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    grid = np.stack([a.ravel(order="F") for a in (gi, gj, gk)], axis=1) * g.spacing + g.origin
    igl_v, igl_f, _ = igl.marching_cubes(g.volume.ravel(order="F"), grid, nx, ny, nz, g.iso)
    igl_v = np.asarray(igl_v, dtype=np.float64)
    igl_f = np.asarray(igl_f, dtype=np.int64)
    igl_compared = igl_v[~_at_points(igl_v, g.origin, g.spacing, 1e-7)] if g.nudged.any() else igl_v
    results = [_result("edge vertex positions", "libigl marching_cubes",
                       _set_deviation(g.compared, igl_compared) / g.scale, VERTEX_TOLERANCE, g.vertex_note)]
    # libigl keeps a vertex per edge even where several edges end on one grid point (a value at
    # iso, or within rounding of it), and so makes zero-area triangles there; meshtool welds those
    # vertices. Put libigl's triangles on meshtool's vertices (nearest) and drop the collapsed ones.
    if len(g.ours_v) and len(igl_f):
        _, match = cKDTree(g.ours_v).query(igl_v)
        mapped = match[igl_f]
        a, b, c = mapped.T
        mapped = mapped[(a != b) & (b != c) & (c != a)]
    else:
        mapped = np.zeros((0, 3), dtype=np.int64)
    count_note = f"{len(g.ours_f)} vs {len(mapped)}"
    if len(mapped) != len(igl_f):
        count_note += (f"; libigl's {len(igl_f) - len(mapped)} triangles collapsed on grid points at iso "
                       "not counted")
    if len(g.special):
        count_note += (f"; {len(g.amb)} cells with an ambiguous face and {len(g.tie)} cells at grid points "
                       "exactly at iso may differ (allowance 12 each)")
    results.append(_result("triangle count", "libigl marching_cubes", abs(len(g.ours_f) - len(mapped)),
                           12 * len(g.special), count_note))
    if not g.nudged.any() and g.n_centre == 0 and len(g.ours_f):
        ours_set = _rotated_set(g.ours_f[g.not_special(g.ours_v, g.ours_f)])
        igl_set = _rotated_set(mapped[g.not_special(g.ours_v, mapped)])
        tri_note = "deviation: triangles found in only one of the two"
        if len(g.special):
            tri_note += f"; those in the {len(g.special)} cells above not compared"
        results.append(_result("oriented triangles", "libigl marching_cubes", len(ours_set ^ igl_set), 0,
                               tri_note))
    return results, igl_v, igl_f


def _rotated_set(triangles):
    """The triangles as a set of tuples, each rotated to start at its smallest vertex."""
    return {tuple(np.roll(t, -int(np.argmin(t)))) for t in triangles}


def _vtk_and_skimage(g):
    """(VTK vertex result, [(name, V, F, volume in absolute value, tolerance, note)])."""
    import pyvista as pv
    from skimage import measure

    image = pv.ImageData(dimensions=g.shape, spacing=tuple(g.spacing), origin=tuple(g.origin))
    image.point_data["values"] = g.volume.ravel(order="F")
    contour = image.contour([g.iso], scalars="values", method="flying_edges")
    vtk_v = np.asarray(contour.points, dtype=np.float64)
    vtk_f = (contour.faces.reshape(-1, 4)[:, 1:].astype(np.int64) if contour.n_cells
             else np.zeros((0, 3), np.int64))
    theirs = vtk_v[~_at_points(vtk_v, g.origin, g.spacing)] if g.nudged.any() else vtk_v
    vertex_result = _result("vertex positions", "VTK flying edges (float32 points)",
                            _set_deviation(g.compared, theirs) / g.scale, 1e-6, g.vertex_note)
    references = [("VTK flying edges", vtk_v, vtk_f, True, RELATIVE_TOLERANCE,
                   "float32 points, faces toward decreasing values (volume in absolute value)")]
    if min(g.shape) >= 2:
        sk_v, sk_f, _, _ = measure.marching_cubes(g.volume, g.iso, spacing=tuple(g.spacing), method="lewiner")
        sk_v = np.asarray(sk_v, dtype=np.float64) + g.origin
        references.append(("scikit-image marching_cubes (lewiner)", sk_v, np.asarray(sk_f, np.int64), True,
                           SKIMAGE_TOLERANCE, "other quad diagonals, float32 vertices"))
    return vertex_result, references


def _area_volume_results(g, references):
    """Surface area and (when both are closed) enclosed volume against each reference."""
    results = []
    cell_volume = float(np.prod(g.spacing))
    for name, rv, rf, absolute, tol, why in references:
        area, vol = _area_volume(rv, rf)
        extra_area = (_area_in_cells(g.ours_v, g.ours_f, g.special, g.origin, g.spacing, g.shape)
                      + _area_in_cells(rv, rf, g.special, g.origin, g.spacing, g.shape))
        notes = [why] if why else []
        if len(g.special):
            notes.append(f"{len(g.amb)} ambiguous cells and {len(g.tie)} cells at exact-iso points "
                         "allowed for")
        rel = abs(area - g.ours_area) / max(g.ours_area, 1e-300)
        results.append(_result("surface area", name, rel, tol + extra_area / max(g.ours_area, 1e-300),
                               "; ".join(notes)))
        if g.ours_closed and closed_triangles(rf):
            theirs = abs(vol) if absolute else vol
            mine = abs(g.ours_volume) if absolute else g.ours_volume
            rel = abs(theirs - mine) / max(abs(mine), 1e-300)
            results.append(_result("enclosed volume", name, rel,
                                   tol + len(g.special) * cell_volume / max(abs(mine), 1e-300),
                                   "; ".join(notes)))
    return results


def _at_points(v, origin, spacing, tolerance=1e-6):
    u = (v - origin) / spacing
    return (np.abs(u - np.round(u)) < tolerance).all(axis=1)


def crosscheck_implicit(expr, volume, spacing, origin, iso, mesh, samples=2000):
    """The field meshtool sampled (volume (nx, ny, nz), at origin + (i, j, k) * spacing) against
    an independent evaluator of the formula (refs.expr, Python's ast and the math module) at
    `samples` grid points, then crosscheck_marching on that field."""
    volume = np.asarray(volume, dtype=np.float64)
    spacing = np.asarray(spacing, dtype=np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    reference_at = reference_function(expr)
    rng = np.random.default_rng(0)
    pick = rng.integers(0, volume.size, min(samples, volume.size))
    index = np.stack(np.unravel_index(pick, volume.shape), axis=1)
    points = origin + index * spacing
    reference = np.array([reference_at(*p) for p in points.tolist()])
    ours = volume[tuple(index.T)]
    scale = np.maximum(1.0, np.abs(reference))
    deviation = float(np.max(np.abs(ours - reference) / scale)) if len(pick) else 0.0
    results = [_result("field values", f"a scalar interpreter (Python ast, math module) at {len(pick)} "
                       "grid points", deviation, 1e-12)]
    return results + crosscheck_marching(volume, iso, spacing, origin, mesh)


def crosscheck_squares(image, iso, spacing, origin, mesh):
    from skimage import measure

    image = np.asarray(image, dtype=np.float64)
    spacing = np.asarray(spacing, dtype=np.float64)[:2]
    origin = np.asarray(origin, dtype=np.float64)
    origin2 = origin[:2]
    contours = measure.find_contours(image, float(iso))
    pts = [c * spacing + origin2 for c in contours]
    theirs = np.concatenate(pts) if pts else np.zeros((0, 2))
    ours = mesh.positions[:, :2]
    scale = max(1.0, float(np.abs(ours).max()) if len(ours) else 1.0)
    # saddle cells: the two libraries may connect them differently
    inside = image < iso
    s00, s10, s01, s11 = inside[:-1, :-1], inside[1:, :-1], inside[:-1, 1:], inside[1:, 1:]
    saddles = int(((s00 == s11) & (s10 == s01) & (s00 != s10)).sum())
    ours_len = 0.0
    closed = 0
    for k in range(mesh.n_lines):
        idx = mesh.line_position[mesh.line_start[k]: mesh.line_start[k + 1]]
        p = mesh.positions[idx, :2]
        ours_len += float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        closed += int(idx[0] == idx[-1])
    their_len = sum(float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in pts)
    their_closed = sum(int(np.array_equal(p[0], p[-1])) for p in pts)
    cell_diag = float(np.hypot(*spacing))
    results = [
        _result("vertex positions", "scikit-image find_contours", _set_deviation(ours, theirs) / scale,
                VERTEX_TOLERANCE),
        _result("total line length (relative)", "scikit-image find_contours",
                abs(ours_len - their_len) / max(ours_len, 1e-300),
                RELATIVE_TOLERANCE + 2 * saddles * cell_diag / max(ours_len, 1e-300),
                f"{saddles} saddle cells allowed for" if saddles else ""),
        _result("lines", "scikit-image find_contours", abs(mesh.n_lines - len(pts)), 2 * saddles,
                f"{mesh.n_lines} ({closed} closed) vs {len(pts)} ({their_closed} closed)"),
    ]
    return results
