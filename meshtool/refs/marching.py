"""Reference checks for `contour --crosscheck` and `implicit --crosscheck`.

    crosscheck_marching(volume, iso, spacing, origin, mesh) -> list of crosscheck result dicts
        against libigl's marching_cubes, scikit-image's measure.marching_cubes (Lewiner) and VTK's
        flying edges (pyvista contour)
    crosscheck_squares(image, iso, spacing, origin, mesh) -> list of result dicts
        against scikit-image's measure.find_contours
    crosscheck_implicit(expr, bounds, shape, iso, mesh) -> list
        the compiled formula against a scalar interpreter of its parse tree (math module) at
        2000 grid points, then the grid sampled whole and crosscheck_marching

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


def _closed(triangles) -> bool:
    if len(triangles) == 0:
        return False
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return bool((counts == 2).all())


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
    import igl
    import pyvista as pv
    from skimage import measure

    volume = np.asarray(volume, dtype=np.float64)
    spacing = np.asarray(spacing, dtype=np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    shape = volume.shape
    ours_v, ours_f = mesh.positions, mesh.triangles()
    scale = max(1.0, float(np.abs(ours_v).max()) if len(ours_v) else 1.0)
    ours_area, ours_volume = _area_volume(ours_v, ours_f)
    ours_closed = _closed(ours_f)
    amb = ambiguous_cells(volume, iso)
    # libigl counts a value equal to iso as inside, meshtool (and VTK) as outside: the cells
    # around such grid points may be triangulated differently (the vertices coincide either way)
    tie = exact_cells(volume, iso)
    special = np.unique(np.concatenate([amb, tie]), axis=0) if len(tie) else amb
    cell_volume = float(np.prod(spacing))
    results = []

    on_edge, nudged = _edge_vertex_classes(ours_v, origin, spacing)
    n_centre = int((~on_edge).sum())
    compared = ours_v[on_edge & ~nudged]

    # ---- libigl: grid points in x-fastest order
    nx, ny, nz = shape
    gi, gj, gk = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    grid = np.stack([g.ravel(order="F") for g in (gi, gj, gk)], axis=1) * spacing + origin
    igl_v, igl_f, _ = igl.marching_cubes(volume.ravel(order="F"), grid, nx, ny, nz, float(iso))
    igl_v = np.asarray(igl_v, dtype=np.float64)
    igl_f = np.asarray(igl_f, dtype=np.int64)
    igl_u = (igl_v - origin) / spacing
    igl_at_point = (np.abs(igl_u - np.round(igl_u)) < 1e-7).all(axis=1)
    igl_compared = igl_v[~igl_at_point] if nudged.any() else igl_v
    note = []
    if n_centre:
        note.append(f"{n_centre} extra cell vertices of decider-resolved cells not compared")
    if nudged.any():
        note.append(f"{int(nudged.sum())} vertices nudged off grid points not compared")
    results.append(_result("edge vertex positions", "libigl marching_cubes",
                           _set_deviation(compared, igl_compared) / scale, VERTEX_TOLERANCE, "; ".join(note)))
    # libigl keeps a vertex per edge even where several edges end on one grid point (a value at
    # iso, or within rounding of it), and so makes zero-area triangles there; meshtool welds those
    # vertices. Put libigl's triangles on meshtool's vertices (nearest) and drop the collapsed ones.
    from scipy.spatial import cKDTree

    if len(ours_v) and len(igl_f):
        _, match = cKDTree(ours_v).query(igl_v)
        mapped = match[igl_f]
        a, b, c = mapped.T
        mapped = mapped[(a != b) & (b != c) & (c != a)]
    else:
        mapped = np.zeros((0, 3), dtype=np.int64)
    count_note = f"{len(ours_f)} vs {len(mapped)}"
    if len(mapped) != len(igl_f):
        count_note += (f"; libigl's {len(igl_f) - len(mapped)} triangles collapsed on grid points at iso "
                       "not counted")
    if len(special):
        count_note += (f"; {len(amb)} cells with an ambiguous face and {len(tie)} cells at grid points "
                       "exactly at iso may differ (allowance 12 each)")
    results.append(_result("triangle count", "libigl marching_cubes", abs(len(ours_f) - len(mapped)),
                           12 * len(special), count_note))
    if not nudged.any() and n_centre == 0 and len(ours_f):
        outside_special = _not_in_cells(ours_v, ours_f, special, origin, spacing, shape)
        ours_set = {tuple(np.roll(t, -int(np.argmin(t)))) for t in ours_f[outside_special]}
        outside_special = _not_in_cells(ours_v, mapped, special, origin, spacing, shape)
        igl_set = {tuple(np.roll(t, -int(np.argmin(t)))) for t in mapped[outside_special]}
        tri_note = "deviation: triangles found in only one of the two"
        if len(special):
            tri_note += f"; those in the {len(special)} cells above not compared"
        results.append(_result("oriented triangles", "libigl marching_cubes", len(ours_set ^ igl_set), 0,
                               tri_note))

    # ---- area and volume: libigl, VTK flying edges, scikit-image
    references = [("libigl marching_cubes", igl_v, igl_f, False, RELATIVE_TOLERANCE, "")]
    image = pv.ImageData(dimensions=shape, spacing=tuple(spacing), origin=tuple(origin))
    image.point_data["values"] = volume.ravel(order="F")
    contour = image.contour([float(iso)], scalars="values", method="flying_edges")
    vtk_v = np.asarray(contour.points, dtype=np.float64)
    vtk_f = (contour.faces.reshape(-1, 4)[:, 1:].astype(np.int64) if contour.n_cells
             else np.zeros((0, 3), np.int64))
    results.append(_result("vertex positions", "VTK flying edges (float32 points)",
                           _set_deviation(compared, vtk_v[~_at_points(vtk_v, origin, spacing)]
                                          if nudged.any() else vtk_v) / scale,
                           1e-6, "; ".join(note)))
    references.append(("VTK flying edges", vtk_v, vtk_f, True, RELATIVE_TOLERANCE,
                       "float32 points, faces toward decreasing values (volume in absolute value)"))
    if min(shape) >= 2:
        sk_v, sk_f, _, _ = measure.marching_cubes(volume, float(iso), spacing=tuple(spacing),
                                                  method="lewiner")
        sk_v = np.asarray(sk_v, dtype=np.float64) + origin
        references.append(("scikit-image marching_cubes (lewiner)", sk_v, np.asarray(sk_f, np.int64), True,
                           SKIMAGE_TOLERANCE, "other quad diagonals, float32 vertices"))
    for name, rv, rf, absolute, tol, why in references:
        area, vol = _area_volume(rv, rf)
        extra_area = (_area_in_cells(ours_v, ours_f, special, origin, spacing, shape)
                      + _area_in_cells(rv, rf, special, origin, spacing, shape))
        notes = [why] if why else []
        if len(special):
            notes.append(f"{len(amb)} ambiguous cells and {len(tie)} cells at exact-iso points allowed for")
        rel = abs(area - ours_area) / max(ours_area, 1e-300)
        results.append(_result("surface area", name, rel, tol + extra_area / max(ours_area, 1e-300),
                               "; ".join(notes)))
        if ours_closed and _closed(rf):
            theirs = abs(vol) if absolute else vol
            mine = abs(ours_volume) if absolute else ours_volume
            rel = abs(theirs - mine) / max(abs(mine), 1e-300)
            results.append(_result("enclosed volume", name, rel,
                                   tol + len(special) * cell_volume / max(abs(mine), 1e-300),
                                   "; ".join(notes)))
    if not ours_closed:
        results[-1]["note"] = (results[-1]["note"] + "; " if results[-1]["note"] else "") + \
            "surface open at the grid's border: volumes not compared"
    return results


def _at_points(v, origin, spacing):
    u = (v - origin) / spacing
    return (np.abs(u - np.round(u)) < 1e-6).all(axis=1)


_SHAPE_PARAMETERS = {"sphere": 1, "box": 3, "torus": 2, "cylinder": 2}


def scalar_value(node, x, y, z):
    """The parse tree's value at one point, by a plain interpreter over Python floats and the math
    module: written apart from ops/expr.py's numpy compilation (no constant folding, no fast paths,
    its own shape formulas), so that the two agree only if both are right."""
    import math

    def ev(n):
        return scalar_value(n, x, y, z)

    if node.kind == "num":
        return float(node.value)
    if node.kind == "var":
        return {"x": x, "y": y, "z": z}[node.name]
    if node.kind == "neg":
        return -ev(node.args[0])
    if node.kind in ("add", "mul"):
        out = ev(node.args[0])
        for op, arg in zip(node.name, node.args[1:], strict=True):
            v = ev(arg)
            if op == "+":
                out += v
            elif op == "-":
                out -= v
            elif op == "*":
                out *= v
            else:
                out = _divide(out, v)
        return out
    if node.kind == "^":
        return _power(ev(node.args[0]), ev(node.args[1]))
    a = [ev(n) for n in node.args]
    name = node.name
    if name in _SHAPE_PARAMETERS:
        params, centre = a, (0.0, 0.0, 0.0)
        if len(a) == _SHAPE_PARAMETERS[name] + 3:
            centre, params = a[:3], a[3:]
        px, py, pz = x - centre[0], y - centre[1], z - centre[2]
        if name == "sphere":
            return math.sqrt(px * px + py * py + pz * pz) - params[0]
        if name == "torus":
            return math.hypot(math.hypot(px, py) - params[0], pz) - params[1]
        if name == "box":
            q = [abs(px) - params[0], abs(py) - params[1], abs(pz) - params[2]]
            return math.sqrt(sum(max(c, 0.0) ** 2 for c in q)) + min(max(q), 0.0)
        qr, qz = math.hypot(px, py) - params[0], abs(pz) - params[1]   # cylinder
        return math.hypot(max(qr, 0.0), max(qz, 0.0)) + min(max(qr, qz), 0.0)
    if name in ("smooth_union", "smin", "smooth_intersection", "smax"):
        sign = 1.0 if name in ("smooth_union", "smin") else -1.0
        p, q, k = sign * a[0], sign * a[1], max(a[2], 1e-300)
        h = min(max(0.5 + 0.5 * (q - p) / k, 0.0), 1.0)
        return sign * (q * (1 - h) + p * h - k * h * (1 - h))
    one = {"abs": abs, "sqrt": lambda v: math.sqrt(v) if v >= 0 else math.nan,
           "exp": lambda v: math.exp(v) if v < 709.0 else math.inf,
           "log": lambda v: math.log(v) if v > 0 else (-math.inf if v == 0 else math.nan),
           "sin": math.sin, "cos": math.cos, "tan": math.tan, "floor": math.floor}
    if name in one:
        return float(one[name](a[0]))
    if name == "atan2":
        return math.atan2(a[0], a[1])
    if name == "min":
        return min(a)
    if name == "max":
        return max(a)
    if name == "clamp":
        return min(max(a[0], a[1]), a[2])
    raise ValueError(f"unknown function {name}")


def _divide(a, b):
    import math

    if b == 0:
        return math.nan if a == 0 or a != a else math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def _power(a, b):
    import math

    try:
        r = a ** b
    except OverflowError:
        return math.inf
    except ZeroDivisionError:
        return math.inf
    return math.nan if isinstance(r, complex) else float(r)


def crosscheck_implicit(expr, bounds, shape, iso, mesh, max_points=300 ** 3, samples=2000):
    from ..errors import InputError
    from ..ops.expr import compile_expression

    shape = tuple(int(n) for n in shape)
    if np.prod(shape) > max_points:
        raise InputError(f"--crosscheck samples the whole grid; {shape[0]}x{shape[1]}x{shape[2]} is more "
                         f"than {max_points:,} points")
    b = np.asarray(bounds, dtype=np.float64)
    spacing = (b[3:] - b[:3]) / (np.array(shape) - 1)
    axes = [b[d] + np.arange(shape[d]) * spacing[d] for d in range(3)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    expression = compile_expression(expr)
    volume = np.ascontiguousarray(expression.evaluate(x, y, z))
    # the compiled formula against a plain scalar interpreter of the same parse tree
    rng = np.random.default_rng(0)
    pick = rng.integers(0, volume.size, min(samples, volume.size))
    i, j, k = np.unravel_index(pick, volume.shape)
    reference = np.array([scalar_value(expression.tree, float(axes[0][a]), float(axes[1][c]),
                                       float(axes[2][d])) for a, c, d in zip(i, j, k, strict=True)])
    ours = volume[i, j, k]
    scale = np.maximum(1.0, np.abs(reference))
    deviation = float(np.max(np.abs(ours - reference) / scale)) if len(pick) else 0.0
    results = [_result("field values", f"a scalar interpreter (math module) at {len(pick)} grid points",
                       deviation, 1e-12)]
    return results + crosscheck_marching(volume, iso, spacing, b[:3], mesh)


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
