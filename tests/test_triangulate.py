"""meshtool triangulate: ear cutting, hard cases, attributes carried through, the CLI."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshtool
from meshtool import InputError, Mesh, MeshtoolWarning
from meshtool.core.geometry import face_vectors, signed_volume
from meshtool.ops.triangulate import triangulate, triangulate_corners, triangulate_polygon


# ------------------------------------------------------------------------------------ helpers
def shoelace(xy) -> float:
    x, y = xy[:, 0] - xy[0, 0], xy[:, 1] - xy[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def signed_areas(xy, tri) -> np.ndarray:
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def assert_exact_cover(xy, tri, rel=1e-9):
    """n - 2 triangles of original corners, each triangle 3 distinct corners, none inverted,
    |areas| summing to the polygon's area (positive triangles whose chain is the polygon's
    boundary cover it exactly once)."""
    n = len(xy)
    assert tri.shape == (n - 2, 3)
    assert tri.dtype == np.int64
    assert tri.min() >= 0 and tri.max() < n
    assert (tri[:, 0] != tri[:, 1]).all() and (tri[:, 1] != tri[:, 2]).all()
    assert (tri[:, 0] != tri[:, 2]).all()
    area = shoelace(xy)
    sign = 1.0 if area >= 0 else -1.0
    a = sign * signed_areas(xy, tri)
    scale = max(abs(area), 1e-300)
    assert a.min() >= -1e-12 * scale, f"inverted triangle: {a.min()}"
    assert abs(np.abs(a).sum() - abs(area)) <= rel * scale
    assert_chain(tri, n)


def assert_chain(tri, n):
    """Each polygon edge is used once in its direction; each diagonal once in each direction."""
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    count = {}
    for a, b in edges.tolist():
        count[(a, b)] = count.get((a, b), 0) + 1
    for (a, b), k in count.items():
        assert k == 1, f"edge {a}->{b} used {k} times"
        if b == (a + 1) % n:
            continue
        assert count.get((b, a)) == 1, f"diagonal {a}->{b} without its twin"
    for i in range(n):
        assert count.get((i, (i + 1) % n)) == 1, f"polygon edge {i} missing"


def no_warnings(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshtoolWarning)
        return fn(*args, **kw)


def caught_warnings(fn, *args, **kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        result = fn(*args, **kw)
    return result, [str(x.message) for x in w if issubclass(x.category, MeshtoolWarning)]


def star_polygon(gaps, radii):
    """A star-shaped polygon about the origin: positive angle gaps (each < pi) and radii."""
    gaps = np.asarray(gaps, float)
    angles = np.cumsum(gaps) / gaps.sum() * 2 * np.pi
    r = np.asarray(radii, float)
    return np.stack([r * np.cos(angles), r * np.sin(angles)], 1)


def untangled_walk(seed: int, n: int):
    """A random walk closed into a polygon and made simple by 2-opt (reverse a run between two
    crossing edges until no two edges cross)."""
    rng = np.random.default_rng(seed)
    p = np.cumsum(rng.normal(size=(n, 2)), axis=0)
    for _ in range(20 * n * n):
        crossing = _first_crossing(p)
        if crossing is None:
            return p
        i, j = crossing
        p[i + 1:j + 1] = p[i + 1:j + 1][::-1].copy()
    raise AssertionError("2-opt did not converge")


def _orient(a, b, c):
    return ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))


def _first_crossing(p):
    n = len(p)
    a, b = p, np.roll(p, -1, axis=0)
    i, j = np.triu_indices(n, 2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    o1 = _orient(a[i], b[i], a[j])
    o2 = _orient(a[i], b[i], b[j])
    o3 = _orient(a[j], b[j], a[i])
    o4 = _orient(a[j], b[j], b[i])
    hit = np.flatnonzero((o1 * o2 < 0) & (o3 * o4 < 0))
    if len(hit) == 0:
        return None
    return int(i[hit[0]]), int(j[hit[0]])


def rotate_into_3d(xy, seed=1):
    """Points on a random plane in 3D (orthonormal frame), offset from the origin."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 2] = -q[:, 2]
    return xy[:, 0:1] * q[:, 0] + xy[:, 1:2] * q[:, 1] + np.array([3.0, -2.0, 5.0])


# ------------------------------------------------------------------------------------ generated polygons
@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(0.05, 1.0), st.floats(0.05, 1.0)), min_size=3, max_size=80))
def test_star_shaped_polygons(samples):
    gaps, radii = np.array(samples).T
    # every angle gap below pi keeps the polygon star-shaped (so simple)
    if gaps.max() / gaps.sum() * 2 * np.pi >= np.pi * 0.999:
        gaps = np.append(gaps, gaps.max())
        radii = np.append(radii, 0.5)
    xy = star_polygon(gaps, radii)
    assert_exact_cover(xy, no_warnings(triangulate_polygon, xy))
    assert_exact_cover(xy, no_warnings(triangulate_polygon, xy, quality=True))
    # clockwise input: clockwise triangles (the same check with the sign of the polygon)
    assert_exact_cover(xy[::-1], no_warnings(triangulate_polygon, xy[::-1].copy()))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 40))
def test_random_walks_made_simple(seed, n):
    xy = untangled_walk(seed, n)
    tri = no_warnings(triangulate_polygon, xy)
    assert_exact_cover(xy, tri)
    assert_exact_cover(xy, no_warnings(triangulate_polygon, xy, quality=True))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 30))
