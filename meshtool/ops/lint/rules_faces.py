"""Lint rules on numbers, indices and single faces: MT1xx and MT2xx."""

from __future__ import annotations

import numpy as np

from ...core.geometry import volume_representable, volume_text
from ...core.rows import unique_rows
from .model import Hit, Many, rule


def _g(x: float) -> str:
    return f"{x:.4g}"


@rule("MT101", "non-finite", "error", "a coordinate is nan or infinite")
def non_finite(ctx):
    """A position, texcoord or normal has a component that is nan or +-inf. Every computation that
    touches it (bounds, normals, areas, UV layout) is meaningless. meshtool's reader refuses such a
    file (it stops at the first one, which lint then reports as this rule and checks nothing else);
    meshes built in Python are checked element by element."""
    m = ctx.mesh
    for kind, values in (("position", m.positions), ("texcoord", m.texcoords), ("normal", m.normals)):
        bad = np.flatnonzero(~np.isfinite(values).all(axis=1)) if values.size else np.zeros(0, np.int64)
        if len(bad):
            yield Many(kind, bad, lambda k, kind=kind, values=values, bad=bad: Hit(
                kind, int(bad[k]), f"{kind} {int(bad[k])} is not finite: {values[bad[k]].tolist()}",
                {"value": [float(x) for x in values[bad[k]]]}))


@rule("MT102", "mixed-corners", "warning", "a face gives texcoords or normals on some corners only")
def mixed_corners(ctx):
    """A face such as `f 1/1 2 3/3` names a texcoord (or normal) on some of its corners and not on
    others. The reader accepts it, but no renderer can interpolate an attribute that exists on only
    part of a polygon; exporters write all or none."""
    m = ctx.mesh
    for attribute, corner in (("texcoord", m.corner_texcoord), ("normal", m.corner_normal)):
        has = corner >= 0
        if has.all() or not has.any():
            continue
        n = np.bincount(ctx.corner_face, weights=has, minlength=m.n_faces).astype(np.int64)
        bad = np.flatnonzero((n > 0) & (n < ctx.degrees))
        yield Many("face", bad, lambda k, bad=bad, n=n, attribute=attribute: Hit(
            "face", int(bad[k]), f"{n[bad[k]]} of {ctx.degrees[bad[k]]} corners have a {attribute}",
            {"attribute": attribute, "corners_with": int(n[bad[k]]), "corners": int(ctx.degrees[bad[k]])}))


@rule("MT103", "forward-reference", "warning", "a face uses a vertex defined after it")
def forward_reference(ctx):
    """A face names a position, texcoord or normal whose `v`/`vt`/`vn` line comes after the face.
    The reader resolves positive indices against the whole file, but the OBJ specification (and
    streaming readers) require vertices to be defined before use."""
    data = ctx.data
    if data is None:
        return
    table = ctx.line_table
    m = ctx.mesh
    face_lines = table.lines.get("face") if table else None
    if face_lines is None or len(face_lines) != m.n_faces or not len(face_lines):
        return
    last_vertex = max((int(table.lines[k].max()) for k in ("position", "texcoord", "normal")
                       if table.lines.get(k) is not None and len(table.lines[k])), default=0)
    if last_vertex < int(face_lines.min()):  # every vertex line before the first face
        return
    corner_line = face_lines[ctx.corner_face]
    late = np.zeros(m.n_corners, bool)
    for kind, corner in (("position", m.corner_position), ("texcoord", m.corner_texcoord),
                         ("normal", m.corner_normal)):
        lines = table.lines.get(kind)
        if lines is None or not len(lines):
            continue
        ok = corner >= 0
        late[ok] |= lines[corner[ok]] > corner_line[ok]
    bad = np.unique(ctx.corner_face[late])
    yield Many("face", bad, lambda k: Hit(
        "face", int(bad[k]), "uses a vertex defined on a later line",
        {"positions": m.corner_position[m.face_start[bad[k]]:m.face_start[bad[k] + 1]].tolist()}))


