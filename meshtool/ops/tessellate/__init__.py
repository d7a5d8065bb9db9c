"""tessellate: the free-form curves and surfaces of a mesh (mesh.freeform) as polylines and
triangles; everything else passes through unchanged.

    tessellate(mesh, tolerance=None, steps=None) -> (Mesh, report)
    evaluate(mesh, element, u, v=None) -> (points (A, 3), du (A, 3)[, dv (A, 3)])
        a curve (curv, cdc) at parameters u, a surface at (u[a], v[a]): the points and first
        partial derivatives (of the rational form, by the quotient rule)
        mesh       a Mesh; mesh.freeform None: the mesh comes back as it is
        tolerance  the largest chordal deviation (distance of the true curve or surface from the
                   polyline or triangles), for elements without ctech / stech of their own
        steps      else: intervals per polynomial span (default 8)
        Mesh       the polygonal content as it was (positions, faces, lines, points, names, in
                   order) and after it: each curv as an 'l' polyline, each surf (and superseded
                   bzp/bsp/cdp patch) as triangles with per-corner texture coordinates (from its vt
                   control points, else its (u, v) parameters) and analytic unit normals
                   (Su x Sv: the front of the surface); their o/g/usemtl/s as the element had
                   them; freeform None (curv2 are trimming curves in parameter space: not drawn)
        report     {"curves", "surfaces", "trimmed", "joined" ('con' joins made), "line_segments",
                    "triangles", "vertices", "degenerate_dropped",
                    "grids": [[nu, nv] per surface tessellated on a grid]}

The new points are merged where they are equal (sides shared by neighbouring patches are computed
once, in a canonical order: basis-free bitwise equality), so patches that close, weld closed.
Neighbours' grid counts along a shared side are made equal (the larger), so no side has a
T-junction. Surfaces joined by 'con' share their samples along the join and its points
(joins.py), whatever their control points. ops.tessellate.sampling says how the resolution is
chosen, trim.py how trimmed (and joined, and stech cparmb) surfaces are cut in their domain.
"""

from __future__ import annotations

import numpy as np

from ...core.rows import unique_rows
from ...errors import InputError, UsageError
from ...mesh import Mesh
from .basis import curve_points, project
from .elements import curve_of, surface_of
from .joins import join_plans
from .pieces import domain_piece, grid_parameters, grid_piece, side_keys
from .sampling import (
    DEFAULT_STEPS,
    NotFinite,
    Resolution,
    TooFine,
    curve_parameters,
    grid_errors,
    surface_counts,
)
from .trim import Plan


def tessellate(mesh: Mesh, tolerance: float | None = None, steps: int | None = None):
    if tolerance is not None and not tolerance > 0:
        raise UsageError(f"tolerance must be positive, is {tolerance}")
    if steps is not None and steps < 1:
        raise UsageError(f"steps must be at least 1, is {steps}")
    report = {"curves": 0, "surfaces": 0, "trimmed": 0, "joined": 0, "line_segments": 0,
              "triangles": 0, "vertices": 0, "degenerate_dropped": 0, "grids": []}
    ff = mesh.freeform
    if ff is None:
        return mesh, report
    resolution = Resolution(tolerance, steps)
    curves, surfaces = [], []
    for e in ff.elements:
        if e.kind in ("curv", "cdc"):
            curves.append((e, curve_of(mesh, e)))
        elif e.is_surface:
            surfaces.append((e, surface_of(mesh, e)))
    polylines = [(e, _located(e, _polyline, c, e.attributes.ctech, resolution)) for e, c in curves]
    pieces = _surface_pieces(mesh, surfaces, resolution, report)
    out = _assemble(mesh, polylines, pieces, report)
    report["curves"], report["surfaces"] = len(curves), len(surfaces)
    return out, report


def evaluate(mesh: Mesh, element, u, v=None):
    from .basis import surface_points
    if element.is_surface:
        s = surface_of(mesh, element)
        return project(*surface_points(s.du, s.dv, s.control_h, u, v))
    c = curve_of(mesh, element)
    return project(*curve_points(c.direction, c.control_h, u))


def _located(e, call, *args):
    """call(*args), a resolution too fine for the limits (or points that are not finite) an
    InputError located at element e; a result with points that are not finite too."""
    kind = getattr(e, "kind", "con")
    where = f"'{kind}'" + (f" (line {e.line})" if getattr(e, "line", None) else "")
    try:
        result = call(*args)
    except TooFine as exc:
        raise InputError(f"{where}: {exc}: ask for a coarser resolution (a larger --tolerance, "
                         "fewer --steps, or the element's own ctech/stech)") from None
    except NotFinite as exc:
        raise InputError(f"{where}: {exc}") from None
    points = getattr(result, "points", result)
    if isinstance(points, np.ndarray) and not np.isfinite(points).all():
        raise InputError(f"{where}: evaluates to points that are not finite numbers (a weight or "
                         "basis sum of zero, or coordinates that overflow)")
    return result