def test_polygons_in_3d_keep_orientation(seed, n):
    xy = untangled_walk(seed, n)
    if shoelace(xy) < 0:
        xy = xy[::-1].copy()
    p3 = rotate_into_3d(xy, seed % 1000)
    mesh = Mesh.from_polygons(p3, [np.arange(n)])
    out = no_warnings(triangulate, mesh)
    tri = out.triangles()
    normal = face_vectors(mesh)[0]
    tri_vec = face_vectors(out)
    # every triangle turns the polygon's way; 3D areas add up to the polygon's area
    assert (tri_vec @ normal >= -1e-12 * (normal @ normal)).all()
    area = 0.5 * np.linalg.norm(normal)
    assert abs(0.5 * np.linalg.norm(tri_vec, axis=1).sum() - area) <= 1e-9 * area
    assert abs(area - abs(shoelace(xy))) <= 1e-9 * area
    assert_chain(tri, n)


def test_large_concave_polygon_uses_the_grid_and_stays_exact():
    rng = np.random.default_rng(7)
    n = 6000
    radii = np.where(np.arange(n) % 2 == 0, 1.0, 0.35) * (1 + 0.5 * rng.random(n))
    xy = star_polygon(np.ones(n) + 0.5 * rng.random(n), radii)
    for quality in (False, True):
        tri = no_warnings(triangulate_polygon, xy, quality=quality)
        assert tri.shape == (n - 2, 3)
        a = signed_areas(xy, tri)
        assert a.min() > 0
        assert abs(a.sum() - shoelace(xy)) <= 1e-9 * shoelace(xy)


def test_spiral_outline():
    # a thick spiral band: deeply nested concavity, every ear test sees far-away reflex corners
    t = np.linspace(0, 6 * np.pi, 800)
    outer = np.stack([(1 + t) * np.cos(t), (1 + t) * np.sin(t)], 1)
    inner = np.stack([(1.6 + t) * np.cos(t), (1.6 + t) * np.sin(t)], 1)[::-1]
    xy = np.concatenate([outer, inner])
    if shoelace(xy) < 0:
        xy = xy[::-1].copy()
    assert_exact_cover(xy, no_warnings(triangulate_polygon, xy))
    assert_exact_cover(xy, no_warnings(triangulate_polygon, xy, quality=True))


# ------------------------------------------------------------------------------------ quads and fans
def test_quads_fan_or_inside_diagonal():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert triangulate_polygon(square).tolist() == [[0, 1, 2], [0, 2, 3]]
    # reflex corner 3: only the diagonal 1-3 lies inside
    dart = np.array([[0, 0], [2, 0], [2, 2], [1.5, 0.5]], float)
    assert triangulate_polygon(dart).tolist() == [[1, 2, 3], [1, 3, 0]]
    # reflex corner 0 (concave at the fan's apex): also 1-3
    dart0 = np.roll(dart, 1, axis=0)
    assert_exact_cover(dart0, triangulate_polygon(dart0))
    assert triangulate_polygon(dart0).tolist() == [[0, 1, 2], [0, 2, 3]]
    # reflex corner 2 -> diagonal 0-2
    dart2 = np.roll(dart, -1, axis=0)
    assert_exact_cover(dart2, triangulate_polygon(dart2))


def test_quality_quad_takes_the_better_diagonal():
    # a long thin rhombus: diagonal 0-2 is the long one; its triangles are the skinnier pair
    rhombus = np.array([[0, 0], [5, -0.2], [10, 0], [5, 0.2]], float)
    default = triangulate_polygon(rhombus)
    best = triangulate_polygon(rhombus, quality=True)
    assert default.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert best.tolist() == [[1, 2, 3], [1, 3, 0]]
    assert_exact_cover(rhombus, best)


def test_convex_ngons_are_fanned():
    xy = star_polygon(np.ones(7), np.ones(7))
    assert triangulate_polygon(xy).tolist() == [[0, j, j + 1] for j in range(1, 6)]


# ------------------------------------------------------------------------------------ hard cases
def test_collinear_runs_give_no_zero_area_triangles():
    # a 3 x 2 rectangle with corners every unit along its sides
    xy = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [2, 2], [1, 2], [0, 2], [0, 1]], float)
    for quality in (False, True):
        tri = no_warnings(triangulate_polygon, xy, quality=quality)
        assert_exact_cover(xy, tri)
        assert signed_areas(xy, tri).min() > 0
    # a triangle with a corner in the middle of a side (a quad): split from that corner
    quad = np.array([[0, 0], [1, 0], [2, 0], [1, 1]], float)
    tri = triangulate_polygon(quad)
    assert signed_areas(quad, tri).min() > 0
    assert tri.tolist() == [[1, 2, 3], [1, 3, 0]]


def test_repeated_consecutive_corners():
    xy = np.array([[0, 0], [1, 0], [1, 0], [1, 1], [0.5, 1.5], [0.5, 1.5], [0.5, 1.5], [0, 1]], float)
    tri = no_warnings(triangulate_polygon, xy)
    assert_exact_cover(xy, tri)
    a = signed_areas(xy, tri)
    # one zero-area triangle per repeat (3 repeats), the rest is the pentagon's 3 triangles
    assert (a == 0).sum() == 3 and (a > 0).sum() == 3
    # in a mesh: a repeated position index (f 1 2 2 3 4)
    mesh = Mesh.from_polygons([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 1, 2, 3]])
    out = no_warnings(triangulate, mesh)
    assert out.n_faces == 3
    assert np.isclose(0.5 * np.linalg.norm(face_vectors(out), axis=1).sum(), 1.0, rtol=1e-12, atol=0)


