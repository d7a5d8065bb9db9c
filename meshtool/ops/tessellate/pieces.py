"""The triangles of one surface and the polyline of one curve, before they join the mesh.

    Piece           points (n, 3), normals (n, 3), texcoords (n, 2), triangles (t, 3) local
    grid_piece(surface, nu, nv, sides=(), pinned=None, limit=None) -> Piece | None
                                             an untrimmed surface on its per-span grid, its clamped
                                             sides evaluated as the curves of their boundary rows in
                                             one canonical order (so neighbours that share a side
                                             get bit-identical points there); sides: a 'con'
                                             join's points in place of the grid's own along a side,
                                             stitched to the grid (stitch.py)
    domain_piece(mesh, element, surface, plan, pinned) -> Piece   a surface cut in its parameter
                                             domain: trimmed, stech cparmb, or joined by 'con'
                                             where its grid cannot take the join (trim.py's Plan)
    grid_parameters(surface, nu, nv) -> (us, vs)   the grid's parameters
    side_keys(surface) -> [bytes | None] * 4  what identifies each clamped side (bottom, right,
                                             top, left): its boundary control points, canonical order
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .basis import curve_points, grid_points, project, surface_map, surface_points
from .clip import clipped
from .refine import refine_edges, refine_triangles
from .sampling import span_parameters
from .stitch import cells, grid_uv, stitched_grid
from .trim import boundary_edges, regions, triangulate_region


@dataclass
class Piece:
    points: np.ndarray
    normals: np.ndarray
    texcoords: np.ndarray
    triangles: np.ndarray


def _side_rows(surface):
    """(controls (m, 4), direction, lo, hi) of the four sides: bottom, right, top, left."""
    h = surface.control_h
    s0, s1, t0, t1 = surface.range
    return [(h[0], surface.du, s0, s1), (h[:, -1], surface.dv, t0, t1),
            (h[-1], surface.du, s0, s1), (h[:, 0], surface.dv, t0, t1)]


def _canonical(rows: np.ndarray) -> tuple[np.ndarray, bool]:
    """rows or rows reversed, whichever sorts first (bytes), and whether it was reversed."""
    fwd = np.ascontiguousarray(rows)
    rev = np.ascontiguousarray(rows[::-1])
    return (rev, True) if rev.tobytes() < fwd.tobytes() else (fwd, False)


def side_keys(surface) -> list:
    keys = []
    for k, (rows, d, lo, hi) in enumerate(_side_rows(surface)):
        if not surface.clamped[k]:
            keys.append(None)
            continue
        canon, _ = _canonical(rows)
        keys.append(canon.tobytes() + d.parm.tobytes() + np.array([d.degree, lo, hi]).tobytes())
    return keys


def _normals(surface, u, v, pu, pv):
    """Unit normals Su x Sv; where they vanish (a pole, a collapsed side, a fold) the normal a
    little way into the surface (1e-6, then 1e-3, then 0.1 of the way to its centre), and where
    the surface has none that near either (it is a curve or a point there) the normal of the
    plane its control points lie closest to."""
    n = np.cross(pu, pv)
    length = np.linalg.norm(n, axis=-1)
    scale = max(float(np.abs(surface.control_h[..., :3]).max()), 1e-300)
    floor = 1e-10 * scale * scale
    s0, s1, t0, t1 = surface.range
    for step in (1e-6, 1e-3, 0.1):
        weak = ~(length > floor)
        if not weak.any():
            break
        uu = u[weak] + step * ((s0 + s1) / 2 - u[weak])
        vv = v[weak] + step * ((t0 + t1) / 2 - v[weak])
        h, hu, hv = surface_points(surface.du, surface.dv, surface.control_h, uu, vv)
        _, qu, qv = project(h, hu, hv)
        n[weak] = np.cross(qu, qv)
        length = np.linalg.norm(n, axis=-1)
    weak = ~(length > 0) | ~np.isfinite(length)
    if weak.any():
        pts = surface.control_h[..., :3] / surface.control_h[..., 3:]
        pts = pts.reshape(-1, 3) - pts.reshape(-1, 3).mean(axis=0)
        n[weak] = np.linalg.svd(pts, full_matrices=True)[2][-1]
        length = np.linalg.norm(n, axis=-1)
    return n / length[..., None]


def _texcoords(surface, u, v):
    if surface.texture is None:
        return np.column_stack([u, v])
    t = surface.texture
    th = np.concatenate([t, np.ones((*t.shape[:2], 1))], axis=-1)
    h, _, _ = surface_points(surface.du, surface.dv, th, u, v, derivatives=False)
    return h[:, :2]


def _grid(surface, us, vs):
    """The grid us x vs: points (len(vs), len(us), 3) with the clamped sides evaluated as the
    curves of their boundary rows (canonical order), unit normals and texcoords (n, 3|2)."""
    h, hu, hv = grid_points(surface.du, surface.dv, surface.control_h, us, vs)
    pts, pu, pv = project(h, hu, hv)
    for k, (rows, d, _lo, _hi) in enumerate(_side_rows(surface)):
        if not surface.clamped[k]:
            continue
        t = us if k in (0, 2) else vs
        canon, reversed_ = _canonical(rows)
        ch, _ = curve_points(d, canon, t, derivative=False)
        side = project(ch)[0]
        if reversed_:
            side = side[::-1]
        first = rows[0, :3] / rows[0, 3]
        if (rows == rows[0]).all():
            side = np.broadcast_to(first, side.shape)
        index = {0: (0, slice(None)), 1: (slice(None), -1), 2: (-1, slice(None)),
                 3: (slice(None), 0)}[k]
        pts[index] = side
    uu, vv = np.meshgrid(us, vs)
    normals = _normals(surface, uu.ravel(), vv.ravel(), pu.reshape(-1, 3), pv.reshape(-1, 3))
    return pts.reshape(-1, 3), normals, _texcoords(surface, uu.ravel(), vv.ravel())


def grid_parameters(surface, nu: int, nv: int):
    """(us, vs): the grid's u and v parameters, nu and nv intervals a span."""
    s0, s1, t0, t1 = surface.range
    return span_parameters(surface.du, s0, s1, nu), span_parameters(surface.dv, t0, t1, nv)