def sorted_face_rows(ctx):
    """[(d, faces (n,), rows (n, d))] for each degree d present: the faces of that degree and their
    corners' positions in ascending order (MT202's and MT203's key), computed once."""
    if not hasattr(ctx, "_sorted_rows"):
        m = ctx.mesh
        cp = m.corner_position
        ctx._sorted_rows = []
        if m.n_faces and ctx.degrees[0] == 3 and m.is_triangle_mesh():  # no gathers, no row sort
            t = cp.reshape(-1, 3)
            a, b, c = t[:, 0], t[:, 1], t[:, 2]
            low, high = np.minimum(a, b), np.maximum(a, b)
            rows = np.empty_like(t)
            np.minimum(low, c, out=rows[:, 0])
            np.maximum(high, c, out=rows[:, 2])
            np.maximum(low, np.minimum(high, c), out=rows[:, 1])
            ctx._sorted_rows.append((3, np.arange(m.n_faces), rows))
            return ctx._sorted_rows
        for d in np.unique(ctx.degrees):
            faces = np.flatnonzero(ctx.degrees == d)
            idx = m.face_start[faces][:, None] + np.arange(d)[None, :]
            ctx._sorted_rows.append((int(d), faces, np.sort(cp[idx], axis=1)))
    return ctx._sorted_rows


def repeated_corner_faces(ctx) -> np.ndarray:
    """bool (F,) faces naming one position at two of their corners."""
    m = ctx.mesh
    out = np.zeros(m.n_faces, bool)
    for _, faces, rows in sorted_face_rows(ctx):
        out[faces] = (rows[:, 1:] == rows[:, :-1]).any(axis=1)
    return out


def _repeated(ctx):
    if not hasattr(ctx, "_repeated_faces"):
        ctx._repeated_faces = repeated_corner_faces(ctx)
    return ctx._repeated_faces


@rule("MT201", "zero-area", "error", "a face has zero area")
def zero_area(ctx):
    """A face whose area is zero (at most `zero-area` times the squared bounding-box diagonal):
    collinear or coincident corners. It has no normal, breaks shading and divides by zero in any
    per-area computation. Faces that repeat a corner are MT202 instead."""
    areas, k = ctx.scaled_areas
    bad = np.flatnonzero(ctx.zero_area_faces() & ~_repeated(ctx))

    def make(i):
        f = int(bad[i])
        # the true area is areas[f] x 4^k: beyond float64 at 1e308 (null in the data, said in the text)
        area = float(np.ldexp(areas[f], 2 * k)) if volume_representable(areas[f], 2 * k) else None
        return Hit("face", f, f"zero area ({volume_text(areas[f], 2 * k, digits=4)})", {"area": area})

    yield Many("face", bad, make)


@rule("MT202", "repeated-corner", "error", "a face names the same position twice")
def repeated_corner(ctx):
    """A face such as `f 1 2 2 3` lists one position at two corners, so one of its sides has
    length zero (or it folds onto itself). Remove the repeated corner."""
    m = ctx.mesh
    bad = np.flatnonzero(_repeated(ctx))

    def make(k):
        f = int(bad[k])
        corners = m.corner_position[m.face_start[f]:m.face_start[f + 1]]
        values, counts = np.unique(corners, return_counts=True)
        return Hit("face", f, f"names position {int(values[counts > 1][0])} more than once",
                   {"positions": corners.tolist()})

    yield Many("face", bad, make)


@rule("MT203", "duplicate-face", "warning", "a face uses the same positions as an earlier one")
def duplicate_face(ctx):
    """Two faces with the same set of positions (in any order or orientation): a doubled polygon
    z-fights, and doubles the mesh's non-manifold edges."""
    for _, faces, rows in sorted_face_rows(ctx):
        if len(faces) < 2:
            continue
        inverse, first = unique_rows(rows.astype(np.float64))
        dup = np.flatnonzero(first[inverse] != np.arange(len(faces)))
        if len(dup):
            bad, earlier = faces[dup], faces[first[inverse[dup]]]
            yield Many("face", bad, lambda k, bad=bad, earlier=earlier: Hit(
                "face", int(bad[k]), f"same positions as face {int(earlier[k])}",
                {"duplicate_of": int(earlier[k])}))