def test_zero_area_polygons():
    line = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [1.5, 0]], float)
    tri = no_warnings(triangulate_polygon, line)
    assert tri.shape == (3, 3)
    assert (signed_areas(line, tri) == 0).all()
    # all corners at one point, and a line in 3D
    point = np.zeros((6, 3))
    assert no_warnings(triangulate_polygon, point).shape == (4, 3)
    mesh = Mesh.from_polygons([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]], [[0, 1, 2, 3], [0, 1, 2, 3, 2]])
    out = no_warnings(triangulate, mesh)
    assert out.n_faces == 2 + 3
    assert np.abs(face_vectors(out)).max() == 0


def test_polygon_touching_itself():
    # two squares meeting at the point (1, 1), outlined as one polygon visiting it twice
    xy = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2], [1, 2], [1, 1], [0, 1]], float)
    tri = no_warnings(triangulate_polygon, xy)
    assert_exact_cover(xy, tri)
    # a square with a slit to its middle (the slit's two sides coincide)
    slit = np.array([[0, 0], [1, 0], [1, 0.5], [0.5, 0.5], [1, 0.5], [1, 1], [0, 1]], float)
    tri = no_warnings(triangulate_polygon, slit)
    assert_exact_cover(slit, tri)
    others = {
        "notch tip on the opposite side": [(0, 0), (4, 0), (4, 4), (2.5, 4), (2, 0), (1.5, 4), (0, 4)],
        "four squares in a diagonal chain": [(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (3, 2), (3, 3), (4, 3),
                                             (4, 4), (3, 4), (3, 3), (2, 3), (2, 2), (1, 2), (1, 1), (0, 1)],
        "square hole through a bridge": [(0, 0), (4, 0), (4, 4), (0, 4), (0, 0), (1, 1), (1, 3), (3, 3),
                                         (3, 1), (1, 1)],
    }
    for name, points in others.items():
        xy = np.array(points, float)
        for quality in (False, True):
            tri = no_warnings(triangulate_polygon, xy, quality=quality)
            assert tri.shape == (len(xy) - 2, 3), name
            a = signed_areas(xy, tri)
            assert a.min() >= 0, name
            assert abs(a.sum() - shoelace(xy)) <= 1e-12 * shoelace(xy), name


def test_self_intersecting_polygons_warn_with_a_count():
    bowtie = [[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]]
    pentagram = star_polygon(np.ones(5), np.ones(5))[[0, 2, 4, 1, 3]]
    eight = np.array([[0, 0], [1, 1], [2, 0], [2, 1], [1, 0], [0, 1]], float)   # figure eight, 6 corners
    positions = np.concatenate([bowtie, np.column_stack([pentagram, np.ones(5)]),
                                np.column_stack([eight, np.full(6, 2.0)])])
    mesh = Mesh.from_polygons(positions, [[0, 1, 2, 3], [4, 5, 6, 7, 8], list(range(9, 15)),
                                          [0, 2, 3]])
    out, messages = caught_warnings(triangulate, mesh)
    assert out.n_faces == 2 + 3 + 4 + 1
    assert len(messages) == 1 and messages[0].startswith("3 polygon(s) are not simple")
    # the fallback still uses only each polygon's own corners, in its place
    deg = mesh.face_degrees()
    face_of_tri = np.repeat(np.arange(mesh.n_faces), deg - 2)
    for t, f in enumerate(face_of_tri):
        own = mesh.corner_position[mesh.face_start[f]:mesh.face_start[f + 1]]
        assert set(out.corner_position[3 * t:3 * t + 3]) <= set(own)
    _, messages = caught_warnings(triangulate_polygon, eight)
    assert messages == ["1 polygon(s) are not simple (self-intersecting in the plane of their normal): "
                        "triangulated by a fallback rule, some of their triangles overlap or are inverted"]


def test_near_degenerate_slivers():
    # a zig-zag band 1000 long and 1e-6 wide, 402 corners, and a needle quad
    x = np.linspace(0, 1000, 201)
    bottom = np.stack([x, 1e-7 * (np.arange(201) % 2)], 1)
    top = np.stack([x[::-1], 1e-6 + 1e-7 * (np.arange(201) % 2)], 1)
    band = np.concatenate([bottom, top])
    assert_exact_cover(band, no_warnings(triangulate_polygon, band))
    assert_exact_cover(band, no_warnings(triangulate_polygon, band, quality=True))
    needle = np.array([[0, 0], [1, 1e-12], [2, 0], [1, 1e-9]], float)
    assert_exact_cover(needle, no_warnings(triangulate_polygon, needle))
    # a nearly straight concave 5-gon: the reflex corner sits 1e-10 inside
    dent = np.array([[0, 0], [1, 0], [1, 1], [0.5, 1 - 1e-10], [0, 1]], float)
    tri = no_warnings(triangulate_polygon, dent)
    assert_exact_cover(dent, tri)
    assert signed_areas(dent, tri).min() > 0


def test_bad_polygon_input():
    with pytest.raises(InputError, match="at least 3 corners"):
        triangulate_polygon([[0, 0], [1, 0]])
    with pytest.raises(InputError, match="non-finite"):
        triangulate_polygon([[0, 0], [1, 0], [np.nan, 1]])
    with pytest.raises(InputError, match="shape"):
        triangulate_polygon(np.zeros((4, 4)))


# ------------------------------------------------------------------------------------ meshes
def _corner_triples(mesh, corners):
    return {(int(mesh.corner_position[c]), int(mesh.corner_texcoord[c]), int(mesh.corner_normal[c]))
            for c in corners}


def check_carried_through(mesh, out):
    out.validate()
    deg = mesh.face_degrees()
    assert out.is_triangle_mesh() and out.n_faces == int((deg - 2).sum())
    face_of_tri = np.repeat(np.arange(mesh.n_faces), deg - 2)
    for name in ("face_object", "face_group", "face_material", "face_smoothing"):
        assert np.array_equal(getattr(out, name), getattr(mesh, name)[face_of_tri]), name
    for t, f in enumerate(face_of_tri):
        own = _corner_triples(mesh, range(mesh.face_start[f], mesh.face_start[f + 1]))
        assert _corner_triples(out, range(3 * t, 3 * t + 3)) <= own
    for name in ("positions", "texcoords", "normals", "line_start", "line_position", "line_texcoord",
                 "point_start", "point_position"):
        assert np.array_equal(getattr(out, name), getattr(mesh, name)), name
    for name in ("object_names", "group_names", "material_names", "mtllibs"):
        assert getattr(out, name) == getattr(mesh, name)
    # area per face and orientation (all data/ polygons are planar and simple)
    fv = face_vectors(mesh)
    tv = face_vectors(out)
    area_ours = np.bincount(face_of_tri, weights=0.5 * np.linalg.norm(tv, axis=1), minlength=mesh.n_faces)
    assert np.allclose(area_ours, 0.5 * np.linalg.norm(fv, axis=1), rtol=1e-12, atol=0)
    assert (np.einsum("ij,ij->i", tv, fv[face_of_tri]) > 0).all()


def test_mixed_obj(data):
    mesh = meshtool.read_obj(data / "mixed.obj")
    out = no_warnings(meshtool.triangulate, mesh)
    check_carried_through(mesh, out)
    assert out.n_faces == 2 + 3 * 2 + 2 * 4
    assert no_warnings(meshtool.triangulate, mesh, quality=True).n_faces == out.n_faces


def test_cube_obj(data):
    mesh = meshtool.read_obj(data / "cube.obj")
    out = no_warnings(triangulate, mesh)
    check_carried_through(mesh, out)
    assert out.n_faces == 12
    assert signed_volume(out) == pytest.approx(8.0, rel=1e-12)
    # each quad (c0 c1 c2 c3) became (c0 c1 c2) (c0 c2 c3) in its place
    assert np.array_equal(out.corner_position.reshape(-1, 3)[0::2],
                          mesh.corner_position.reshape(-1, 4)[:, [0, 1, 2]])
    assert np.array_equal(out.corner_texcoord.reshape(-1, 3)[1::2],
                          mesh.corner_texcoord.reshape(-1, 4)[:, [0, 2, 3]])


def test_lines_and_points_unchanged(data):
    mesh = meshtool.read_obj(data / "lines_points.obj")
    out = triangulate(mesh)
    assert out.n_faces == 0
    assert out.equals(mesh)


def test_mesh_built_in_code_with_groups_and_corner_attributes():
    rng = np.random.default_rng(3)
    polys, positions, start = [], [], 0
    for k in [3, 4, 5, 9, 4, 12, 3, 7]:
        xy = star_polygon(rng.random(k) + 0.5, np.where(np.arange(k) % 2, 0.5, 1.0) if k > 4 else np.ones(k))
        positions.append(rotate_into_3d(xy, k))
        polys.append(list(range(start, start + k)))
        start += k
    positions = np.concatenate(positions)
    nc = sum(len(p) for p in polys)
    mesh = Mesh.from_polygons(positions, polys)
    mesh.texcoords = rng.random((nc, 2))
    mesh.corner_texcoord = rng.permutation(nc).astype(np.int64)
    mesh.normals = rng.random((5, 3))
    mesh.corner_normal = rng.integers(-1, 5, nc).astype(np.int64)
    nf = len(polys)
    mesh.group_names = ["a", "b", "c"]
    mesh.material_names = ["m"]
    mesh.object_names = ["o1", "o2"]
    mesh.face_group = rng.integers(-1, 3, nf).astype(np.int32)
    mesh.face_material = rng.integers(-1, 1, nf).astype(np.int32)
    mesh.face_object = np.array([0, 0, 0, 0, 1, 1, 1, 1], np.int32)
    mesh.face_smoothing = rng.integers(0, 4, nf).astype(np.int32)
    mesh.validate()
    for quality in (False, True):
        check_carried_through(mesh, no_warnings(triangulate, mesh, quality=quality))


def test_area_per_face_matches_pyvista():
    pv = pytest.importorskip("pyvista")
    rng = np.random.default_rng(11)
    polys, positions, start = [], [], 0
    for k in rng.integers(4, 13, 60):
        xy = star_polygon(rng.random(k) + 0.3, 0.4 + rng.random(k))
        positions.append(rotate_into_3d(xy, int(k)))
        polys.append(list(range(start, start + k)))
        start += k
    mesh = Mesh.from_polygons(np.concatenate(positions), polys)
    out = no_warnings(triangulate, mesh)
    faces = np.concatenate([[len(p), *p] for p in polys])
    ref = pv.PolyData(mesh.positions, faces).triangulate()
    ref_tri = ref.faces.reshape(-1, 4)[:, 1:]
    assert len(ref_tri) == out.n_faces
    ref_area = 0.5 * np.linalg.norm(np.cross(ref.points[ref_tri[:, 1]] - ref.points[ref_tri[:, 0]],
                                             ref.points[ref_tri[:, 2]] - ref.points[ref_tri[:, 0]]), axis=1)
    face_of_tri = np.repeat(np.arange(mesh.n_faces), mesh.face_degrees() - 2)
    ours = np.bincount(face_of_tri, 0.5 * np.linalg.norm(face_vectors(out), axis=1))
    theirs = np.bincount(face_of_tri, ref_area)   # VTK keeps each polygon's triangles together, in order
    assert np.allclose(ours, theirs, rtol=1e-9, atol=0)


# ------------------------------------------------------------------------------------ CLI
def test_cli_writes_triangles(meshtool_cli, data, tmp_path):
    out_path = tmp_path / "tri.obj"
    code, stdout, stderr = meshtool_cli("triangulate", data / "mixed.obj", "-o", out_path)
    assert code == 0, stderr
    assert "triangulate: 7 faces -> 16 triangles" in stderr
    mesh = meshtool.read_obj(data / "mixed.obj")
    check_carried_through(mesh, meshtool.read_obj(out_path))


def test_cli_pipe_and_warning(meshtool_cli):
    obj = b"v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\nf 1 3 2\n"
    code, stdout, stderr = meshtool_cli("triangulate", "-", input=obj)
    assert code == 0
    assert "meshtool: warning: 1 polygon(s) are not simple" in stderr
    assert stdout.decode().count("\nf ") + stdout.decode().startswith("f ") == 3
    code, stdout, stderr = meshtool_cli("triangulate", "-q", "-", input=obj)
    assert code == 0 and stderr == ""


def test_cli_bad_input(meshtool_cli, tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_bytes(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n")
    out = tmp_path / "out.obj"
    code, stdout, stderr = meshtool_cli("triangulate", bad, "-o", out)
    assert code == 3
    assert stderr.startswith("meshtool: error: ") and "bad.obj:4" in stderr
    assert "Traceback" not in stderr
    assert not out.exists()


# ------------------------------------------------------------------------------------ crosscheck
def test_cli_crosscheck_passes(meshtool_cli, data, tmp_path):
    code, _, stderr = meshtool_cli("triangulate", data / "mixed.obj", "-o", tmp_path / "t.obj",
                                   "--crosscheck")
    assert code == 0, stderr
    lines = [ln for ln in stderr.splitlines() if ln.startswith("crosscheck:")]
    assert len(lines) == 4 and all(" ok [" in ln for ln in lines)
    assert any("vs mapbox_earcut" in ln for ln in lines)
    assert any("vs manifold3d.triangulate" in ln for ln in lines)
    assert any("vs pyvista triangulate" in ln for ln in lines)
    assert "5 simple polygons compared" in stderr


def test_crosscheck_catches_a_wrong_triangulation(data):
    from meshtool.refs.triangulate import crosscheck_triangulation, is_simple

    mesh = meshtool.read_obj(data / "mixed.obj")
    good = triangulate(mesh)
    assert all(r["ok"] for r in crosscheck_triangulation(mesh, good))
    # the L-shaped hexagon (last face) fanned from a corner whose fan leaves the polygon
    bad = good.copy()
    last = bad.corner_position[-12:].reshape(4, 3)
    ring = mesh.corner_position[mesh.face_start[-2]:]
    k = int(np.argmax([not _fan_ok(mesh, ring, r) for r in range(6)]))
    assert not _fan_ok(mesh, ring, k)
    rolled = np.roll(ring, -k)
    last[:] = np.stack([np.full(4, rolled[0]), rolled[1:5], rolled[2:6]], 1)
    bad.corner_position[-12:] = last.ravel()
    results = crosscheck_triangulation(mesh, bad)
    assert not results[0]["ok"] and results[0]["deviation"] > 1e-3
    assert all(not r["ok"] for r in results)
    assert is_simple(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float))
    assert not is_simple(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float))
    assert not is_simple(np.array([[0, 0], [2, 0], [1, 0], [1, 1]], float))   # fold-back


def _fan_ok(mesh, ring, k):
    p = mesh.positions[np.roll(ring, -k)][:, :2]
    fan = np.stack([np.zeros(4, int), np.arange(1, 5), np.arange(2, 6)], 1)
    return bool((signed_areas(p, fan) > 0).all())


# ------------------------------------------------------------------------------------ oracles, fuzz
@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=3, max_size=14))
def test_integer_grid_polygons(points):
    """Small-grid polygons are full of collinear runs, repeats and touchings. Every one gets n - 2
    triangles of its own corners; every simple one (by the crosscheck's independent test) an exact
    cover with no warning."""
    from meshtool.refs.triangulate import is_simple

    xy = np.array(points, float)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tri = triangulate_polygon(xy)
        best = triangulate_polygon(xy, quality=True)
    n = len(xy)
    assert tri.shape == best.shape == (n - 2, 3)
    assert tri.min() >= 0 and tri.max() < n
    if abs(shoelace(xy)) > 0 and is_simple(xy):
        assert not caught
        assert_exact_cover(xy, tri)
        assert_exact_cover(xy, best)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 60))