def _polyline(curve, technique, resolution):
    t = curve_parameters(curve, technique, resolution)
    h, _ = curve_points(curve.direction, curve.control_h, t, derivative=False)
    return project(h)[0]


def _in_domain(e) -> bool:
    """Whether a surface is cut in its parameter domain (trim.py) rather than on a grid."""
    stech = e.attributes.stech
    return any(lp.kind in ("trim", "hole") for lp in e.loops) or (
        stech is not None and stech[0] == "cparmb")


def _plan(e, s, nu, nv, resolution) -> Plan:
    """How a surface cut in its domain is sampled (trim.Plan). stech cparmb uvres: each boundary
    piece (trimming curve, or side) uvres x its degree intervals per span (more where an edge
    would be longer than the spacing cparma uvres uvres has), the inside refined to that spacing;
    a step count: that many per span on the boundary, refined to the grid's own deviation; a
    tolerance (or another stech): adaptive, to the tolerance (or the deviation of the grid the
    technique gives)."""
    stech = e.attributes.stech
    p, q = s.du.degree, s.dv.degree
    size = max(float(np.abs(s.control_h[..., :3] / s.control_h[..., 3:]).max()), 1e-300)
    grid_limit = max(max(grid_errors(s, nu, nv)), 1e-12 * size)
    if stech is not None and stech[0] == "cparmb":
        s0, s1, t0, t1 = s.range
        hu = np.diff(s.du.breaks(s0, s1)).min() / max(1, round(stech[1] * p))
        hv = np.diff(s.dv.breaks(t0, t1)).min() / max(1, round(stech[1] * q))
        return Plan(grid_limit, edge=(hu, hv), per_degree=stech[1])
    if stech is None and resolution.tolerance is not None:
        return Plan(resolution.tolerance)
    if stech is None:
        return Plan(grid_limit, count=resolution.steps or DEFAULT_STEPS)
    return Plan(grid_limit)


def _surface_pieces(mesh, surfaces, resolution, report):
    counts = {id(e): list(_located(e, surface_counts, s, e.attributes.stech, resolution))
              for e, s in surfaces}
    ff = mesh.freeform
    surf = ff.of_kind("surf")
    joined = {id(surf[i]) for c in ff.connections for i in (c.surf_1, c.surf_2)}
    _share_counts([(e, s) for e, s in surfaces if not _in_domain(e)], counts)
    plans = {id(e): _plan(e, s, *counts[id(e)], resolution) for e, s in surfaces
             if _in_domain(e) or id(e) in joined}   # (a grid needs none)
    for e, s in surfaces:
        if id(e) in plans:   # the grid whose cells a domain keeps (a join its grid cannot take
            plan = plans[id(e)]   # included), and that an untrimmed one's joins are stitched to
            plan.cells = grid_parameters(s, *counts[id(e)])
            plan.grid = None if _in_domain(e) else plan.cells
    pinned, report["joined"] = _located(ff.connections[0], join_plans, mesh, surfaces, plans) \
        if joined else ({}, 0)
    pieces = []
    for e, s in surfaces:
        nu, nv = counts[id(e)]
        piece = None
        if not _in_domain(e):   # on its grid, a join's points stitched to it along its sides
            plan = plans.get(id(e))
            piece = _located(e, grid_piece, s, nu, nv, plan.sides if plan else (),
                             pinned.get(id(e)), plan.limit if plan and plan.count is None else None)
        if piece is None:
            piece = _located(e, domain_piece, mesh, e, s, plans[id(e)], pinned.get(id(e)))
            report["trimmed"] += any(lp.kind in ("trim", "hole") for lp in e.loops)
        else:
            report["grids"].append([nu, nv])
        pieces.append((e, piece))
    return pieces


def _share_counts(plain, counts):
    """Neighbours sharing a clamped side get the same count along it (the larger), through chains
    of neighbours (union-find over each surface's u and v counts)."""
    parent: dict = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    owner: dict = {}
    for e, s in plain:
        for k, key in enumerate(side_keys(s)):
            if key is None:
                continue
            slot = (id(e), 0 if k in (0, 2) else 1)
            if key in owner:
                parent[find(slot)] = find(owner[key])
            else:
                owner[key] = slot
    best: dict = {}
    for e, _ in plain:
        for d in (0, 1):
            root = find((id(e), d))
            best[root] = max(best.get(root, 0), counts[id(e)][d])
    for e, _ in plain:
        for d in (0, 1):
            counts[id(e)][d] = best[find((id(e), d))]