def _polygons(ctx):
    """(faces, corner index (n, d)) for each degree d > 3 present."""
    m = ctx.mesh
    for d in np.unique(ctx.degrees):
        if d > 3:
            faces = np.flatnonzero(ctx.degrees == d)
            yield faces, m.face_start[faces][:, None] + np.arange(d)[None, :]


@rule("MT204", "non-planar", "warning", "a polygon's corners are not in one plane")
def non_planar(ctx):
    """A polygon (4 or more corners) whose corners leave its plane (through their centroid,
    normal = the Newell normal) by more than `planarity` times its longest side. Renderers split it
    into triangles in an unspecified way, so its shading and shape differ between tools."""
    tol = ctx.options["planarity"]
    for faces, idx in _polygons(ctx):
        p = ctx.corner_points[idx]
        n = ctx.face_normals[faces]
        dist = np.abs(np.einsum("fdk,fk->fd", p - p.mean(axis=1, keepdims=True), n)).max(axis=1)
        longest = ctx.side_lengths[idx].max(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(longest > 0, dist / longest, 0.0)
        hit = np.flatnonzero(ratio > tol)
        bad = faces[hit]
        yield Many("face", bad, lambda k, bad=bad, hit=hit, dist=dist, ratio=ratio: Hit(
            "face", int(bad[k]), f"corners up to {_g(dist[hit[k]])} off its plane "
            f"({_g(ratio[hit[k]])} of its longest side, limit {_g(tol)})",
            {"distance": float(dist[hit[k]]), "ratio": float(ratio[hit[k]])}))


def _projected(ctx, faces, idx):
    """float64 (n, d, 2) the polygons projected on the plane their normal is most along."""
    p = ctx.corner_points[idx]
    axis = np.abs(ctx.face_normals[faces]).argmax(axis=1)
    keep = np.array([[1, 2], [2, 0], [0, 1]])[axis]  # (u, v) right-handed about the dropped axis
    uv = np.take_along_axis(p, keep[:, None, :].repeat(p.shape[1], axis=1), axis=2)
    flip = np.take_along_axis(ctx.face_normals[faces], axis[:, None], axis=1)[:, 0] < 0
    uv[flip, :, 0] *= -1  # so the polygon winds counter-clockwise in (u, v)
    return uv


def _cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def self_intersecting_polygons(ctx) -> dict[int, tuple[int, int]]:
    """{face: (side i, side j)} polygons two of whose non-adjacent sides cross (in projection)."""
    if hasattr(ctx, "_crossing"):
        return ctx._crossing
    out = {}
    for faces, idx in _polygons(ctx):
        d = idx.shape[1]
        if d > 64:  # an n-gon that large: checked on its first 64 corners' sides only
            idx = idx[:, :64]
            d = 64
        uv = _projected(ctx, faces, idx)
        a, b = uv, np.roll(uv, -1, axis=1)
        for i in range(d):
            for j in range(i + 2, d - (i == 0)):
                p, r = a[:, i], b[:, i] - a[:, i]
                q, s = a[:, j], b[:, j] - a[:, j]
                den = _cross2(r, s)
                with np.errstate(invalid="ignore", divide="ignore"):
                    t = _cross2(q - p, s) / den
                    u = _cross2(q - p, r) / den
                hit = (den != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
                for f in faces[hit]:
                    out.setdefault(int(f), (i, j))
    ctx._crossing = out
    return out


@rule("MT205", "concave", "info", "a polygon is concave")
def concave(ctx):
    """A polygon with a reflex corner (turning against its normal). Legal, but triangulation of it
    is not unique between tools and many engines assume convex polygons. Self-intersecting
    polygons are MT206 instead."""
    crossing = self_intersecting_polygons(ctx)
    for faces, idx in _polygons(ctx):
        uv = _projected(ctx, faces, idx)
        turn = _cross2(uv - np.roll(uv, 1, axis=1), np.roll(uv, -1, axis=1) - uv)
        scale = ctx.side_lengths[idx].max(axis=1) ** 2
        reflex = turn < -1e-12 * scale[:, None]
        hit = np.flatnonzero(reflex.any(axis=1) & ~np.isin(faces, list(crossing)))
        bad = faces[hit]
        yield Many("face", bad, lambda k, bad=bad, hit=hit, reflex=reflex: Hit(
            "face", int(bad[k]), f"concave at corner {int(np.argmax(reflex[hit[k]]))}",
            {"corners": np.flatnonzero(reflex[hit[k]]).tolist()}))


@rule("MT206", "self-intersecting-polygon", "error", "two sides of a polygon cross")
def self_intersecting_polygon(ctx):
    """A polygon (a bow-tie quad, a star) two of whose sides cross each other, seen along its
    normal. It has no well-defined inside; every triangulation of it is wrong somewhere."""
    crossing = self_intersecting_polygons(ctx)
    bad = np.array(sorted(crossing), np.int64)
    yield Many("face", bad, lambda k: Hit(
        "face", int(bad[k]), f"sides {crossing[int(bad[k])][0]} and {crossing[int(bad[k])][1]} cross",
        {"sides": list(crossing[int(bad[k])])}))


@rule("MT207", "n-gon", "info", "a face has more corners than max-degree")
def ngon(ctx):
    """A face with more than `max-degree` corners (default 4: triangles and quads). Game engines
    and many file formats triangulate n-gons, each in its own way."""
    limit = ctx.options["max_degree"]
    bad = np.flatnonzero(ctx.degrees > limit)
    yield Many("face", bad, lambda k: Hit(
        "face", int(bad[k]), f"{int(ctx.degrees[bad[k]])} corners (max-degree {limit})",
        {"degree": int(ctx.degrees[bad[k]])}))


@rule("MT208", "tiny-edge", "warning", "a face has a side far shorter than the mesh")
def tiny_edge(ctx):
    """A face side shorter than `tiny-edge` times the bounding-box diagonal (zero-length sides from
    repeated corners are MT202). Such edges collapse under welding and quantization."""
    m = ctx.mesh
    limit = ctx.options["tiny_edge"] * ctx.bbox_diagonal
    short = (ctx.side_lengths < limit) & (ctx.side_lengths > 0)
    bad = np.unique(ctx.corner_face[short])
    diag = ctx.bbox_diagonal

    def make(k):
        f = int(bad[k])
        s = ctx.side_lengths[m.face_start[f]:m.face_start[f + 1]]
        length = float(s[s > 0].min())
        return Hit("face", f, f"side of length {_g(length)} ({_g(length / diag)} of the bounding box)",
                   {"length": length, "ratio": length / diag})

    yield Many("face", bad, make)


@rule("MT209", "sliver", "warning", "a face is a sliver (nearly zero area for its sides)")
def sliver(ctx):
    """A face whose quality 4*sqrt(3)*area / (sum of squared side lengths) is below `sliver`
    (1 for an equilateral triangle, 0 for a degenerate one). Slivers shade badly and make
    simulations and booleans unstable. Zero-area faces are MT201."""
    m = ctx.mesh
    squares = np.add.reduceat(ctx.side_lengths ** 2, m.face_start[:-1]) if m.n_faces else np.zeros(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        quality = np.where(squares > 0, 4 * np.sqrt(3) * ctx.face_areas / squares, 0.0)
    limit = ctx.options["sliver"]
    zero = ctx.zero_area_faces()
    bad = np.flatnonzero((quality < limit) & ~zero & ~_repeated(ctx))
    yield Many("face", bad, lambda k: Hit(
        "face", int(bad[k]), f"sliver: quality {_g(quality[bad[k]])} (limit {_g(limit)})",
        {"quality": float(quality[bad[k]])}))