def test_areas_agree_with_mapbox_and_manifold(seed, n):
    import manifold3d
    import mapbox_earcut

    xy = untangled_walk(seed, n)
    if shoelace(xy) < 0:
        xy = xy[::-1].copy()
    ours = signed_areas(xy, triangulate_polygon(xy))
    mb = signed_areas(xy, mapbox_earcut.triangulate_float64(xy, np.array([n], np.uint32)).reshape(-1, 3))
    mf = signed_areas(xy, np.asarray(manifold3d.triangulate([xy])).reshape(-1, 3))
    area = shoelace(xy)
    for ref in (mb, mf):
        assert ref.min() > 0
        assert abs(ours.sum() - ref.sum()) <= 1e-9 * area
    assert ours.min() > 0


def test_native_calls_reject_bad_arrays():
    from meshtool.core.native import load

    earcut = load("meshtool.ops._earcut")   # triangulate's kernel (native only)
    earcut_batch, split_quads = earcut.earcut_batch, earcut.split_quads

    xy = np.zeros((5, 2))
    with pytest.raises(ValueError, match="begin with 0"):
        earcut_batch(xy, np.array([1, 5]))
    with pytest.raises(ValueError, match=">= 3 corners"):
        earcut_batch(xy, np.array([0, 2, 5]))
    with pytest.raises(ValueError, match=">= 3 corners"):
        earcut_batch(xy, np.array([0, 9]))
    with pytest.raises(ValueError, match="non-finite"):
        earcut_batch(np.array([[0, 0], [1, 0], [np.inf, 1]]), np.array([0, 3]))
    tri, flags = earcut_batch(np.zeros((0, 2)), np.array([0]))
    assert tri.shape == (0, 3) and flags.shape == (0,)
    positions = np.eye(3)
    out = np.zeros((2, 3), np.int64)
    with pytest.raises(ValueError, match="out of range"):
        split_quads(positions, np.array([0, 1, 2, 7]), np.array([0]), np.array([0]), out)
    with pytest.raises(ValueError, match="out of range"):
        split_quads(positions, np.array([0, 1, 2, 0]), np.array([1]), np.array([0]), out)
    with pytest.raises(ValueError, match="out of range"):
        split_quads(positions, np.array([0, 1, 2, 0]), np.array([0]), np.array([1]), out)