def grid_piece(surface, nu: int, nv: int, sides=(), pinned=None, limit=None) -> Piece | None:
    """The surface on its grid; sides [uv (n, 2)]: points on sides of the parameter rectangle
    that take the place of the grid's own there ('con' joins: their xyz pinned {uv bytes: xyz}),
    stitched to the grid (stitch.py). limit: the largest deviation the stitched triangles may
    have (at their edge midpoints and centroid); None if they have more, or the grid has no line
    between two joined opposite sides (the caller cuts the domain instead)."""
    us, vs = grid_parameters(surface, nu, nv)
    pts, normals, tex = _grid(surface, us, vs)
    if not len(sides):
        return Piece(pts, normals, tex, cells(len(us), 0, len(us) - 1, 0, len(vs) - 1))
    extra = np.unique(np.concatenate(sides), axis=0)
    chains = _chains(surface, us, vs, sides, {p.tobytes(): len(pts) + k
                                               for k, p in enumerate(extra)})
    tris = stitched_grid(us, vs, chains)
    if tris is None:
        return None
    h, hu, hv = surface_points(surface.du, surface.dv, surface.control_h, extra[:, 0], extra[:, 1])
    xyz, pu, pv = project(h, hu, hv)
    xyz = np.array([pinned.get(p.tobytes(), x) for p, x in zip(extra, xyz, strict=True)])
    uv = np.concatenate([grid_uv(us, vs), extra])
    if limit is not None:
        touching = (tris >= len(pts)).any(axis=1)
        if (_deviation(surface_map(surface))(uv, tris[touching]) > limit).any():
            return None
    used, tris = np.unique(tris, return_inverse=True)
    return Piece(np.concatenate([pts, xyz])[used],
                 np.concatenate([normals, _normals(surface, extra[:, 0], extra[:, 1], pu, pv)])[used],
                 np.concatenate([tex, _texcoords(surface, extra[:, 0], extra[:, 1])])[used],
                 tris.reshape(-1, 3))


def _side_of(surface, uv) -> int:
    s0, s1, t0, t1 = surface.range
    on = (uv[:, 1] == t0, uv[:, 0] == s1, uv[:, 1] == t1, uv[:, 0] == s0)
    return next(k for k in range(4) if on[k].all())