def _assemble(mesh: Mesh, polylines, pieces, report) -> Mesh:
    nv0, nt0, nn0 = len(mesh.positions), len(mesh.texcoords), len(mesh.normals)
    new_points = [p for _, p in polylines] + [pc.points for _, pc in pieces]
    allpts = np.concatenate(new_points) if new_points else np.zeros((0, 3))
    inverse, first = unique_rows(allpts) if len(allpts) else (np.zeros(0, np.int64),
                                                              np.zeros(0, np.int64))
    positions = np.concatenate([mesh.positions, allpts[first]])
    pos_index = inverse.astype(np.int64) + nv0
    report["vertices"] = len(first)
    # polylines
    line_lists, line_states, offset = [], [], 0
    for e, pts in polylines:
        idx = pos_index[offset:offset + len(pts)]
        offset += len(pts)
        keep = np.ones(len(idx), dtype=bool)
        keep[1:] = idx[1:] != idx[:-1]
        idx = idx[keep]
        if len(idx) >= 2:
            line_lists.append(idx)
            line_states.append((e.object, e.group, e.material))
            report["line_segments"] += len(idx) - 1
    # triangles
    normals = [pc.normals for _, pc in pieces]
    texcoords = [pc.texcoords for _, pc in pieces]
    allnormals = np.concatenate(normals) if normals else np.zeros((0, 3))
    alltex = np.concatenate(texcoords) if texcoords else np.zeros((0, 2))
    n_inv, n_first = unique_rows(allnormals) if len(allnormals) else (np.zeros(0, np.int64),) * 2
    t_inv, t_first = unique_rows(alltex) if len(alltex) else (np.zeros(0, np.int64),) * 2
    corners_p, corners_t, corners_n, face_states = [], [], [], []
    vert = 0
    for e, pc in pieces:
        tri = pc.triangles + vert
        p = pos_index[offset + tri]
        ok = (p[:, 0] != p[:, 1]) & (p[:, 1] != p[:, 2]) & (p[:, 0] != p[:, 2])
        report["degenerate_dropped"] += int((~ok).sum())
        tri, p = tri[ok], p[ok]
        corners_p.append(p.ravel())
        corners_t.append(t_inv[tri].ravel() + nt0)
        corners_n.append(n_inv[tri].ravel() + nn0)
        face_states.append(np.repeat([[e.object, e.group, e.material, e.smoothing]], len(tri), 0))
        vert += len(pc.points)
    return _with_elements(mesh, positions, alltex[t_first], allnormals[n_first], corners_p,
                          corners_t, corners_n, face_states, line_lists, line_states, report)


def _with_elements(mesh, positions, tex, nrm, cp, ct, cn, states, lines, line_states, report):
    n_new = sum(len(c) for c in cp) // 3
    report["triangles"] = n_new
    width = mesh.texcoords.shape[1]
    if tex.shape[1] < width:
        tex = np.column_stack([tex, np.zeros((len(tex), width - tex.shape[1]))])
    cat = np.concatenate
    i64 = np.int64
    face_start = cat([mesh.face_start, mesh.face_start[-1] + 3 * np.arange(1, n_new + 1, dtype=i64)])
    st = cat(states).astype(np.int32) if states else np.zeros((0, 4), np.int32)
    line_len = np.array([len(x) for x in lines], dtype=i64)
    line_start = cat([mesh.line_start, mesh.line_start[-1] + np.cumsum(line_len)])
    ls = np.array(line_states, dtype=np.int32).reshape(-1, 3)
    nlc = int(line_len.sum())
    return mesh.replace(
        positions=positions,
        position_w=None if mesh.position_w is None else cat(
            [mesh.position_w, np.ones(len(positions) - len(mesh.positions))]),
        colors=None if mesh.colors is None else cat(
            [mesh.colors, np.ones((len(positions) - len(mesh.positions), 3))]),
        texcoords=cat([mesh.texcoords, tex]), normals=cat([mesh.normals, nrm]),
        face_start=face_start,
        corner_position=cat([mesh.corner_position, *cp]).astype(i64),
        corner_texcoord=cat([mesh.corner_texcoord, *ct]).astype(i64),
        corner_normal=cat([mesh.corner_normal, *cn]).astype(i64),
        face_object=cat([mesh.face_object, st[:, 0]]), face_group=cat([mesh.face_group, st[:, 1]]),
        face_material=cat([mesh.face_material, st[:, 2]]),
        face_smoothing=cat([mesh.face_smoothing, st[:, 3]]),
        line_start=line_start,
        line_position=cat([mesh.line_position, *lines]).astype(i64),
        line_texcoord=cat([mesh.line_texcoord, np.full(nlc, -1, i64)]),
        line_object=cat([mesh.line_object, ls[:, 0]]), line_group=cat([mesh.line_group, ls[:, 1]]),
        line_material=cat([mesh.line_material, ls[:, 2]]),
        freeform=None)