def test_many_polygons_in_one_batch_stay_in_place():
    # 300 concave polygons of 5..40 corners in one mesh, interleaved with quads and triangles
    rng = np.random.default_rng(21)
    polys, positions, start = [], [], 0
    for k in rng.integers(3, 41, 300):
        k = int(k)
        xy = star_polygon(rng.random(k) + 0.2, np.where(np.arange(k) % 2, 0.3, 1.0) + 0.2 * rng.random(k))
        positions.append(rotate_into_3d(xy, k))
        polys.append(list(range(start, start + k)))
        start += k
    mesh = Mesh.from_polygons(np.concatenate(positions), polys)
    out = no_warnings(triangulate, mesh)
    check_carried_through(mesh, out)


def test_random_point_soup_polygon_is_cut_quickly_and_warned():
    import time

    xy = np.random.default_rng(4).random((20000, 2))
    t0 = time.perf_counter()
    (tri, messages) = caught_warnings(triangulate_polygon, xy)
    assert time.perf_counter() - t0 < 5.0       # near-linear fallback (was quadratic: minutes)
    assert tri.shape == (19998, 3)
    assert np.array_equal(np.unique(tri), np.arange(20000))
    assert messages and messages[0].startswith("1 polygon(s) are not simple")
    # the signed areas still add up to the polygon's signed (shoelace) area
    assert abs(signed_areas(xy, tri).sum() - shoelace(xy)) <= 1e-9 * np.abs(signed_areas(xy, tri)).sum()


