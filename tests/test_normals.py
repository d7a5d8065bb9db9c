"""meshtool normals: Newell face normals, weighted vertex normals, split normals, the CLI."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from meshes import cube

import meshtool
from meshtool import Mesh
from meshtool.core.geometry import FaceGeometry, face_vectors
from meshtool.core.native import load
from meshtool.errors import UsageError
from meshtool.ops import normals as N
from meshtool.ops.normals.backends import fans_native, resolve
from meshtool.ops.normals.geometry import face_geometry
from meshtool.ops.normals.store import distinct

NATIVE = resolve("auto") is not None  # the kernel is compiled
needs_native = pytest.mark.skipif(not NATIVE, reason="native extension not built")


# ------------------------------------------------------------------------------------ meshes
def uv_sphere(n_lat: int, n_lon: int, triangles=False) -> Mesh:
    """Unit sphere: pole vertices with triangle fans, quads between the rings."""
    theta = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    pos = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    r = lambda i, j: 1 + i * n_lon + (j % n_lon)  # noqa: E731
    south = len(pos) - 1
    faces = [[0, r(0, j), r(0, j + 1)] for j in range(n_lon)]
    for i in range(n_lat - 2):
        for j in range(n_lon):
            q = [r(i, j), r(i + 1, j), r(i + 1, j + 1), r(i, j + 1)]
            faces += [q[:3], [q[0], q[2], q[3]]] if triangles else [q]
    faces += [[south, r(n_lat - 2, j + 1), r(n_lat - 2, j)] for j in range(n_lon)]
    return Mesh.from_polygons(pos, faces)


def bumpy_grid(n: int, m: int, seed=0, closed_cylinder=False):
    """(positions (V, 3), quads (F, 4)): a wavy height field (or a wavy cylinder) of quads."""
    rng = np.random.default_rng(seed)
    if closed_cylinder:
        a = np.linspace(0, 2 * np.pi, m, endpoint=False)
        z = np.linspace(0, 2, n)
        zz, aa = np.meshgrid(z, a, indexing="ij")
        rr = 1 + 0.1 * np.sin(3 * aa) * np.cos(2 * zz)
        pos = np.stack([rr * np.cos(aa), rr * np.sin(aa), zz], -1).reshape(-1, 3)
        cols = m
    else:
        x, y = np.meshgrid(np.linspace(0, 1, m), np.linspace(0, 1, n))
        h = 0.2 * np.sin(3 * x) * np.cos(2 * y) + 0.01 * rng.standard_normal(x.shape)
        pos = np.stack([x, y, h], -1).reshape(-1, 3)
        cols = m
    quads = []
    for i in range(n - 1):
        for j in range(m if closed_cylinder else m - 1):
            jn = (j + 1) % m
            quads.append([i * cols + j, i * cols + jn, (i + 1) * cols + jn, (i + 1) * cols + j])
    return pos, np.array(quads)


def distinct_normals_per_position(mesh: Mesh) -> np.ndarray:
    """int (V,) how many distinct normal indices the corners at each position use."""
    pairs = np.unique(np.stack([mesh.corner_position, mesh.corner_normal], 1), axis=0)
    return np.bincount(pairs[:, 0], minlength=len(mesh.positions))


def corner_vectors(mesh: Mesh) -> np.ndarray:
    return mesh.normals[mesh.corner_normal]


def assert_clean_output(before: Mesh, after: Mesh):
    """Unit normals, each stored once, on every corner; everything else exactly unchanged."""
    after.validate()
    assert (after.corner_normal >= 0).all()
    assert np.isfinite(after.normals).all()
    np.testing.assert_allclose(np.linalg.norm(after.normals, axis=1), 1.0, atol=1e-12)
    assert len(np.unique(after.normals, axis=0)) == len(after.normals)
    diff = set(before.differences(after)) - {"normals", "corner_normal"}
    assert not diff, diff


# ------------------------------------------------------------------------------------ faces
def test_face_normals_newell_concave_and_nonplanar():
    # an L-shaped (concave) hexagon in the plane z = 0, counter-clockwise seen from +z
    L = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], float)
    # a slightly non-planar quad: its Newell normal is the average plane's normal
    q = np.array([[0, 0, 0], [1, 0, 0.01], [1, 1, 0], [0, 1, 0.01]], float)
    mesh = Mesh.from_polygons(np.vstack([L, q, L[::-1] + [5, 0, 0]]),
                              [np.arange(6), 6 + np.arange(4), 10 + np.arange(6)])
    n = N.face_normals(mesh)
    np.testing.assert_allclose(n[0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(n[2], [0, 0, -1], atol=1e-15)  # reversed order: flipped
    assert N.angular_deviation(n[1:2], [[0, 0, 1]])[0] < 1.0
    # the Newell vector's length is twice the area: L has area 3
    assert np.linalg.norm(face_vectors(mesh)[0]) == pytest.approx(6.0)


def test_triangle_fast_path_equals_geometry_face_vectors():
    pos, quads = bumpy_grid(6, 7)
    mesh = Mesh.from_triangles(pos, np.concatenate([quads[:, :3], quads[:, [0, 2, 3]]]))
    for backend in ("auto", "numpy"):
        geom = FaceGeometry(mesh, backend=backend)
        assert np.array_equal(geom.vectors, face_vectors(mesh))  # bit for bit
        assert np.array_equal(geom.vectors, face_vectors(mesh, backend))


def test_corner_angles_concave_polygon_sum():
    L = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], float)
    mesh = Mesh.from_polygons(L, [np.arange(6)])
    a = N.corner_angles(mesh)
    assert a.sum() == pytest.approx(4 * np.pi)  # (6 - 2) pi
    assert a[3] == pytest.approx(1.5 * np.pi)   # the reflex corner
    np.testing.assert_allclose(np.delete(a, 3), np.pi / 2)


# ------------------------------------------------------------------------------------ the cases
@pytest.mark.parametrize("triangles", [False, True])
def test_cube_crease_30_gives_three_normals_per_position(triangles):
    mesh = cube(triangles)
    out = N.normals(mesh, crease=30)
    assert_clean_output(mesh, out)
    assert (distinct_normals_per_position(out) == 3).all()
    assert len(out.normals) == 6
    # each corner's normal is its face's normal
    cf = mesh.corner_face()
    np.testing.assert_array_equal(corner_vectors(out), N.face_normals(mesh)[cf])


@pytest.mark.parametrize("triangles", [False, True])
def test_cube_crease_180_gives_one_normal_per_position(triangles):
    mesh = cube(triangles)
    out = N.normals(mesh, crease=180)  # angle weights: every face counts 90 degrees at a corner
    assert_clean_output(mesh, out)
    assert (distinct_normals_per_position(out) == 1).all()
    assert len(out.normals) == 8
    expected = (mesh.positions - 0.5) / np.linalg.norm(mesh.positions - 0.5, axis=1, keepdims=True)
    np.testing.assert_allclose(corner_vectors(out), expected[mesh.corner_position], atol=1e-15)


@pytest.mark.parametrize("weight, bound, order", [("uniform", 1e-3, 3.5), ("angle", 0.1, 3.5),
                                                   ("area", 1.5, 1.8)])
def test_sphere_normals_match_analytic(weight, bound, order):
    """On a UV sphere (quads, triangle fans at the poles) the error falls with the grid spacing:
    second order for angle weights (fourth for uniform on this symmetric grid); area weights are
    only first order, biased at the rings next to the poles where small fan triangles meet
    larger quads."""
    errors = []
    for n in (16, 32):
        mesh = uv_sphere(n, 2 * n)
        errors.append(N.angular_deviation(N.vertex_normals(mesh, weight), mesh.positions).max())
        out = N.normals(mesh, weight=weight)  # corner mode, nothing sharp: the same normals
        written = N.angular_deviation(corner_vectors(out), mesh.positions[mesh.corner_position])
        assert written.max() == pytest.approx(errors[-1], abs=1e-9)
    assert errors[1] < bound and errors[0] / errors[1] > order, errors


def test_sphere_angle_weights_equal_for_quads_and_triangles():
    quads, tris = uv_sphere(12, 20), uv_sphere(12, 20, triangles=True)
    dev = N.angular_deviation(N.vertex_normals(quads, "angle"), N.vertex_normals(tris, "angle"))
    assert dev.max() < 1e-12


def test_quads_and_their_triangulation_agree_with_area_weights():
    """Area weights sum the faces' Newell vectors; a quad's equals the sum of its two triangles'
    along either diagonal. So at a vertex every incident quad of which is cut through that vertex,
    the quad mesh and its triangulation agree exactly: checkerboard diagonals make that hold at
    every other vertex, non-planar bumpy quads included."""
    pos, quads = bumpy_grid(9, 11, seed=3)
    i, j = np.divmod(np.arange(len(quads)), 10)
    through_0 = (i + j) % 2 == 0  # diagonal 0-2 on even cells, 1-3 on odd ones
    tri = np.concatenate([np.where(through_0[:, None], quads[:, [0, 1, 2]], quads[:, [1, 2, 3]]),
                          np.where(through_0[:, None], quads[:, [0, 2, 3]], quads[:, [1, 3, 0]])])
    qmesh, tmesh = Mesh.from_polygons(pos, quads), Mesh.from_triangles(pos, tri)
    nq, nt = N.vertex_normals(qmesh, "area"), N.vertex_normals(tmesh, "area")
    # vertices on the diagonal of every incident quad: grid (r, c) with r + c even
    r, c = np.divmod(np.arange(len(pos)), 11)
    on_all = (r + c) % 2 == 0
    assert N.angular_deviation(nq[on_all], nt[on_all]).max() < 1e-12
    # elsewhere the triangulation drops half of some quads: a real difference (the test can fail)
    assert N.angular_deviation(nq[~on_all], nt[~on_all]).max() > 1e-3


def test_planar_quads_and_triangulation_agree_with_area_weights_on_a_prism():
    """A regular prism (planar rectangles): each side's two triangles have the quad's normal, and
    with the same diagonal on every side each interior vertex keeps 1.5 quads of area per side."""
    a = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    pos = np.concatenate([np.stack([np.cos(a), np.sin(a), np.full(8, z)], 1) for z in (0, 1, 2, 3)])
    quads = np.array([[k * 8 + j, k * 8 + (j + 1) % 8, (k + 1) * 8 + (j + 1) % 8, (k + 1) * 8 + j]
                      for k in range(3) for j in range(8)])
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    nq = N.vertex_normals(Mesh.from_polygons(pos, quads), "area")
    nt = N.vertex_normals(Mesh.from_triangles(pos, tri), "area")
    interior = slice(8, 24)
    assert N.angular_deviation(nq[interior], nt[interior]).max() < 1e-12
    np.testing.assert_allclose(nq[interior], pos[interior] * [1, 1, 0], atol=1e-12)


def _box_with_triangulated_top(seed: int) -> Mesh:
    """A box whose flat top is a 5x5 grid of cells, each split along a random diagonal."""
    rng = np.random.default_rng(seed)
    g = np.linspace(0, 1, 6)
    x, y = np.meshgrid(g, g, indexing="ij")
    top = np.stack([x.ravel(), y.ravel(), np.ones(36)], 1)
    bottom = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    pos = np.vstack([top, bottom])
    idx = lambda i, j: i * 6 + j  # noqa: E731
    faces = []
    for i in range(5):
        for j in range(5):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            faces += [[a, b, c], [a, c, d]] if rng.random() < 0.5 else [[a, b, d], [b, c, d]]
    B = [36, 37, 38, 39]
    faces.append([B[0], B[3], B[2], B[1]])  # bottom, facing -z
    # four sides: each a polygon from the bottom edge up along the top's boundary row
    faces.append([B[0], B[1]] + [idx(i, 0) for i in range(5, -1, -1)])
    faces.append([B[1], B[2]] + [idx(5, j) for j in range(5, -1, -1)])
    faces.append([B[2], B[3]] + [idx(i, 5) for i in range(6)])
    faces.append([B[3], B[0]] + [idx(0, j) for j in range(6)])
    return Mesh.from_polygons(pos, faces)


def test_angle_weights_do_not_depend_on_how_a_flat_region_is_triangulated():
    m1, m2 = _box_with_triangulated_top(1), _box_with_triangulated_top(2)
    assert not np.array_equal(m1.corner_position, m2.corner_position)
    a1, a2 = N.vertex_normals(m1, "angle"), N.vertex_normals(m2, "angle")
    assert N.angular_deviation(a1, a2).max() < 1e-12
    # the top's rim vertices (where the flat region meets the sides) see it at a total of 90 or
    # 180 degrees however it is cut; uniform and area weights do depend on the cut there
    for w in ("uniform", "area"):
        assert N.angular_deviation(N.vertex_normals(m1, w), N.vertex_normals(m2, w)).max() > 1.0


OBJ_GROUPS = b"""\
v 0 0 0
v 1 0 0.2
v 2 0 0
v 0 1 0.1
v 1 1 0.4
v 2 1 0.1
v 0 2 0
v 1 2 0.2
v 2 2 0
s 1
f 1 2 5 4
f 4 5 8 7
s 2
f 2 3 6 5
f 5 6 9 8
"""


def test_smoothing_groups_split_exactly_where_they_change():
    mesh = meshtool.parse_obj(OBJ_GROUPS)
    out = N.normals(mesh)
    assert_clean_output(mesh, out)
    counts = distinct_normals_per_position(out)
    # the middle column (positions 2, 5, 8 in 1-based OBJ numbering) is where groups 1 and 2 meet
    np.testing.assert_array_equal(counts, [1, 2, 1, 1, 2, 1, 1, 2, 1])
    # each side's normals are those of its own group alone
    cn = corner_vectors(out)
    for group in (1, 2):
        faces = np.flatnonzero(mesh.face_smoothing == group)
        alone = N.vertex_normals(mesh.select_faces(faces), "angle")
        corners = np.flatnonzero(np.repeat(mesh.face_smoothing == group, mesh.face_degrees()))
        np.testing.assert_allclose(cn[corners], alone[mesh.corner_position[corners]], atol=1e-15)
    # ignoring the groups: one normal per position
    flat = N.normals(mesh, smoothing_groups=False)
    assert (distinct_normals_per_position(flat) == 1).all()
    # no `s` statement at all says nothing: the same as ignoring them
    no_s = meshtool.parse_obj(OBJ_GROUPS.replace(b"s 1\n", b"").replace(b"s 2\n", b""))
    assert np.array_equal(corner_vectors(N.normals(no_s)), corner_vectors(flat))


def test_s_off_face_is_flat_and_crease_applies_within_a_group():
    text = OBJ_GROUPS.replace(b"s 2\n", b"s off\n")
    mesh = meshtool.parse_obj(text)
    out = N.normals(mesh)
    cf = mesh.corner_face()
    off = mesh.face_smoothing[cf] == 0
    np.testing.assert_array_equal(corner_vectors(out)[off], N.face_normals(mesh)[cf[off]])
    # the off faces (right column) are flat: every corner of theirs its own face normal
    np.testing.assert_array_equal(distinct_normals_per_position(out), [1, 2, 1, 1, 3, 2, 1, 2, 1])
    # within group 1 the edge between its two faces is sharp at a small enough crease
    fn = N.face_normals(mesh)
    dihedral = N.angular_deviation(fn[:1], fn[1:2])[0]
    split = N.normals(mesh, crease=dihedral - 1e-6)
    kept = N.normals(mesh, crease=dihedral + 1e-6)
    g1 = mesh.face_smoothing[cf] == 1
    for position in (3, 4):  # positions 4 and 5 in the file: the shared edge of group 1
        at = g1 & (mesh.corner_position == position)
        assert len(np.unique(split.corner_normal[at])) == 2
        assert len(np.unique(kept.corner_normal[at])) == 1


def test_no_nan_with_degenerate_and_duplicate_faces():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.3],  # two proper triangles
                    [2, 0, 0], [3, 0, 0],                          # collinear with 1: zero area
                    [5, 5, 5], [6, 6, 6], [7, 7, 7]], float)       # a vertex set with only a sliver
    faces = [[0, 1, 2], [1, 3, 2],
             [1, 4, 5],            # degenerate: collinear
             [0, 1, 1, 2],         # repeats a position
             [0, 1, 2],            # duplicate face
             [0, 2, 1],            # duplicate, flipped: cancels the first at 0, 1, 2 (uniform)
             [6, 7, 8]]            # collinear: a vertex with only degenerate faces
    mesh = Mesh.from_polygons(pos, faces)
    for mode in N.MODES:
        for weight in N.WEIGHTS:
            for crease in (0.0, 30.0, 180.0):
                with pytest.warns(meshtool.MeshtoolWarning, match="5 vertices have only degenerate"):
                    out, report = N.normals_with_report(mesh, weight=weight, crease=crease, mode=mode)
                assert_clean_output(mesh, out)
                assert report["degenerate_faces"] == 2
    with pytest.warns(meshtool.MeshtoolWarning):
        out = N.normals(mesh, mode="vertex", weight="uniform")
    cn = corner_vectors(out)
    # the all-degenerate vertices get the documented fallback
    np.testing.assert_array_equal(cn[mesh.corner_position >= 6], np.tile(N.FALLBACK_NORMAL, (3, 1)))
    # vertex 4 (only the zero-area face) likewise; vertex 1 is not: it has proper faces
    assert np.array_equal(N.vertex_normals(mesh, "uniform")[4], N.FALLBACK_NORMAL)


def test_cancelled_sum_falls_back_to_largest_face():
    # a big face (+z) and a small one (-z) at vertex 0: with uniform weights they cancel exactly
    pos = np.array([[0, 0, 0], [3, 0, 0], [0, 3, 0], [1, 0, 0], [0, 1, 0]], float)
    mesh = Mesh.from_polygons(pos, [[0, 1, 2], [0, 4, 3]])
    out, report = N.normals_with_report(mesh, weight="uniform", mode="vertex")
    assert report["cancelled"] == 1
    np.testing.assert_array_equal(N.vertex_normals(mesh, "uniform")[0], [0, 0, 1])
    # area weights do not cancel there, and give the big face's side as well
    assert N.vertex_normals(mesh, "area")[0] @ [0, 0, 1] == pytest.approx(1.0)
    # a face and its flipped duplicate cancel everywhere: still unit normals, no NaN
    twin = Mesh.from_polygons(pos[:3], [[0, 1, 2], [0, 2, 1]])
    for mode in N.MODES:
        assert_clean_output(twin, N.normals(twin, mode=mode))


def test_degenerate_corner_takes_its_fans_normal():
    # a fan around vertex 0; one of its faces is a zero-area sliver (1, 2, collinear with 0)
    pos = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0.5], [-1, 0, 0.2]], float)
    faces = [[0, 1, 3], [0, 3, 4], [0, 2, 1]]  # the last: 0, 2, 1 are collinear
    mesh = Mesh.from_polygons(pos, faces)
    with pytest.warns(meshtool.MeshtoolWarning, match="1 vertex has only degenerate"):  # vertex 2
        out = N.normals(mesh)
    cn = corner_vectors(out)
    fan = N.vertex_normals(mesh.select_faces([0, 1]), "angle")[0]
    at0 = np.flatnonzero(mesh.corner_position == 0)
    np.testing.assert_allclose(cn[at0], np.tile(fan, (3, 1)), atol=1e-15)


def test_nonmanifold_edges_and_pinch_vertices_split():
    # three triangles on the edge 0-1: every fan at 0 and 1 is its own face
    pos = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0.1], [0.5, 0, 1]], float)
    mesh = Mesh.from_polygons(pos, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    out, report = N.normals_with_report(mesh)
    assert report["nonmanifold_edges"] == 1
    np.testing.assert_array_equal(distinct_normals_per_position(out), [3, 3, 1, 1, 1])
    # two closed cones touching at their apex: two fans at the apex even with nothing sharp
    k = 6
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring_up = np.stack([np.cos(a), np.sin(a), np.ones(k)], 1)
    ring_dn = ring_up * [1, 1, -1]
    pos = np.vstack([[0, 0, 0], ring_up, ring_dn, [0, 0, 1], [0, 0, -1]])
    faces = []
    for j in range(k):
        jn = (j + 1) % k
        faces += [[0, 1 + j, 1 + jn], [1 + jn, 1 + j, 13], [0, 7 + jn, 7 + j], [7 + j, 7 + jn, 14]]
    pinch = Mesh.from_polygons(pos, faces)
    counts = distinct_normals_per_position(N.normals(pinch))
    assert counts[0] == 2 and (counts[1:] == 1).all()
    assert N.corner_fans(pinch)[0] == len(pos) + 1


def test_inconsistent_orientation_links_across_the_edge():
    # a flat strip of two quads, the second wound the other way: with a crease of 180 the
    # normals are averaged across (they cancel at the shared edge, where the largest face wins)
    pos = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], float)
    mesh = Mesh.from_polygons(pos, [[0, 1, 4, 3], [1, 2, 5, 4][::-1]])
    n_fans, fan = N.corner_fans(mesh)
    assert n_fans == 4 + 2  # shared edge: one fan at 1 and one at 4 spanning both faces
    out = N.normals(mesh)
    assert_clean_output(mesh, out)
    # at a crease below 180 the flipped face meets its neighbour at 180 degrees: sharp
    assert N.corner_fans(mesh, crease=90)[0] == 8


def test_results_equal_libigl_on_triangle_meshes():
    igl = pytest.importorskip("igl")
    from meshtool.refs.normals import igl_vertex_normals

    pos, quads = bumpy_grid(12, 13, seed=5)
    meshes = [Mesh.from_triangles(pos, np.concatenate([quads[:, :3], quads[:, [0, 2, 3]]])),
              uv_sphere(10, 17, triangles=True), cube(True)]
    rng = np.random.default_rng(0)
    jitter = meshes[1].copy()
    jitter.positions = jitter.positions + 0.05 * rng.standard_normal(jitter.positions.shape)
    meshes.append(jitter)
    for mesh in meshes:
        for w in N.WEIGHTS:
            ours, theirs = N.vertex_normals(mesh, w), igl_vertex_normals(mesh, w)
            assert N.angular_deviation(ours, theirs).max() < 1e-9, (mesh, w)
            out = N.normals(mesh, weight=w, mode="vertex")
            assert N.angular_deviation(corner_vectors(out), theirs[mesh.corner_position]).max() < 1e-9
    assert igl is not None


def test_split_normals_equal_vtk():
    pytest.importorskip("pyvista")
    from meshtool.refs.normals import VTK_TOLERANCE, vtk_corner_normals

    mesh = _box_with_triangulated_top(4)
    rng = np.random.default_rng(1)
    mesh.positions = mesh.positions + 0.02 * rng.standard_normal(mesh.positions.shape)
    for crease in (10.0, 30.0, 80.0, 180.0):
        theirs, original = vtk_corner_normals(mesh, crease)
        assert np.array_equal(original, mesh.corner_position)
        ours = N.corner_normals(mesh, "uniform", crease, smoothing_groups=False)
        assert N.angular_deviation(ours, theirs).max() < VTK_TOLERANCE
    assert len(np.unique(N.corner_normals(mesh, "uniform", 30.0), axis=0)) > len(mesh.positions)


# ------------------------------------------------------------------------------------ output
def test_modes_vertex_and_face():
    mesh = uv_sphere(6, 8)
    v = N.normals(mesh, mode="vertex")
    assert_clean_output(mesh, v)
    assert len(v.normals) == len(mesh.positions)
    assert (distinct_normals_per_position(v) == 1).all()
    f = N.normals(mesh, mode="face")
    assert_clean_output(mesh, f)
    cf = mesh.corner_face()
    per_face = np.unique(np.stack([cf, f.corner_normal], 1), axis=0)
    assert len(per_face) == mesh.n_faces  # one index per face
    np.testing.assert_allclose(corner_vectors(f), N.face_normals(mesh)[cf], atol=0)


def test_keep_leaves_existing_normals_alone():
    mesh = cube()
    mesh.normals = np.array([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0], [0.0, 0.0, 1.0]])
    mesh.corner_normal = np.full(mesh.n_corners, -1, dtype=np.int64)
    mesh.corner_normal[:4] = [1, 1, 2, 0]
    out = N.normals(mesh, crease=30, keep=True)
    out.validate()
    np.testing.assert_array_equal(out.normals[:3], mesh.normals)  # the table keeps its entries
    np.testing.assert_array_equal(out.corner_normal[:4], [1, 1, 2, 0])
    filled = corner_vectors(out)[4:]
    np.testing.assert_array_equal(filled, N.face_normals(mesh)[mesh.corner_face()[4:]])
    # +z already sits in the table (entry 0): reused, not appended again
    assert len(out.normals) == 3 + 4  # +x, -y, +y, -z appended
    assert (out.corner_normal[np.flatnonzero(mesh.corner_face() == 5)] == 0).all()
    # without --keep the old table is replaced
    assert len(N.normals(mesh, crease=30).normals) == 6


def test_distinct_normals_exact_first_appearance_and_zero_sign():
    rng = np.random.default_rng(0)
    base = rng.standard_normal((50, 3))
    rows = base[rng.integers(0, 50, 400)]
    rows[3] = [0.0, -0.0, 1.0]  # -0.0 and 0.0 are one value, stored as +0.0
    rows[5] = [0.0, 0.0, 1.0]
    table, inverse = distinct(rows)
    np.testing.assert_array_equal(table[inverse], rows + 0.0)
    assert len(table) == len(np.unique(rows + 0.0, axis=0))
    assert inverse[3] == inverse[5] and not np.signbit(table[inverse[3]]).any()
    # first-appearance order
    first = [int(np.flatnonzero(inverse == k)[0]) for k in range(len(table))]
    assert first == sorted(first)


def test_bad_arguments():
    mesh = cube()
    with pytest.raises(UsageError, match="weight must be one of uniform, area, angle, not 'cotan'"):
        N.normals(mesh, weight="cotan")
    with pytest.raises(UsageError, match="crease must be an angle in degrees between 0 and 180, not 200"):
        N.normals(mesh, crease=200)
    with pytest.raises(UsageError, match="backend must be one of auto, native, numpy, not 'gpu'"):
        N.normals(mesh, backend="gpu")
    for call in (lambda: N.vertex_normals(mesh, "cotan"), lambda: N.corner_fans(mesh, -1),
                 lambda: N.corner_normals(mesh, crease=float("nan")), lambda: N.face_normals(mesh, "x"),
                 lambda: N.corner_angles(mesh, backend="x"), lambda: N.corner_fans(mesh, "wide")):
        with pytest.raises(UsageError):
            call()
    assert issubclass(UsageError, ValueError) and UsageError.exit_code == 2
    with pytest.raises(UsageError, match="mode must be one of corner, vertex, face, not 'wedge'"):
        N.normals(mesh, mode="wedge")


def test_empty_and_faceless_meshes():
    empty = Mesh()
    assert N.normals(empty).n_corners == 0
    pts = Mesh(positions=np.zeros((3, 3)))
    assert np.array_equal(N.vertex_normals(pts), np.zeros((3, 3)))


def test_public_api_name():
    assert meshtool.normals is N.normals


# ------------------------------------------------------------------------------------ CLI
def test_cli_writes_normals_and_reports(tmp_path, meshtool_cli):
    src = tmp_path / "in.obj"
    src.write_bytes(OBJ_GROUPS)
    dst = tmp_path / "out.obj"
    code, out, err = meshtool_cli("normals", src, "-o", dst, "--crosscheck")
    assert code == 0, err
    mesh = meshtool.parse_obj(OBJ_GROUPS)
    # 12 fans, 7 distinct normals: a fan of one face takes that face's normal exactly (3 fans per
    # face share it), and the two 2-face fans of each group are equal by symmetry
    assert len(N.normals(mesh).normals) == 7
    assert "normals: 16 of 16 corners set, 7 distinct normals" in err
    assert "12 fans, 2 sharp, 8 boundary, 0 non-manifold edges" in err
    assert "crosscheck: vertex normals" in err and "split normals" in err
    result = meshtool.read_obj(dst)
    assert_clean_output(mesh, result)
    np.testing.assert_allclose(corner_vectors(result), corner_vectors(N.normals(mesh)), atol=1e-15)


def test_cli_pipeline_and_options(meshtool_cli):
    code, out, err = meshtool_cli("normals", "--mode", "face", "-q", input=OBJ_GROUPS)
    assert code == 0 and err == ""
    result = meshtool.parse_obj(out)
    assert len(result.normals) == 4
    code, out, err = meshtool_cli("normals", "--crease", "181", input=OBJ_GROUPS)
    assert code == 2 and "crease" in err


def test_cli_bad_input_exit_3_and_no_output(tmp_path, meshtool_cli):
    src = tmp_path / "bad.obj"
    src.write_bytes(b"v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    dst = tmp_path / "out.obj"
    code, out, err = meshtool_cli("normals", src, "-o", dst)
    assert code == 3
    assert err.startswith("meshtool: error: ") and "bad.obj:3" in err and "Traceback" not in err
    assert not dst.exists()


def test_cli_crosscheck_failure_exits_1(tmp_path, monkeypatch):
    from click.testing import CliRunner

    import meshtool.refs.normals as refs
    from meshtool.cli import main

    monkeypatch.setattr(refs, "IGL_TOLERANCE", -1.0)  # nothing can pass
    src = tmp_path / "cube.obj"
    meshtool.write_obj(cube(True), src)
    res = CliRunner().invoke(main, ["normals", str(src), "-o", str(tmp_path / "o.obj"), "--crosscheck"])
    assert res.exit_code == 1
    assert "FAIL" in res.output


# ------------------------------------------------------------------------------------ native kernel
def _messy_mesh(seed: int) -> Mesh:
    """A wavy grid of triangles and quads with flipped, duplicated, degenerate and repeating faces
    and random smoothing groups: everything the fan kernel has to agree with the numpy reference on."""
    rng = np.random.default_rng(seed)
    pos, quads = bumpy_grid(7, 8, seed=seed)
    pos = pos + 0.05 * rng.standard_normal(pos.shape)
    faces = []
    for q in quads:
        r = rng.random()
        if r < 0.4:
            faces.append(list(q))
        elif r < 0.8:
            faces += [list(q[[0, 1, 2]]), list(q[[0, 2, 3]])]
        else:
            faces += [list(q[[0, 1, 3]]), list(q[[1, 2, 3]])]
    for k in rng.choice(len(faces), 6, replace=False):
        faces[k] = faces[k][::-1]                      # inconsistent orientation
    faces += [faces[k] for k in rng.choice(len(faces), 3)]  # duplicates: non-manifold edges
    a, b = quads[5][0], quads[5][1]
    mid = len(pos)
    pos = np.vstack([pos, (pos[a] + pos[b]) / 2])      # a zero-area sliver on the edge a-b
    faces.append([a, mid, b])
    faces.append([quads[9][0], quads[9][1], quads[9][1], quads[9][2]])  # repeats a position
    faces.append([mid, mid, mid])                      # all corners at one position
    mesh = Mesh.from_polygons(pos, faces)
    mesh.face_smoothing = rng.integers(0, 3, mesh.n_faces).astype(np.int32)
    return mesh


def _same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    pairs = np.unique(np.stack([a, b], 1), axis=0)
    return len(pairs) == len(np.unique(a)) == len(np.unique(b))


def _assert_backends_agree(mesh, weight, crease, groups):
    """The native kernel and the numpy definition: the same fans, the same counts, the same split
    normals (to 1e-12), all unit."""
    runs = {}
    for backend in ("native", "numpy"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
            _, report = N.normals_with_report(mesh, weight, crease, groups, backend=backend)
        del report["normals"]  # distinct normals: rounding may tell two apart on one side only
        runs[backend] = (N.corner_fans(mesh, crease, groups, backend=backend)[1],
                         N.corner_normals(mesh, weight, crease, groups, backend=backend), report)
    (fan_a, n_a, st_a), (fan_b, n_b, st_b) = runs["native"], runs["numpy"]
    assert _same_partition(fan_a, fan_b)
    assert st_a == st_b
    np.testing.assert_allclose(n_a, n_b, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(n_a, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
@needs_native
def test_native_fans_equal_numpy_reference(seed):
    mesh = _messy_mesh(seed)
    for weight in N.WEIGHTS:
        for crease in (0.0, 25.0, 180.0):
            for groups in (True, False):
                _assert_backends_agree(mesh, weight, crease, groups)


OBJ_EVERYTHING = b"""\
mtllib box.mtl
o thing
v 0 0 0
v 1 0 0 1.0 0.5 0.25
v 1 1 0
v 0 1 0
v 0 0 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
g bottom
usemtl red
s 1
f 1/1/1 4/4 3/3/1 2/2
g side
usemtl blue
s 2
f 1/1 2/2 5/3
l 1 2 3
p 4 5
"""


def test_everything_but_normals_is_kept(tmp_path, meshtool_cli):
    src = tmp_path / "in.obj"
    src.write_bytes(OBJ_EVERYTHING)
    mesh = meshtool.parse_obj(OBJ_EVERYTHING)
    for args in ([], ["--keep"], ["--mode", "face", "--crease", "10"], ["--no-smoothing-groups"]):
        code, out, err = meshtool_cli("normals", src, *args)
        assert code == 0, err
        result = meshtool.parse_obj(out)
        assert_clean_output(mesh, result)
        assert result.n_lines == 1 and result.n_points == 1 and result.mtllibs == ["box.mtl"]
        assert result.material_names == ["red", "blue"] and result.group_names == ["bottom", "side"]
    # --keep: the two corners that had `vn 1` still point at (0, 0, -1), entry 0 of the table
    code, out, err = meshtool_cli("normals", src, "--keep")
    kept = meshtool.parse_obj(out)
    assert kept.corner_normal[[0, 2]].tolist() == [0, 0]
    np.testing.assert_array_equal(kept.normals[0], [0, 0, -1])


@needs_native
def test_native_kernel_rejects_inconsistent_arrays():
    native = resolve("native")
    geometry = load("meshtool.core._geometry")
    none_i, none_f = np.zeros(0, np.int32), np.zeros(0)
    ok_cp, ok_fs = np.array([0, 1, 2]), np.array([0, 3])
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)

    def fans(cp, fs, n_faces, given=True):
        rec = np.tile([0.0, 0.0, 1.0, 1.0], (n_faces if given else 0, 1))
        d = np.zeros(n_faces if given else 0, np.uint8)
        return native.corner_fans(cp, fs, pos, rec, d, none_f, none_i, -1.0, False, 0, True)

    cases = [(np.array([0, 1, 5]), ok_fs, 1),      # position out of range
             (np.array([0, -1, 2]), ok_fs, 1),     # negative position
             (ok_cp, np.array([0, 2]), 1),         # face_start does not reach C
             (ok_cp, np.array([0, 3, 3]), 2),      # an empty face
             (ok_cp, ok_fs, 2)]                    # per-face rows != F
    for cp, fs, n_faces in cases:
        with pytest.raises(ValueError, match="corner_fans"):
            fans(cp, fs, n_faces)
        if n_faces == 1 or fs[-1] != 3:  # the same connectivity checks in every kernel
            with pytest.raises(ValueError, match="corner_fans"):
                fans(cp, fs, n_faces, given=False)
            with pytest.raises(ValueError):
                native.vertex_normals(cp, fs, pos, 0)
            with pytest.raises(ValueError):
                geometry.face_geometry(cp, fs, pos, True, True)
    with pytest.raises(ValueError):
        native.corner_fans(ok_cp, ok_fs, pos, np.zeros((0, 4)), np.zeros(0, np.uint8), none_f,
                           none_i, -1.0, False, 7, True)  # no such weight
    assert (native.WEIGHT_UNIFORM, native.WEIGHT_AREA, native.WEIGHT_ANGLE) == (0, 1, 2)
    row, table, stats = fans(ok_cp, ok_fs, 1)
    assert row.tolist() == [0, 0, 0] and table.tolist() == [[0, 0, 1]]
    # 3 fans, one distinct normal, 3 boundary edges
    assert stats == {"fans": 3, "cancelled": 0, "fallback": 0, "sharp_edges": 0, "boundary_edges": 3,
                     "nonmanifold_edges": 0, "degenerate_faces": 0}


@pytest.mark.parametrize("k", [300, 1200])
@needs_native
def test_native_fans_high_valence_vertex(k):
    """A disc fanned from its centre by k triangles, wavy so that a crease splits it into
    sectors: 300 corners at the centre take the O(k) edge matching, 1200 (more than it takes)
    the sorted edge slots (heap sort) and the union-find; a degenerate sliver at the centre also
    sends it there."""
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    rim = np.stack([np.cos(a), np.sin(a), 0.3 * np.sin(6 * a)], 1)
    pos = np.vstack([[0, 0, 0], rim])
    faces = [[0, 1 + j, 1 + (j + 1) % k] for j in range(k)]
    disc = Mesh.from_polygons(pos, faces)
    sliver = Mesh.from_polygons(np.vstack([pos, [2 * rim[0]]]), faces + [[0, 1, k + 1]])
    for mesh in (disc, sliver):
        for crease in (180.0, 1.0, 0.5):
            _assert_backends_agree(mesh, "angle", crease, True)
    assert N.corner_fans(disc)[0] == 1 + k  # the centre is one fan, each rim vertex one
    assert N.corner_fans(disc, crease=0.5)[0] > 1 + k


@pytest.mark.parametrize("seed", range(3))
def test_messy_meshes_agree_with_vtk(seed):
    """Flipped, duplicated (non-manifold) and degenerate faces: the crosscheck against VTK passes
    with the documented exclusions (degenerate faces, crease ties) and compares most corners."""
    pytest.importorskip("pyvista")
    from meshtool.refs.normals import crosscheck_vtk

    mesh = _messy_mesh(seed)
    mesh.face_smoothing[:] = 0
    for crease in (180.0, 40.0, 10.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
            out = N.normals(mesh, weight="uniform", crease=crease)
        split = N.corner_normals(mesh, "uniform", crease, smoothing_groups=False)
        results = crosscheck_vtk(mesh, split, out, "corner", "uniform", crease)
        assert [r["ok"] for r in results] == [True, True], results
        compared = int(results[1]["note"].split()[0])
        assert compared > 0.85 * mesh.n_corners


def _random_polygon_mesh(data_seed: int, n_positions: int, n_faces: int) -> Mesh:
    rng = np.random.default_rng(data_seed)
    pos = rng.integers(-2, 3, size=(n_positions, 3)).astype(float)  # coarse: many coplanar, collinear
    faces = [rng.integers(0, n_positions, size=rng.integers(3, 6)) for _ in range(n_faces)]
    mesh = Mesh.from_polygons(pos, faces)
    mesh.face_smoothing = rng.integers(0, 3, mesh.n_faces).astype(np.int32)
    return mesh


def test_degenerate_corner_adopts_the_lowest_fan():
    """Position 1 of this random mesh: the corner of degenerate face 0 touches two proper fans,
    {29, 48} across edge (1, 11) and {41} across edge (1, 5). By the definition it takes the
    lowest-numbered fan, {29, 48}; the kernel used to take the fan of the lowest corner it touched
    (41) instead (hypothesis seed 38928; both backends now agree)."""
    mesh = _random_polygon_mesh(38928, 12, 13)
    assert mesh.corner_face()[0] == 0 and N.face_normals(mesh)[0].tolist() == [0, 0, 0]
    assert mesh.corner_position[[0, 29, 41, 48]].tolist() == [1, 1, 1, 1]
    backends = ("native", "numpy") if NATIVE else ("numpy",)
    for backend in backends:
        n_fans, fan = N.corner_fans(mesh, 180.0, smoothing_groups=False, backend=backend)
        assert n_fans == 29
        assert fan[0] == fan[29] == fan[48] != fan[41]
        normals = N.corner_normals(mesh, "uniform", 180.0, smoothing_groups=False, backend=backend)
        np.testing.assert_array_equal(normals[0], normals[29])
    if NATIVE:
        _assert_backends_agree(mesh, "uniform", 180.0, False)


def test_polygon_corner_turning_along_its_face_normal_is_not_reflex():
    """Position 2 of this random mesh: corners 23 and 25 of degenerate face 5 (1 2 8 2) touch no
    proper fan (both their edges have face 5 on both sides: folds), so they are orphans and take
    the angle-weighted vertex normal of position 2, over corners 28, 36, 46, 52 and 57. Corner 57
    of the non-planar quad 13 (6 5 2 9) has edges (2, 3, 1) and (-1, 3, 1): their cross product
    (0, -3, 9) is exactly perpendicular to the face's Newell vector (0, -9, -3), so the corner does
    not turn against the face: its angle is atan2(sqrt(90), 8), not the reflex 2 pi minus that.
    The kernel, computing polygon angles in its vertex pass, tested the turn against the rounded
    unit normal instead (a dot of -4e-16) and took the reflex angle (hypothesis seed 2998)."""
    mesh = _random_polygon_mesh(2998, 11, 14)
    cf = mesh.corner_face()
    assert cf[[23, 25, 57]].tolist() == [5, 5, 13]
    assert mesh.corner_position[[23, 25, 28, 36, 46, 52, 57]].tolist() == [2] * 7
    assert mesh.corner_position[55:59].tolist() == [6, 5, 2, 9]
    pos = mesh.positions
    turn = np.cross(pos[9] - pos[2], pos[5] - pos[2])
    assert turn.tolist() == [0, -3, 9] and turn @ [0, -9, -3] == 0
    backends = ("native", "numpy") if NATIVE else ("numpy",)
    angle_57 = np.arctan2(np.sqrt(90.0), 8.0)
    for backend in backends:
        unit = N.face_normals(mesh, backend=backend)
        assert unit[5].tolist() == [0, 0, 0]
        np.testing.assert_allclose(unit[13], np.array([0, -3, -1]) / np.sqrt(10), atol=1e-15)
        angles = N.corner_angles(mesh, backend=backend)
        assert angles[57] == pytest.approx(angle_57, abs=1e-15)
        proper = [28, 36, 46, 52, 57]
        total = (angles[proper, None] * unit[cf[proper]]).sum(axis=0)
        expected = total / np.linalg.norm(total)
        np.testing.assert_allclose(expected, [0.58537402, 0.73917381, -0.33310558], atol=1e-8)
        for crease in (0.0, 180.0):
            _, fan = N.corner_fans(mesh, crease, smoothing_groups=False, backend=backend)
            for c in (23, 25, 28, 36, 46, 52, 57):  # every corner at position 2 is a fan alone
                assert np.flatnonzero(fan == fan[c]).tolist() == [c]
            normals = N.corner_normals(mesh, "angle", crease, smoothing_groups=False, backend=backend)
            np.testing.assert_allclose(normals[[23, 25]], [expected, expected], atol=1e-12)
            np.testing.assert_allclose(normals[57], unit[13], atol=0)
        np.testing.assert_allclose(N.vertex_normals(mesh, "angle", backend=backend)[2], expected,
                                   atol=1e-12)
    if NATIVE:
        _assert_backends_agree(mesh, "angle", 0.0, False)


def test_random_topology_native_equals_reference_and_never_nan():
    """Random faces over a few lattice positions: repeated corners, folds, non-manifold fans,
    zero-area faces everywhere. Both fan implementations agree and the output stays clean."""
    hypothesis = pytest.importorskip("hypothesis")
    from hypothesis import strategies as st

    @hypothesis.settings(max_examples=60, deadline=None)
    # fans of a degenerate corner touching two proper fans: the kernel took the fan of the lowest
    # corner it touched, not the lowest fan (test_degenerate_corner_adopts_the_lowest_fan)
    @hypothesis.example(38928, 12, 13, "uniform", 180.0, False)
    # the kernel's own polygon corner angles took a corner turning exactly along its face normal
    # as reflex (test_polygon_corner_turning_along_its_face_normal_is_not_reflex)
    @hypothesis.example(2998, 11, 14, "angle", 0.0, False)
    @hypothesis.example(34963, 11, 12, "angle", 0.0, False)   # the same bug, found by a clean CI run
    @hypothesis.given(st.integers(0, 2**32 - 1), st.integers(3, 12), st.integers(1, 25),
                      st.sampled_from(N.WEIGHTS), st.sampled_from([0.0, 20.0, 180.0]),
                      st.booleans())
    def check(seed, n_positions, n_faces, weight, crease, groups):
        mesh = _random_polygon_mesh(seed, n_positions, n_faces)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
            out = N.normals(mesh, weight=weight, crease=crease, smoothing_groups=groups)
        assert_clean_output(mesh, out)
        if NATIVE:
            _assert_backends_agree(mesh, weight, crease, groups)

    check()


# ------------------------------------------------------------------------------------ data/ meshes
def _data_mesh(data, name):
    path = data / name
    if not path.exists():
        pytest.skip(f"data/{name} not generated")
    return meshtool.read_obj(path)


def test_data_sphere_equals_libigl_and_the_files_normals(data):
    pytest.importorskip("igl")
    from meshtool.refs.normals import igl_vertex_normals

    mesh = _data_mesh(data, "sphere.obj")
    assert mesh.is_triangle_mesh()
    for w in N.WEIGHTS:
        assert N.angular_deviation(N.vertex_normals(mesh, w), igl_vertex_normals(mesh, w)).max() < 1e-9
    # the file's own normals are the analytic ones (written to 9 digits): close, not equal
    out = N.normals(mesh)
    assert_clean_output(mesh, out)
    assert N.angular_deviation(corner_vectors(out), corner_vectors(mesh)).max() < 1.0


def test_data_cube_hard_edges_give_the_files_face_normals(data):
    mesh = _data_mesh(data, "cube.obj")
    out = N.normals(mesh, crease=30)
    assert_clean_output(mesh, out)
    assert len(out.normals) == 6
    np.testing.assert_allclose(corner_vectors(out), corner_vectors(mesh), atol=1e-15)


def test_data_mixed_polygons_groups_and_flat_faces(data):
    mesh = _data_mesh(data, "mixed.obj")
    out = N.normals(mesh)
    assert_clean_output(mesh, out)
    cf = mesh.corner_face()
    fn = N.face_normals(mesh)
    # all its faces lie in planes z = 0 and z = 0.5 (the hexagons too: Newell handles the
    # collinear corners and the concave L): one direction, stored once
    np.testing.assert_allclose(fn, np.tile([0, 0, 1], (mesh.n_faces, 1)), atol=1e-15)
    np.testing.assert_array_equal(corner_vectors(out), fn[cf])
    assert len(out.normals) == 1
    # the fans still split where the groups change: position 3 of the file is in `s 1` faces and
    # in the `s 2` hexagon, position 6 in `s 1` faces and an `s off` face
    n_fans, fan = N.corner_fans(mesh)
    for position, groups in ((2, {1, 2}), (5, {0, 1})):
        at = mesh.corner_position == position
        assert set(mesh.face_smoothing[cf[at]].tolist()) == groups
        by_group = {g: set(fan[at & (mesh.face_smoothing[cf] == g)].tolist()) for g in groups}
        a, b = by_group.values()
        assert not a & b
    assert n_fans > len(np.unique(mesh.corner_position))


def test_data_lines_and_points_only(data):
    mesh = _data_mesh(data, "lines_points.obj")
    out = N.normals(mesh)
    assert out.n_lines == mesh.n_lines and out.n_points == mesh.n_points
    assert not set(mesh.differences(out)) - {"normals"}


def test_numpy_fallback_path_gives_the_same_output():
    """backend="numpy" (what runs without the native extension): same normals, clean output."""
    mesh = _messy_mesh(3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
        native = N.normals(mesh, crease=30)
        reference = N.normals(mesh, crease=30, backend="numpy")
    assert_clean_output(mesh, reference)
    np.testing.assert_allclose(corner_vectors(reference), corner_vectors(native), atol=1e-12)


# ------------------------------------------------------------------------------------ native paths
@pytest.mark.parametrize("seed", range(3))
@needs_native
def test_native_geometry_and_vertex_normals_equal_numpy_reference(seed):
    for mesh in (_messy_mesh(seed), _random_polygon_mesh(seed, 9, 30), uv_sphere(7, 9, triangles=True)):
        native = FaceGeometry(mesh, angles=True, backend="native")
        numpy = FaceGeometry(mesh, angles=True, backend="numpy")
        assert native.is_triangles == numpy.is_triangles
        np.testing.assert_array_equal(native.degenerate, numpy.degenerate)
        np.testing.assert_allclose(native.unit, numpy.unit, atol=1e-15)
        np.testing.assert_allclose(native.length, numpy.length, rtol=1e-14)
        np.testing.assert_allclose(native.angles, numpy.angles, atol=1e-14)
        for weight in N.WEIGHTS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
                runs = [N.normals_with_report(mesh, weight, mode="vertex", backend=b)[1]
                        for b in ("native", "numpy")]
            assert runs[0] == runs[1]  # cancelled sums, fallbacks, degenerate faces, normals
            a = N.vertex_normals(mesh, weight, backend="native")
            np.testing.assert_allclose(a, N.vertex_normals(mesh, weight, backend="numpy"), atol=1e-12)
            np.testing.assert_array_equal(N.vertex_normals(mesh, weight), a)


@needs_native
def test_native_threads_geometry_and_output_modes_agree_bit_for_bit():
    """The kernel's result does not depend on its threads, on whether the face geometry is
    given or computed in its first pass (angles in the vertex pass), or on the output form."""
    native = resolve("native")
    pos, quads = bumpy_grid(30, 40, seed=3, closed_cylinder=True)
    tri = Mesh.from_triangles(pos, np.concatenate([quads[:, :3], quads[:, [0, 2, 3]]]))
    tri.face_smoothing = (np.arange(tri.n_faces) % 97 < 60).astype(np.int32)
    for mesh in (tri, _messy_mesh(4), Mesh.from_polygons(pos, quads)):
        for weight in N.WEIGHTS:
            geom = face_geometry(mesh, angles=weight == "angle")
            for crease in (180.0, 12.0):
                for groups in (True, False):
                    runs = [fans_native(native, mesh, weight, crease, groups, dedup, g, False, t)
                            for dedup in (False, True) for g in (None, geom) for t in (1, 2)]
                    for dedup_runs in (runs[:4], runs[4:]):
                        for table, row, stats in dedup_runs[1:]:
                            np.testing.assert_array_equal(row, dedup_runs[0][1])
                            np.testing.assert_array_equal(table, dedup_runs[0][0])
                            assert stats == dedup_runs[0][2]
                    fans, fan, _ = runs[0]
                    table, row, _ = runs[4]
                    np.testing.assert_array_equal(table[row], fans[fan] + 0.0)
                    assert len(table) == len(np.unique(table, axis=0))
                    for t in (1, 2):
                        rows = fans_native(native, mesh, weight, crease, groups, False,
                                           corner_rows=True, threads=t)[0]
                        np.testing.assert_array_equal(rows, fans[fan])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", meshtool.MeshtoolWarning)
                out = N.normals(mesh, weight, 12.0)
            np.testing.assert_array_equal(N.corner_normals(mesh, weight, 12.0),
                                          corner_vectors(out) + 0.0)


def test_concurrent_calls_share_no_scratch():
    """The kernels' scratch pool hands each call its own buffers: calls from several Python
    threads at once give exactly the results of the same calls one after the other."""
    import threading

    meshes = [uv_sphere(20 + 3 * i, 24 + 2 * i, triangles=i % 2 == 0) for i in range(6)]
    expected = [(N.normals(m, crease=20.0), N.vertex_normals(m, "area")) for m in meshes]
    results = [None] * len(meshes)

    def work(i):
        for _ in range(5):
            results[i] = (N.normals(meshes[i], crease=20.0), N.vertex_normals(meshes[i], "area"))

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(meshes))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for (out, vn), (want, want_vn) in zip(results, expected, strict=True):
        np.testing.assert_array_equal(out.normals, want.normals)
        np.testing.assert_array_equal(out.corner_normal, want.corner_normal)
        np.testing.assert_array_equal(vn, want_vn)


def test_cli_faceless_inputs_are_written_unchanged(tmp_path, meshtool_cli):
    """Lines and points only, or nothing at all: no normals to make, and no crash."""
    src = tmp_path / "lp.obj"
    src.write_bytes(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2 3\np 1\n")
    empty = tmp_path / "empty.obj"
    empty.write_bytes(b"")
    for path in (src, empty):
        for mode in ("corner", "vertex", "face"):
            code, out, err = meshtool_cli("normals", path, "--mode", mode)
            assert code == 0, err
            assert "0 of 0 corners set" in err
            again = meshtool.parse_obj(out)
            assert again.n_lines == (1 if path == src else 0) and again.n_faces == 0


# ------------------------------------------------------------------ scale invariance (issue 11)
@pytest.mark.parametrize("native", [True, False], ids=["native", "numpy"])
@pytest.mark.parametrize("scale", [1e100, 1e77, 1e-300, 1e-100, 2.0 ** 900, 2.0 ** -1000])
def test_normals_are_scale_invariant(data, native, scale):
    if native and not NATIVE:
        pytest.skip("native kernel not built")
    backend = "native" if native else "numpy"
    sphere = meshtool.read_obj(data / "sphere.obj")
    cube = meshtool.read_obj(data / "cube.obj")  # quads
    for mesh in (sphere, cube):
        scaled = mesh.replace(positions=mesh.positions * scale)
        for f in (lambda m: N.face_normals(m, backend), lambda m: N.vertex_normals(m, "area", backend),
                  lambda m: N.corner_normals(m, backend=backend),
                  lambda m: N.corner_normals(m, "uniform", crease=30.0, backend=backend)):
            unit, big = f(mesh), f(scaled)
            if np.log2(scale) == round(np.log2(scale)):
                # a power of two: computed at the same exact scale, bit for bit
                assert np.array_equal(big, unit)
            else:
                assert np.abs(big - unit).max() < 1e-14
        out = N.normals(scaled, backend=backend)
        assert np.allclose(np.linalg.norm(out.normals, axis=1), 1.0, atol=1e-15)
        assert len(out.normals) == len(N.normals(mesh, backend=backend).normals)


def test_cli_normals_of_quads_at_1e77_are_unit(tmp_path, data):
    from conftest import run_meshtool

    big = tmp_path / "big.obj"
    rc, _, err = run_meshtool("transform", data / "cube.obj", "--scale", "1e77", "-o", big)
    assert rc == 0, err
    rc, out, err = run_meshtool("normals", big, "--mode", "face")
    assert rc == 0, err
    vn = [ln for ln in out.decode().splitlines() if ln.startswith("vn ")]
    # the Newell vectors' squares overflowed (1e77^4): every normal was written as vn 0 0 0
    assert sorted(vn) == sorted(["vn -1 0 0", "vn 1 0 0", "vn 0 -1 0", "vn 0 1 0", "vn 0 0 -1", "vn 0 0 1"])
