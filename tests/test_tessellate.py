"""meshtool tessellate (issue 27): exact evaluation against geomdl and scipy, the tolerance kept and
not overspent, the teapot welding closed where its patches meet, trimmed areas, transforms."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import BSpline, NdBSpline

from meshtool.obj.reader import parse_obj
from meshtool.obj.writer import format_obj
from meshtool.ops.tessellate import evaluate, tessellate
from meshtool.ops.tessellate.basis import Direction, curve_points
from meshtool.ops.transform import compose, transform

DATA = Path(__file__).resolve().parent.parent / "data" / "freeform"


def load(name: str):
    return parse_obj((DATA / name).read_bytes(), name)


def new_points(mesh, out):
    """The tessellation's own positions (after the input's)."""
    return out.positions[len(mesh.positions):]


def edges_of(out):
    t = out.corner_position[out.face_start[0]:].reshape(-1, 3)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0, return_counts=True)


# ---------------------------------------------------------------------------------- evaluation
@pytest.mark.parametrize("mode", [{"tolerance": 1e-6}, {"steps": 5}, {"tolerance": 1e-2}])
def test_nurbs_circle_is_round(mode):
    mesh = load("nurbs_circle.obj")
    out, report = tessellate(mesh, **mode)
    pts = out.positions[out.line_position]
    assert report["curves"] == 1 and out.n_lines == 1
    assert np.abs(np.linalg.norm(pts[:, :2], axis=1) - 1).max() <= 1e-14
    assert (pts[0] == pts[-1]).all() or np.allclose(pts[0], pts[-1], atol=1e-15)


def _random_bspline(rng, p, n, closed=False):
    if closed:
        knots = np.arange(n + p + 1, dtype=np.float64)
        c = rng.normal(size=(n, 3))
        c[-p:] = c[:p]                                    # wrapped: a closed curve
        return knots, c
    inner = np.sort(rng.random(n - p - 1))
    if p >= 2 and n - p - 1 >= p:
        inner[1:p] = inner[0]                             # a knot of multiplicity p (C0)
    knots = np.concatenate([[0.0] * (p + 1), inner, [1.0] * (p + 1)])
    return knots, rng.normal(size=(n, 3))


@pytest.mark.parametrize("p, n, closed", [(1, 4, False), (2, 7, False), (3, 9, False),
                                          (5, 12, False), (3, 10, True), (2, 8, True)])
def test_bspline_curves_match_scipy_and_geomdl(p, n, closed):
    geomdl = pytest.importorskip("geomdl.NURBS")
    rng = np.random.default_rng(p * 100 + n)
    knots, c = _random_bspline(rng, p, n, closed)
    d = Direction("bspline", p, knots, n)
    lo, hi = d.domain
    t = np.linspace(lo, hi, 401)
    h, dh = curve_points(d, np.column_stack([c, np.ones(n)]), t)
    ref = BSpline(knots, c, p)
    scale = np.abs(c).max()
    assert np.abs(h[:, :3] - ref(t)).max() <= 1e-12 * scale
    assert np.abs(dh[:, :3] - ref.derivative()(t)).max() <= 1e-12 * np.abs(ref.derivative()(t)).max()
    curve = geomdl.Curve(normalize_kv=False)
    curve.degree = p
    curve.ctrlptsw = np.column_stack([c, np.ones(n)]).tolist()
    curve.knotvector = knots.tolist()
    geo = np.array([curve.evaluate_single(float(x)) for x in t[::10]])
    assert np.abs(h[::10, :3] - geo).max() <= 1e-12 * scale


def test_surfaces_match_the_references():
    pytest.importorskip("geomdl")
    from meshtool.refs.freeform import crosscheck_freeform

    for name in ("teapot.obj", "trimmed_surface.obj", "bezier_patch.obj", "nurbs_circle.obj",
                 "all_statements.obj"):
        mesh = load(name)
        results = crosscheck_freeform(mesh, lambda e, u, v=None, m=mesh: evaluate(m, e, u, v))
        assert all(r["ok"] for r in results), results
        assert all(r["deviation"] <= 1e-12 for r in results)


def test_rational_surface_matches_scipy_homogeneous():
    rng = np.random.default_rng(7)
    mesh = load("trimmed_surface.obj")
    e = mesh.freeform.of_kind("surf")[0]
    mesh.position_w = rng.uniform(0.5, 2.0, len(mesh.positions))
    e.attributes = type(e.attributes)(**{**e.attributes.__dict__, "rational": True})
    u, v = rng.random(200), rng.random(200)
    pts, du, dv = evaluate(mesh, e, u, v)
    w = mesh.position_w[e.control]
    hw = np.column_stack([mesh.positions[e.control] * w[:, None], w]).reshape(5, 5, 4)
    knots = e.parm_u
    spline = NdBSpline((knots, knots), hw.transpose(1, 0, 2), (3, 3))
    h = spline(np.column_stack([u, v]))
    assert np.abs(pts - h[:, :3] / h[:, 3:]).max() <= 1e-12 * 2


def test_convex_hull_and_end_points():
    from scipy.spatial import ConvexHull

    mesh = load("bspline_curve.obj")
    out, _ = tessellate(mesh, tolerance=1e-4)
    pts = out.positions[out.line_position]
    control = mesh.positions
    hull = ConvexHull(control)
    assert (hull.equations[:, :3] @ pts.T + hull.equations[:, 3:]).max() <= 1e-12
    assert (pts[0] == control[0]).all() and (pts[-1] == control[-1]).all()


# ---------------------------------------------------------------------------------- resolution
def _curve_deviation(mesh, e, polyline, samples=20000):
    lo, hi = sorted(e.range)
    dense = evaluate(mesh, e, np.linspace(lo, hi, samples))[0]
    a, b = polyline[:-1], polyline[1:]
    best = np.full(len(dense), np.inf)
    for k in range(0, len(a), 64):
        aa, bb = a[k:k + 64], b[k:k + 64]
        ab = bb - aa
        t = np.einsum("sk,nk->sn", dense, ab) - np.einsum("nk,nk->n", aa, ab)
        t = np.clip(t / np.maximum(np.einsum("nk,nk->n", ab, ab), 1e-300), 0, 1)
        near = aa + t[..., None] * ab
        best = np.minimum(best, np.linalg.norm(dense[:, None] - near, axis=-1).min(axis=1))
    return best.max()


@pytest.mark.parametrize("name", ["bspline_curve.obj", "nurbs_circle.obj"])
@pytest.mark.parametrize("tol", [1e-2, 1e-4])
def test_curve_tolerance_kept(name, tol):
    mesh = load(name)
    out, _ = tessellate(mesh, tolerance=tol)
    dev = _curve_deviation(mesh, mesh.freeform.elements[0], out.positions[out.line_position])
    assert dev <= tol
    assert dev >= tol / 16          # and not wasted: within a factor of the tolerance


def _patch_reference(mesh):
    e = mesh.freeform.elements[0]
    grid = mesh.positions[e.control].reshape(4, 4, 3)
    knots = np.array([0, 0, 0, 0, 1, 1, 1, 1.0])
    return NdBSpline((knots, knots), grid.transpose(1, 0, 2), (3, 3))


def triangle_deviation(spline, uv, xyz, n=6):
    """Max distance between the surface and the triangles, at n-per-side barycentric samples."""
    worst = 0.0
    for i in range(n + 1):
        for j in range(n + 1 - i):
            w = np.array([i, j, n - i - j]) / n
            p_uv = np.einsum("k,tkc->tc", w, uv)
            p_lin = np.einsum("k,tkc->tc", w, xyz)
            worst = max(worst, float(np.linalg.norm(spline(p_uv) - p_lin, axis=1).max()))
    return worst


def grid_triangles(spline, nu, nv):
    us, vs = np.linspace(0, 1, nu + 1), np.linspace(0, 1, nv + 1)
    uu, vv = np.meshgrid(us, vs)
    uv = np.column_stack([uu.ravel(), vv.ravel()])
    xyz = spline(uv)
    j, i = np.meshgrid(np.arange(nv), np.arange(nu), indexing="ij")
    a = (j * (nu + 1) + i).ravel()
    tri = np.concatenate([np.stack([a, a + 1, a + nu + 2], 1), np.stack([a, a + nu + 2, a + nu + 1], 1)])
    return uv[tri], xyz[tri]


@pytest.mark.parametrize("tol", [3e-2, 1e-2])
def test_surface_tolerance_kept_and_not_overspent(tol):
    mesh = load("bezier_patch.obj")
    out, report = tessellate(mesh, tolerance=tol)
    spline = _patch_reference(mesh)
    tri = out.corner_position.reshape(-1, 3)
    uv = out.texcoords[out.corner_texcoord.reshape(-1, 3)][..., :2]   # vt control (i/3, j/3): T = (u, v)
    xyz = out.positions[tri]
    assert triangle_deviation(spline, uv, xyz) <= tol
    # the best uniform grid that meets the tolerance (measured the same way)
    best = None
    for nu in range(1, 60):
        for nv in range(1, 60):
            if best is not None and 2 * nu * nv >= best:
                break
            if triangle_deviation(spline, *grid_triangles(spline, nu, nv), n=4) <= tol:
                best = 2 * nu * nv
                break
    assert report["triangles"] <= 2 * best, (report["triangles"], best)


def test_ctech_and_stech_from_the_file():
    data = (DATA / "bezier_patch.obj").read_bytes().replace(b"surf", b"stech cparma 2 3\nsurf")
    mesh = parse_obj(data)
    _, report = tessellate(mesh, tolerance=1.0)
    assert report["grids"] == [[6, 9]] and report["triangles"] == 108   # 2 x 3 and 3 x 3 per patch
    data = (DATA / "nurbs_circle.obj").read_bytes().replace(b"curv", b"ctech cparm 3\ncurv")
    _, report = tessellate(parse_obj(data), tolerance=1.0)
    assert report["line_segments"] == 4 * 6                              # 3 x degree 2 per span
    data = (DATA / "nurbs_circle.obj").read_bytes().replace(b"curv", b"ctech cspace 0.1\ncurv")
    out, _ = tessellate(parse_obj(data), steps=1)
    pts = out.positions[out.line_position]
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 0.1


# ---------------------------------------------------------------------------------- the teapot
def _open_sides(mesh):
    """Dense polylines of the teapot patch sides no other patch shares."""
    from collections import Counter

    rows = []
    for e in mesh.freeform.elements:
        g = e.control.reshape(4, 4)
        for side in (g[0], g[:, -1], g[-1], g[:, 0]):
            rows.append(tuple(side))
    key = Counter(min(r, r[::-1]) for r in rows)
    sides = []
    for r in rows:
        if key[min(r, r[::-1])] == 1 and len(set(r)) > 1:      # not shared, not collapsed
            t = np.linspace(0, 1, 2001)[:, None]
            c = mesh.positions[list(r)]
            sides.append((1 - t) ** 3 * c[0] + 3 * t * (1 - t) ** 2 * c[1]
                          + 3 * t ** 2 * (1 - t) * c[2] + t ** 3 * c[3])
    return np.concatenate(sides)


@pytest.mark.parametrize("mode", [{"steps": 4}, {"tolerance": 5e-3}])
def test_teapot_welds_closed_where_patches_meet(mode):
    mesh = load("teapot.obj")
    out, report = tessellate(mesh, **mode)
    edges, counts = edges_of(out)
    assert counts.max() <= 2
    boundary = edges[counts == 1]
    assert len(boundary) > 0
    open_pts = _open_sides(mesh)
    ends = out.positions[boundary.ravel()]
    tol = mode.get("tolerance", 0.05)
    for k in range(0, len(ends), 256):
        d = np.linalg.norm(ends[k:k + 256, None] - open_pts[None], axis=-1).min(axis=1)
        assert d.max() <= 2 * tol + 1e-3
    # the spout opening, the handle's and the spout's ends, the rim and lid edges: nothing else
    assert report["surfaces"] == 32 and report["degenerate_dropped"] > 0


def test_teapot_normals_point_out():
    mesh = load("teapot.obj")
    out, _ = tessellate(mesh, steps=6)
    body = np.isin(out.face_group, [out.group_names.index("body")])
    corners = out.face_start[:-1][body]
    p = out.positions[out.corner_position[corners]]
    n = out.normals[out.corner_normal[corners]]
    radial = p.copy()
    radial[:, 2] = 0
    assert (np.einsum("nk,nk->n", n, radial) > 0).mean() > 0.99


# ---------------------------------------------------------------------------------- trimming
@pytest.mark.parametrize("tol", [1e-2, 1e-3])
def test_trimmed_area(tol):
    mesh = load("trimmed_surface.obj")
    out, report = tessellate(mesh, tolerance=tol)
    assert report["trimmed"] == 1
    t = out.positions[out.corner_position.reshape(-1, 3)]
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
    exact = 4 - math.pi / 4
    assert abs(area - exact) <= math.pi * 1.0 * tol       # the hole's perimeter x the tolerance
    # the hole is a hole: no triangle has its centroid inside the circle
    c = t.mean(axis=1)
    assert (np.linalg.norm(c[:, :2] - 1.0, axis=1) >= 0.5 - tol).all()
    normals = out.normals[out.corner_normal]
    assert np.allclose(normals, [0, 0, 1])


# ---------------------------------------------------------------------------------- structure
def test_polygons_and_names_pass_through():
    mesh = load("all_statements.obj")
    out, _ = tessellate(mesh, steps=3)
    out.validate()
    assert out.freeform is None
    n = mesh.n_faces
    assert np.array_equal(out.corner_position[:mesh.n_corners], mesh.corner_position)
    assert np.array_equal(out.face_group[:n], mesh.face_group)
    assert np.array_equal(out.positions[:len(mesh.positions)], mesh.positions)
    groups = {out.group_names[g] for g in out.face_group[n:]}
    assert groups == {"curves", "legacy"}
    assert set(out.face_smoothing[n:].tolist()) == {2}


def test_transform_commutes_with_tessellate():
    for name in ("teapot.obj", "nurbs_circle.obj", "trimmed_surface.obj"):
        mesh = load(name)
        m = compose(mesh, [("rotate", ("z", 30.0)), ("scale", (2.0, 0.5, 3.0)),
                           ("translate", (1.0, -2.0, 0.5))])
        a, _ = tessellate(transform(mesh, m), steps=4)
        b = transform(tessellate(mesh, steps=4)[0], m)
        assert np.allclose(a.positions, b.positions, rtol=0, atol=1e-12 * 10)
        assert a.n_faces == b.n_faces and a.n_lines == b.n_lines


def _matched_triangles(a, b, first):
    """(triangles of b matched to a's, by position within 1e-9): a's and b's corners from `first`
    on as (T, 3) arrays of b-vertex numbers, each triangle turned to start at its smallest."""
    from scipy.spatial import cKDTree

    ta = a.corner_position[first:].reshape(-1, 3)
    tb = b.corner_position[first:].reshape(-1, 3)
    used_b = np.unique(tb)
    distance, near = cKDTree(b.positions[used_b]).query(a.positions[np.unique(ta)])
    assert distance.max() <= 1e-9
    near = used_b[near]
    to_b = np.full(len(a.positions), -1)
    to_b[np.unique(ta)] = near

    def turned(t, normals):
        r = np.argmin(t, axis=1)
        k = (np.arange(3)[None] + r[:, None]) % 3
        return np.take_along_axis(t, k, 1), np.take_along_axis(normals, k[..., None], 1)

    na = a.normals[a.corner_normal[first:].reshape(-1, 3)]
    nb = b.normals[b.corner_normal[first:].reshape(-1, 3)]
    return turned(to_b[ta], na), turned(tb, nb)


def _corner_texcoord_gap(a, b, first):
    """The largest texture coordinate difference between the corners of a and b from `first` on,
    matched by position and their triangle's centroid (sides shared by patches have two)."""
    from scipy.spatial import cKDTree

    def keyed(m):
        p = m.positions[m.corner_position[first:]]
        c = np.repeat(p.reshape(-1, 3, 3).mean(axis=1), 3, axis=0)
        return np.hstack([p, c]), m.texcoords[m.corner_texcoord[first:]]

    (ka, ta), (kb, tb) = keyed(a), keyed(b)
    distance, near = cKDTree(kb).query(ka)
    assert distance.max() <= 1e-9
    return float(np.abs(ta - tb[near]).max())


@pytest.mark.parametrize("name", ["teapot.obj", "bezier_patch.obj"])
def test_a_mirror_keeps_surfaces_facing_out(name):
    """tessellate(transform(mirror)) is transform(mirror)(tessellate): the same triangles with the
    same winding, and normals (which face out) within rounding."""
    mesh = load(name)
    m = compose(mesh, [("mirror", ("x",)), ("rotate", ("z", 30.0)), ("translate", (1.0, 2.0, 3.0))])
    mirrored = transform(mesh, m)
    assert parse_obj(format_obj(mirrored)).differences(mirrored) == []
    for mode in ({"steps": 4}, {"tolerance": 1e-2}):
        a, _ = tessellate(mirrored, **mode)
        b = transform(tessellate(mesh, **mode)[0], m)
        assert a.n_faces == b.n_faces
        (ta, na), (tb, nb) = _matched_triangles(a, b, mesh.n_corners)
        order_a, order_b = np.lexsort(ta.T[::-1]), np.lexsort(tb.T[::-1])
        assert np.array_equal(ta[order_a], tb[order_b])                  # winding included
        assert np.abs(na[order_a] - nb[order_b]).max() <= 1e-8
        assert _corner_texcoord_gap(a, b, mesh.n_corners) <= 1e-12       # not transposed
    if name == "teapot.obj":   # and they face out: the body's normals point away from the axis
        body = np.isin(a.face_group, [a.group_names.index("body")])
        corners = a.face_start[:-1][body]
        p = a.positions[a.corner_position[corners]] - m[:3, 3]
        n = a.normals[a.corner_normal[corners]]
        axis = m[:3, :3] @ [0, 0, 1.0]
        radial = p - np.outer(p @ axis, axis)
        assert (np.einsum("nk,nk->n", n, radial) > 0).mean() > 0.99


def test_a_mirror_keeps_trimmed_surfaces_and_their_holes():
    mesh = load("trimmed_surface.obj")
    m = compose(mesh, [("mirror", ("y",)), ("translate", (0.5, 0.0, 0.0))])
    mirrored = transform(mesh, m)
    curv2 = mirrored.freeform.parameters[mirrored.freeform.of_kind("curv2")[1].control]
    assert np.array_equal(curv2[:, :2], mesh.freeform.parameters[
        mesh.freeform.of_kind("curv2")[1].control][:, 1::-1])            # u and v swapped
    assert parse_obj(format_obj(mirrored)).differences(mirrored) == []
    a, _ = tessellate(mirrored, tolerance=1e-3)
    b = transform(tessellate(mesh, tolerance=1e-3)[0], m)
    # no vt: the mirror gives it vt control points equal to its old (u, v) (Greville abscissae),
    # so its parameter-space texture coordinates are the same, not transposed
    assert mesh.freeform.of_kind("surf")[0].control_texcoord.max() < 0
    assert mirrored.freeform.of_kind("surf")[0].control_texcoord.min() >= 0
    assert _corner_texcoord_gap(a, b, mesh.n_corners) <= 1e-12
    for out in (a, b):
        t = out.positions[out.corner_position.reshape(-1, 3)]
        g = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        assert abs(0.5 * np.linalg.norm(g, axis=1).sum() - (4 - math.pi / 4)) <= math.pi * 1e-3
        n = out.normals[out.corner_normal.reshape(-1, 3)]
        assert np.allclose(n, [0, 0, 1])                # a mirror in y leaves the plane's up, up
        assert (g[:, 2] > 0).all()                      # and the winding says the same
        c = t.mean(axis=1) - m[:3, 3]
        assert (np.linalg.norm(c[:, :2] - [1.0, -1.0], axis=1) >= 0.5 - 1e-3).all()


def test_cli(tmp_path):
    out = tmp_path / "teapot.obj"
    run = subprocess.run([sys.executable, "-m", "meshtool", "tessellate", str(DATA / "teapot.obj"),
                          "--steps", "3", "-o", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "32 surfaces (0 trimmed) -> " in run.stderr
    mesh = parse_obj(out.read_bytes())
    assert mesh.freeform is None and mesh.n_faces > 500


def test_rational_weights_must_be_positive():
    from meshtool.errors import InputError

    data = (DATA / "nurbs_circle.obj").read_bytes().replace(b"v 1 1 0 0.7071067811865476",
                                                            b"v 1 1 0 -0.5", 1)
    with pytest.raises(InputError, match=r"'curv' \(line 13\): a rational form needs positive "
                                         r"weights, control point 2 has -0.5"):
        tessellate(parse_obj(data), steps=2)


def test_a_trim_loop_without_area_is_an_input_error():
    from meshtool.errors import InputError

    data = (DATA / "trimmed_surface.obj").read_bytes().replace(b"trim 0 4 1", b"trim 0 0 1")
    with pytest.raises(InputError, match=r"'surf' \(line \d+\): its 'trim' loop encloses no area"):
        tessellate(parse_obj(data), steps=2)


@pytest.mark.parametrize("k", [3, 4, 5])
def test_positions_alone_are_the_same_bits_as_with_derivatives(k):
    """The kernel's register path for 3 or 4 coordinates without derivatives sums in the order of
    the general one: the same points to the last bit (welding relies on it)."""
    from meshtool.ops.tessellate.basis import Direction, surface_points

    rng = np.random.default_rng(k)
    ks = np.concatenate([[0.0] * 4, np.sort(rng.random(12)), [1.0] * 4])
    d = Direction("bspline", 3, ks, 16)
    grid = rng.normal(size=(16, 16, k))
    u, v = rng.random(5000), rng.random(5000)
    alone = surface_points(d, d, grid, u, v, derivatives=False)[0]
    assert np.array_equal(alone, surface_points(d, d, grid, u, v)[0])
    ref = NdBSpline((ks, ks), grid.transpose(1, 0, 2), (3, 3))(np.column_stack([u, v]))
    assert np.abs(alone - ref).max() <= 1e-12 * np.abs(ref).max()


def test_a_mirror_says_where_it_must_transpose_texture_coordinates():
    """Bases without linear precision (bmatrix, the old patches) and a surface with vt on some
    control points only keep their u-v exchange in the texture coordinates, with a warning; the
    Bezier surface without vt gets vt control points (its old u, v) and nothing is said of it."""
    from meshtool.errors import MeshtoolWarning

    mesh = load("all_statements.obj")
    with pytest.warns(MeshtoolWarning, match=r"^5 mirrored surfaces without vt for every control "
                                             r"point .* transposed"):
        mirrored = transform(mesh, compose(mesh, [("mirror", ("x",))]))
    partial, plain, matrix = mirrored.freeform.of_kind("surf")
    assert (plain.control_texcoord >= len(mesh.texcoords)).all()            # new vt rows
    assert sorted(partial.control_texcoord.tolist()) == sorted(
        mesh.freeform.of_kind("surf")[0].control_texcoord.tolist())         # kept, transposed
    assert (matrix.control_texcoord < 0).all()
    assert parse_obj(format_obj(mirrored)).differences(mirrored) == []


def test_taylor_and_hermite_forms_are_not_divided_by_their_basis_sum():
    """A non-rational form is sum N_i P_i: a Taylor curve's control points are its polynomial's
    coefficients, and a Hermite bmatrix (points and tangents) does not sum to 1 either (they were
    divided by the basis sum, which is only right for bases that sum to 1)."""
    from meshtool.ops.tessellate import evaluate

    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\n"          # a0 a1 a2: C(s) = a0 + a1 s + a2 s^2
            "cstype taylor\ndeg 2\ncurv 0 1 1 2 3\nparm u 0 1\nend\n"
            "v 0 0 0\nv 1 0 0\nv 0 3 0\nv 0 -3 0\n"  # P0 P1 T0 T1
            "cstype bmatrix\ndeg 3\nstep 1\nbmat u 1 0 -3 2 0 0 3 -2 0 1 -2 1 0 0 -1 1\n"
            "curv 0 1 4 5 6 7\nparm u 0 1\nend\n")
    mesh = parse_obj(text.encode())
    taylor, hermite = mesh.freeform.of_kind("curv")
    s = np.linspace(0, 1, 17)
    points, tangents = evaluate(mesh, taylor, s)
    assert np.abs(points - np.column_stack([s, s * s, 0 * s])).max() <= 1e-15
    assert np.abs(tangents - np.column_stack([1 + 0 * s, 2 * s, 0 * s])).max() <= 1e-15
    points, tangents = evaluate(mesh, hermite, s)
    want = np.column_stack([3 * s ** 2 - 2 * s ** 3, 3 * s - 3 * s ** 2, 0 * s])
    assert np.abs(points - want).max() <= 1e-15
    assert np.abs(tangents[[0, -1]] - [[0, 3, 0], [0, -3, 0]]).max() <= 1e-14   # T0, T1
    out, _ = tessellate(mesh, steps=16)
    line = out.positions[out.line_position[out.line_start[1]:out.line_start[2]]]
    assert np.abs(line - want).max() <= 1e-15


def test_points_that_are_not_finite_are_a_located_input_error():
    """A rational bmatrix whose weighted basis sums to zero at s = 1/2 (N0 = 1 - 2s, N1 = 0): no
    point there, an InputError naming the curve's line, not NaN in the output."""
    from meshtool.errors import InputError

    text = (b"v 0 0 0\nv 1 0 0\ncstype rat bmatrix\ndeg 1\nstep 1\nbmat u 1 -2 0 0\n"
            b"curv 0 1 1 2\nparm u 0 1\nend\n")
    with pytest.raises(InputError, match=r"^'curv' \(line 7\): evaluates to points that are not "
                                         r"finite numbers"):
        tessellate(parse_obj(text), steps=2)