def test_quality_prefers_rounder_ears_on_a_convex_40_gon():
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    xy = np.stack([np.cos(t), np.sin(t)], 1)

    def min_angles(tri):
        p = xy[tri]
        out = []
        for i in range(3):
            u, v = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
            out.append(np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(1))))
        return np.min(out, axis=0)

    fan = min_angles(triangulate_polygon(xy))
    best = min_angles(triangulate_polygon(xy, quality=True))
    # the fan from corner 0: every triangle has the 4.5 degree apex angle; ears by largest
    # minimum angle grow from 4.5 degree slivers to the big inner triangles
    assert np.allclose(fan, 4.5)
    assert best.mean() > 8.0 and best.min() >= 4.5 - 1e-9
    assert_exact_cover(xy, triangulate_polygon(xy, quality=True))


def test_zero_area_ngons_mixed_into_a_batch_keep_everyone_in_place():
    line = [[k, 2 * k, 0] for k in range(6)]                                  # zero area 6-gon
    dart = [[0, 0, 1], [4, 0, 1], [4, 4, 1], [2, 1, 1], [0, 4, 1], [-1, 2, 1]]  # concave 6-gon
    t = np.linspace(0, 2 * np.pi, 7, endpoint=False)
    round7 = np.column_stack([np.cos(t), np.sin(t), np.full(7, 2.0)])       # convex 7-gon
    positions = np.concatenate([line, dart, round7])
    mesh = Mesh.from_polygons(positions, [range(0, 6), range(6, 12), range(12, 19), range(0, 6)])
    out = no_warnings(triangulate, mesh)
    tri = out.corner_position.reshape(-1, 3)
    assert len(tri) == 4 + 4 + 5 + 4
    assert tri[:4].tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]      # fanned
    assert tri[13:].tolist() == tri[:4].tolist()
    assert tri[8:13].tolist() == [[12, 12 + j, 13 + j] for j in range(1, 6)]  # convex: fan
    dart_tri = tri[4:8] - 6
    xy = np.array(dart, float)[:, :2]
    assert_exact_cover(xy, dart_tri)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_batch_cuts_each_face_as_it_would_be_cut_alone(seed):
    """Face order, slots and corner mapping: one mesh of mixed faces (triangles, quads, convex,
    concave, zero-area, self-intersecting n-gons, shared and repeated positions) gives, face by
    face, exactly the triangles the face gets on its own."""
    rng = np.random.default_rng(seed)
    positions = rng.integers(0, 5, (40, 3)).astype(float)
    positions[:, 2] = np.where(rng.random(40) < 0.5, 0.0, positions[:, 2])
    faces = [rng.integers(0, 40, int(k)) for k in rng.integers(3, 12, 30)]
    # each face its own copy of the positions (shared and repeated values, but no shared indices):
    # faces sharing position indices may take other diagonals in a mesh (untangle_diagonals)
    faces = [face + 40 * i for i, face in enumerate(faces)]
    positions = np.tile(positions, (len(faces), 1))
    mesh = Mesh.from_polygons(positions, faces)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = triangulate(mesh)
        tri = out.corner_position.reshape(-1, 3)
        row = 0
        for face in faces:
            alone = triangulate(Mesh.from_polygons(positions, [face])).corner_position.reshape(-1, 3)
            assert np.array_equal(tri[row:row + len(face) - 2], alone)
            row += len(face) - 2
    assert row == len(tri)