def _chains(surface, us, vs, sides, index: dict) -> dict:
    """{side: (coordinates, point indices)} of each side that a join reaches: the join's points
    (index: uv bytes -> point), and the grid's own points of the side outside the joins."""
    nx, ny = len(us), len(vs)
    own = {0: (us, np.arange(nx)), 1: (vs, np.arange(ny) * nx + nx - 1),
           2: (us, (ny - 1) * nx + np.arange(nx)), 3: (vs, np.arange(ny) * nx)}
    joins: dict = {}
    for uv in sides:
        joins.setdefault(_side_of(surface, uv), []).append(uv)
    chains = {}
    for k, sets in joins.items():
        axis = 0 if k in (0, 2) else 1
        coords, points = own[k]
        keep = np.ones(len(coords), dtype=bool)
        cs, ps = [], []
        for uv in sets:
            c = uv[:, axis]
            keep &= (coords < c.min()) | (coords > c.max())
            cs.append(c)
            ps.append([index[p.tobytes()] for p in uv])
        c = np.concatenate([coords[keep], *cs])
        p = np.concatenate([points[keep], *ps]).astype(np.int64)
        order = np.argsort(c, kind="stable")
        c, p = c[order], p[order]
        distinct = np.concatenate([[True], p[1:] != p[:-1]])
        chains[k] = (c[distinct], p[distinct])
    return chains


def _deviation(at):
    """deviation(points, triangles): the surface's distance from each triangle at its edge
    midpoints and centroid."""
    def deviation(pts, tri):
        corners = at(pts)
        worst = np.zeros(len(tri))
        for w in ((0.5, 0.5, 0), (0, 0.5, 0.5), (0.5, 0, 0.5), (1 / 3, 1 / 3, 1 / 3)):
            uv = sum(wk * pts[tri[:, k]] for k, wk in enumerate(w))
            lin = sum(wk * corners[tri[:, k]] for k, wk in enumerate(w))
            worst = np.maximum(worst, np.linalg.norm(at(uv) - lin, axis=1))
        return worst
    return deviation


def _edge_excess(hu, hv):
    """excess(points, a, b): each parameter-space edge a-b in units of (hu, hv) (infinity norm)."""
    def excess(pts, a, b):
        d = np.abs(pts[b] - pts[a])
        return np.maximum(d[:, 0] / hu, d[:, 1] / hv)
    return excess


def domain_piece(mesh, element, surface, plan, pinned=None) -> Piece:
    """A surface cut in its parameter domain (trim.py's Plan says how): the loops (or the
    parameter rectangle) ear-cut, refined until each triangle's midpoints and centroid are within
    plan.limit of the surface (stech cparmb: until its edges are within plan.edge). pinned:
    {uv bytes: xyz} the points a 'con' join shares, put where their uv is."""
    at = surface_map(surface)
    outer_holes, fixed = regions(surface, element, mesh, at, plan)
    if plan.edge is None and plan.cells is not None:   # the grid's cells inside, the band cut
        uv, tri, on_grid = clipped(outer_holes, *plan.cells)
        uv, tri = refine_triangles(uv, tri, _deviation(at), plan.limit, fixed, on_grid)
        return _domain_piece(surface, uv, tri, pinned)
    points, triangles = [], []
    offset = 0
    for outer, holes in outer_holes:
        pts, tri = triangulate_region(outer, holes)
        if plan.edge is not None:   # cparmb: the boundary as sampled, the inside to the spacing
            held = set().union(fixed, *(boundary_edges(x) for x in (outer, *holes)))
            pts, tri = refine_edges(pts, tri, _edge_excess(*plan.edge), held)
        else:
            pts, tri = refine_triangles(pts, tri, _deviation(at), plan.limit, fixed)
        points.append(pts)
        triangles.append(tri + offset)
        offset += len(pts)
    return _domain_piece(surface, np.concatenate(points), np.concatenate(triangles), pinned)


def _domain_piece(surface, uv, triangles, pinned) -> Piece:
    """The Piece of parameter-space points uv and their triangles (pinned: {uv bytes: xyz})."""
    h, hu, hv = surface_points(surface.du, surface.dv, surface.control_h, uv[:, 0], uv[:, 1])
    pts, pu, pv = project(h, hu, hv)
    if pinned:
        for k, key in enumerate(map(np.ndarray.tobytes, uv)):
            if key in pinned:
                pts[k] = pinned[key]
    normals = _normals(surface, uv[:, 0], uv[:, 1], pu, pv)
    return Piece(pts, normals, _texcoords(surface, uv[:, 0], uv[:, 1]), triangles)