# ------------------------------------------------------------------------------------ issue 11
CORPUS = __import__("pathlib").Path("/work/shared/corpus")


def manifold_summary(mesh):
    """(boundary edges, non-manifold edges, Euler number, duplicate triangles by positions)."""
    from meshtool.core.rows import unique_rows
    from meshtool.core.topology import topology_report

    report = topology_report(mesh)
    dup = 0
    if mesh.is_triangle_mesh() and mesh.n_faces:
        rows = np.sort(mesh.corner_position.reshape(-1, 3), axis=1).astype(np.float64)
        dup = mesh.n_faces - len(unique_rows(rows)[1])
    return report["boundary_edges"], report["nonmanifold_edges"], report["euler"], dup


def test_quads_folded_onto_each_other_keep_a_closed_mesh_manifold():
    # a pillow of three quads: A = (p, x, q, v) and B = (p, v, q, y) folded onto each other at the
    # valence-2 vertex v (suzanne's f 71 197 139 138 / f 71 138 139 198), closed by C = (p, y, q, x).
    # All three quads' first diagonal is p-q: six triangles on one edge, two pairs back to back
    p, q, x, y, v = range(5)
    positions = [[0, 0, 0], [2, 0, 0], [1, 1, 0], [1, -1, 0], [1, 0, 0.5]]
    mesh = Mesh.from_polygons(positions, [[p, x, q, v], [p, v, q, y], [p, y, q, x]])
    assert manifold_summary(mesh) == (0, 0, 2, 0)
    out = no_warnings(triangulate, mesh)
    assert manifold_summary(out) == (0, 0, 2, 0)
    # each quad took its other diagonal (x-v, v-y, y-x), its triangles in place
    assert out.corner_position.reshape(-1, 3).tolist() == [[x, q, v], [x, v, p], [v, q, y], [v, y, p],
                                                          [y, q, x], [y, x, p]]


def test_a_quad_diagonal_that_is_an_edge_elsewhere_takes_the_other_diagonal():
    # quad (a, b, c, d) closed by the triangles (a, c, b) and (a, d, c): its diagonal a-c is their
    # shared edge. Split along b-d the surface is the tetrahedron abcd
    a, b, c, d = range(4)
    positions = [[0, 0, 0], [1, 0, 1], [1, 1, 0], [0, 1, 1]]
    mesh = Mesh.from_polygons(positions, [[a, b, c, d], [a, c, b], [a, d, c]])
    assert manifold_summary(mesh) == (0, 0, 2, 0)
    for quality in (False, True):
        out = no_warnings(triangulate, mesh, quality=quality)
        assert manifold_summary(out) == (0, 0, 2, 0)
        assert out.corner_position.reshape(-1, 3)[:2].tolist() == [[b, c, d], [b, d, a]]
        assert signed_volume(out) == pytest.approx(1 / 3, rel=1e-12)


def test_the_manifold_repair_re_cuts_an_ngon_from_another_corner():
    # the same closing with a convex pentagon (a, b, c, d, e) fanned from a: its diagonal a-c is
    # the edge of the two triangles, so it is fanned from another corner
    t = np.linspace(0, 2 * np.pi, 5, endpoint=False)
    positions = np.column_stack([np.cos(t), np.sin(t), 0.3 * np.cos(2 * t)])
    mesh = Mesh.from_polygons(positions, [[0, 1, 2, 3, 4], [0, 2, 1], [0, 4, 3, 2]])
    assert manifold_summary(mesh) == (0, 0, 2, 0)
    out = no_warnings(triangulate, mesh)
    assert manifold_summary(out) == (0, 0, 2, 0)
    assert out.corner_position.reshape(-1, 3)[:3].tolist() == [[1, 2, 3], [1, 3, 4], [1, 4, 0]]


def test_copies_of_a_polygon_and_self_touching_polygons_keep_their_cut():
    square = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    mesh = Mesh.from_polygons(square, [[0, 1, 2, 3], [0, 1, 2, 3]])
    assert no_warnings(triangulate, mesh).corner_position.tolist() == [0, 1, 2, 0, 2, 3] * 2


@pytest.mark.parametrize("name", ["suzanne", "beast"])
def test_corpus_meshes_stay_manifold(name):
    path = CORPUS / f"{name}.obj"
    if not path.exists():
        pytest.skip(f"{path} not present")
    mesh = meshtool.read_obj(path)
    boundary, nonmanifold, euler, _ = manifold_summary(mesh)
    assert nonmanifold == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # beast has polygons that are not simple
        out = triangulate(mesh)
    assert manifold_summary(out) == (boundary, 0, euler, 0)
    assert (boundary, euler) == {"suzanne": (42, 2), "beast": (0, 2)}[name]
    # every triangle is cut from its own face's corners, and carries them
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        corners, tri_count, _ = triangulate_corners(mesh)
    face = np.repeat(np.arange(mesh.n_faces), tri_count)
    assert ((corners >= mesh.face_start[face, None]) & (corners < mesh.face_start[face + 1, None])).all()
    for attr in ("corner_position", "corner_texcoord", "corner_normal"):
        assert np.array_equal(getattr(out, attr), getattr(mesh, attr)[corners.ravel()])


def test_same_triangles_at_every_scale(meshtool_cli, tmp_path):
    rng = np.random.default_rng(11)
    star = rotate_into_3d(star_polygon(1 + rng.random(40), np.where(np.arange(40) % 2, 0.4, 1.0)
                                       + 0.2 * rng.random(40)), 3)
    dart6 = [[0, 0, 1], [4, 0, 1.1], [4, 4, 1.3], [2, 1, 1], [0, 4, 0.9], [-1, 2, 1]]
    dart4 = [[0, 0, 0], [2, 0, 0], [2, 2, 0], [1.5, 0.5, 0]]            # takes the diagonal 1-3
    folded = [[0, 0, 0], [1, 0, 0.7], [1, 1, 0], [0, 1, 0.6]]
    positions = np.concatenate([star, dart6, np.add(dart4, 10), np.add(folded, -5)]) * 1.37
    faces = [range(40), range(40, 46), range(46, 50), range(50, 54)]
    unit = no_warnings(triangulate, Mesh.from_polygons(positions, faces)).corner_position
    for scale in (1e77, 1e-300, 1e300):
        scaled = no_warnings(triangulate, Mesh.from_polygons(positions * scale, faces)).corner_position
        assert np.array_equal(scaled, unit), scale
        for quality in (False, True):
            xy = positions[40:46, :2] * scale
            assert np.array_equal(triangulate_polygon(xy, quality), triangulate_polygon(xy / scale, quality))
            cw = xy[::-1].copy()
            assert np.array_equal(triangulate_polygon(cw, quality), triangulate_polygon(cw / scale, quality))
    # the command: a concave polygon around 1e77 (its squares overflowed: exit 4)
    obj = tmp_path / "big.obj"
    obj.write_text("".join(f"v {x * 1e77!r} {y * 1e77!r} {z * 1e77!r}\n" for x, y, z in dart6)
                   + "f 1 2 3 4 5 6\n")
    code, _, stderr = meshtool_cli("triangulate", obj, "-o", tmp_path / "out.obj")
    assert code == 0, stderr
    alone = triangulate(Mesh.from_polygons(dart6, [range(6)])).corner_position
    assert np.array_equal(meshtool.read_obj(tmp_path / "out.obj").corner_position, alone)
    assert np.array_equal(alone + 40, unit[3 * 38:3 * 42])


def assert_big_chain(tri, n):
    """assert_chain for big polygons, vectorized: every side once in its direction, every
    diagonal once each way."""
    assert tri.shape == (n - 2, 3) and tri.min() >= 0 and tri.max() < n
    a = tri.reshape(-1)
    b = np.roll(tri, -1, axis=1).reshape(-1)
    key = a * n + b
    assert len(np.unique(key)) == len(key)
    side = b == (a + 1) % n
    assert side.sum() == n
    assert np.isin(b[~side] * n + a[~side], key[~side]).all()


@pytest.mark.parametrize("quality", [False, True])
def test_faces_repeating_a_few_positions_are_cut_in_linear_time(quality):
    import time

    n = 400_000
    m = Mesh.from_polygons([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [np.arange(n) % 3])     # f 1 2 3 1 2 3 ...
    t0 = time.perf_counter()
    out, _ = caught_warnings(triangulate, m, quality=quality)
    assert time.perf_counter() - t0 < 5.0          # was 49 s (quadratic)
    assert out.n_faces == n - 2
    assert set(np.unique(out.corner_position).tolist()) == {0, 1, 2}
    # the face winds n // 3 times around the unit triangle: its triangles' signed areas add up to that
    assert face_vectors(out)[:, 2].sum() == pytest.approx(face_vectors(m)[0, 2], rel=1e-12)
    assert face_vectors(m)[0, 2] == n // 3
    # n - 2 triangles of the face's own corners, every side once, every diagonal once each way
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        corners, _, _ = triangulate_corners(m, quality)
    assert_big_chain(corners, n)


def test_other_degenerate_faces_are_cut_in_near_linear_time():
    import time

    n = 100_000                                    # each took 3 to 15 s before (quadratic)
    rng = np.random.default_rng(3)
    k = n // 3
    angle = np.linspace(0, 2 * np.pi, 2 * k, endpoint=False).reshape(k, 2)
    petals = np.zeros((k, 3, 2))
    petals[:, 1] = np.stack([np.cos(angle[:, 0]), np.sin(angle[:, 0])], 1)
    petals[:, 2] = np.stack([np.cos(angle[:, 1]), np.sin(angle[:, 1])], 1)
    cases = {
        "flower: loops through one centre": petals.reshape(-1, 2),
        "corners on 5 places": rng.random((5, 2))[rng.integers(0, 5, n)],
        "corners on 50 places": rng.random((50, 2))[rng.integers(0, 50, n)],
        "all collinear": np.stack([np.arange(n) % 1000, np.zeros(n)], 1).astype(float),
        "all on one point": np.zeros((n, 2)),
    }
    for name, xy in cases.items():
        for quality in (False, True):
            t0 = time.perf_counter()
            tri, _ = caught_warnings(triangulate_polygon, xy, quality)
            assert time.perf_counter() - t0 < 5.0, name
            assert_big_chain(tri, len(xy))
