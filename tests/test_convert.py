"""meshtool.convert / `meshtool convert`: layouts, welding, compact, round trips, crosscheck."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshtool
from meshtool import Mesh, MeshtoolWarning
from meshtool.core.rows import unique_values, weld_directions, weld_rows
from meshtool.ops.index import convert, convert_with_report

# ------------------------------------------------------------------------------------ meshes


def first_use_order(mesh: Mesh) -> Mesh:
    """The same mesh with positions, texcoords and normals renumbered in order of first use
    (face corners, then line corners, then points); the layout welding produces from a soup."""
    changes = {}
    for table, users in (("positions", ("corner_position", "line_position", "point_position")),
                         ("texcoords", ("corner_texcoord", "line_texcoord")),
                         ("normals", ("corner_normal",))):
        refs = np.concatenate([getattr(mesh, u) for u in users])
        refs = refs[refs >= 0]
        _, first = np.unique(refs, return_index=True)
        order = refs[np.sort(first)]
        mapping = np.full(len(getattr(mesh, table)), -1, np.int64)
        mapping[order] = np.arange(len(order))
        changes[table] = getattr(mesh, table)[order]
        if table == "positions":
            for extra in ("position_w", "colors"):
                if getattr(mesh, extra) is not None:
                    changes[extra] = getattr(mesh, extra)[order]
        for u in users:
            idx = getattr(mesh, u)
            # an attribute no corner has (empty table, every index -1) stays -1
            picked = mapping[np.maximum(idx, 0)] if len(mapping) else np.full(len(idx), -1)
            changes[u] = np.where(idx >= 0, picked, -1)
    return mesh.replace(**changes)


def seamed_cube() -> Mesh:
    """Unit cube: 8 positions, 6 quads, a UV cross layout with seams (14 texcoords), 6 normals."""
    p = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    n = np.array([[0, 0, -1], [0, 0, 1], [0, -1, 0], [0, 1, 0], [-1, 0, 0], [1, 0, 0]], float)
    # cross layout: a strip of 4 side faces (10 texcoords, seam at u = 0 / 1) + 2 caps of their own
    t = np.array([[i / 4, 1 / 3] for i in range(5)] + [[i / 4, 2 / 3] for i in range(5)]
                 + [[0.25, 0.0], [0.5, 0.0], [0.25, 1.0], [0.5, 1.0]], float)
    tq = [[10, 1, 2, 11], [6, 12, 13, 7], [0, 1, 6, 5], [2, 3, 8, 7], [4, 9, 8, 3], [1, 2, 7, 6]]
    tq[4] = [3, 8, 9, 4]
    tq[5] = [0, 5, 6, 1]
    nq = [[f] * 4 for f in range(6)]
    mesh = Mesh.from_polygons(p, quads, texcoords=t, face_texcoords=tq, normals=n, face_normals=nq)
    mesh.object_names = ["cube"]
    mesh.face_object[:] = 0
    mesh.material_names = ["red", "blue"]
    mesh.face_material[:] = [0, 0, 1, 1, 0, 1]
    mesh.face_smoothing[:] = [0, 0, 1, 1, 2, 2]
    return first_use_order(mesh.validate())


def mixed_mesh() -> Mesh:
    """Triangles, quads and a pentagon in two groups; corners with and without texcoords and
    normals; a polyline with texcoords, a second line, points (one on a position nothing else uses)."""
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [0, 2, 0],
                  [1, 2, 0], [2.5, 2, 0.5], [5, 5, 5], [6, 5, 5]], float)
    faces = [[0, 1, 4, 3], [1, 2, 5], [1, 5, 4], [3, 4, 7, 8, 6]]
    t = np.array([[0, 0], [0.5, 0], [1, 0], [0, 0.5], [0.5, 0.5], [1, 0.5]], float)
    ft = [[0, 1, 4, 3], [-1, -1, -1], [1, 5, 4], [3, 4, -1, -1, -1]]
    n = np.array([[0, 0, 1], [0, 0.6, 0.8]], float)
    fn = [[0, 0, 0, 0], [1, 1, 1], [-1, -1, -1], [0, 0, 0, 1, 1]]
    mesh = Mesh.from_polygons(p, faces, texcoords=t, face_texcoords=ft, normals=n, face_normals=fn)
    mesh.group_names = ["left", "right"]
    mesh.face_group[:] = [0, 0, 1, 1]
    mesh.material_names = ["m"]
    mesh.face_material[:] = [-1, 0, 0, 0]
    mesh.face_smoothing[:] = [1, 1, 0, 3]
    mesh.line_start = np.array([0, 3, 5], np.int64)
    mesh.line_position = np.array([0, 1, 2, 6, 7], np.int64)
    mesh.line_texcoord = np.array([0, 1, 2, -1, -1], np.int64)
    mesh.line_object = np.array([-1, -1], np.int32)
    mesh.line_group = np.array([0, 1], np.int32)
    mesh.line_material = np.array([-1, 0], np.int32)
    mesh.point_start = np.array([0, 2, 3], np.int64)
    mesh.point_position = np.array([9, 2, 10], np.int64)
    mesh.point_object = np.array([-1, -1], np.int32)
    mesh.point_group = np.array([1, 1], np.int32)
    mesh.point_material = np.array([-1, -1], np.int32)
    return first_use_order(mesh.validate())


def corner_values(mesh: Mesh):
    """What the file says at every corner, independent of the layout (NaN where absent)."""
    def take(table, idx, width):
        out = np.full((len(idx), width), np.nan)
        out[idx >= 0] = table[idx[idx >= 0]]
        return out
    return (mesh.positions[mesh.corner_position],
            take(mesh.texcoords, mesh.corner_texcoord, mesh.texcoords.shape[1]),
            take(mesh.normals, mesh.corner_normal, 3),
            mesh.positions[mesh.line_position],
            take(mesh.texcoords, mesh.line_texcoord, mesh.texcoords.shape[1]),
            mesh.positions[mesh.point_position])


def assert_same_surface(a: Mesh, b: Mesh):
    for x, y in zip(corner_values(a), corner_values(b), strict=True):
        np.testing.assert_array_equal(x, y)
    for name in ("face_start", "line_start", "point_start", "face_object", "face_group", "face_material",
                 "face_smoothing", "line_object", "line_group", "line_material", "point_object",
                 "point_group", "point_material"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.object_names, a.group_names, a.material_names) == \
        (b.object_names, b.group_names, b.material_names)


def counts(mesh: Mesh):
    return len(mesh.positions), len(mesh.texcoords), len(mesh.normals)


# ------------------------------------------------------------------------------------ layouts


def test_no_options_returns_the_mesh_itself():
    mesh = seamed_cube()
    assert convert(mesh) is mesh


@pytest.mark.parametrize("make", [seamed_cube, mixed_mesh])
def test_soup_then_weld_gives_back_the_multi_indexed_mesh(make):
    mesh = make()
    soup = convert(mesh, index="soup").validate()
    # every face corner, line corner and point its own position
    assert len(soup.positions) == mesh.n_corners + len(mesh.line_position) + len(mesh.point_position)
    assert len(np.unique(soup.corner_position)) == mesh.n_corners
    assert len(soup.texcoords) == (mesh.corner_texcoord >= 0).sum() + (mesh.line_texcoord >= 0).sum()
    assert len(soup.normals) == (mesh.corner_normal >= 0).sum()
    assert_same_surface(mesh, soup)
    back = convert(soup, weld=True).validate()
    assert counts(back) == counts(mesh)
    # a mesh in first-use order comes back array for array
    assert back.equals(mesh), back.differences(mesh)


def test_seamed_cube_counts():
    mesh = seamed_cube()
    assert counts(mesh) == (8, 14, 6)
    soup = convert(mesh, index="soup")
    assert counts(soup) == (24, 24, 24)
    single = convert(mesh, index="single")
    # 24 distinct (position, texcoord, normal) tuples: every corner of a cube with flat normals
    assert counts(single) == (24, 24, 24)
    welded, report = convert_with_report(soup, weld=True)
    assert report["positions"] == {"before": 24, "after": 8, "merged": 16, "unused_dropped": 0}
    assert report["texcoords"]["merged"] == 10 and report["normals"]["merged"] == 18


@pytest.mark.parametrize("make", [seamed_cube, mixed_mesh])
def test_single_then_multi_gives_back_the_original(make):
    mesh = make()
    single = convert(mesh, index="single").validate()
    nv = len(single.positions)
    assert len(single.texcoords) == nv and len(single.normals) == nv
    # every corner uses one index for all three attributes (or -1 for what it does not have)
    for attr in ("corner_texcoord", "corner_normal"):
        idx = getattr(single, attr)
        np.testing.assert_array_equal(idx[idx >= 0], single.corner_position[idx >= 0])
    has = single.line_texcoord >= 0
    np.testing.assert_array_equal(single.line_texcoord[has], single.line_position[has])
    # one vertex per distinct tuple (face corners, line corners, points; nothing is unused here)
    tuples = set(zip(mesh.corner_position, mesh.corner_texcoord, mesh.corner_normal, strict=True))
    tuples |= set(zip(mesh.line_position, mesh.line_texcoord, [-1] * len(mesh.line_position), strict=True))
    tuples |= {(p, -1, -1) for p in mesh.point_position}
    assert nv == len(tuples)
    assert_same_surface(mesh, single)
    back = convert(single, index="multi").validate()
    assert counts(back) == counts(mesh)
    assert back.equals(mesh), back.differences(mesh)


def test_single_fills_missing_attributes_with_zeros():
    mesh = mixed_mesh()
    single = convert(mesh, index="single")
    no_t = np.ones(len(single.positions), bool)
    no_t[single.corner_texcoord[single.corner_texcoord >= 0]] = False
    no_t[single.line_texcoord[single.line_texcoord >= 0]] = False
    assert no_t.any()
    np.testing.assert_array_equal(single.texcoords[no_t], 0.0)
    # a mesh without texcoords at all stays without them
    bare = Mesh.from_polygons([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    assert counts(convert(bare, index="single")) == (3, 0, 0)


def test_mixed_mesh_soup_counts():
    mesh = mixed_mesh()
    assert counts(mesh) == (11, 6, 2)
    # 15 face corners, 5 line corners, 3 points; 9 + 3 corners with texcoords; 12 with normals
    assert counts(convert(mesh, index="soup")) == (15 + 5 + 3, 9 + 3, 12)


def test_multi_merges_exact_duplicates_only_and_keeps_positions_order():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [-0.0, 0, 0], [1, 1e-15, 0]], float)
    mesh = Mesh.from_polygons(p, [[0, 1, 2], [3, 5, 4]])
    out, report = convert_with_report(mesh, index="multi")
    np.testing.assert_array_equal(out.positions, p[[0, 1, 2, 5]])
    np.testing.assert_array_equal(out.corner_position, [0, 1, 2, 1, 3, 0])
    assert report["positions"]["merged"] == 2


def test_unused_texcoords_and_normals_dropped_positions_kept():
    mesh = mixed_mesh()
    mesh = mesh.replace(positions=np.vstack([mesh.positions, [[9, 9, 9]]]),
                        texcoords=np.vstack([mesh.texcoords, [[0.7, 0.7]]]),
                        normals=np.vstack([mesh.normals, [[1, 0, 0]]]))
    out, report = convert_with_report(mesh, index="multi")
    assert counts(out) == (12, 6, 2)
    assert report["texcoords"]["unused_dropped"] == 1 and report["normals"]["unused_dropped"] == 1
    np.testing.assert_array_equal(out.positions[-1], [9, 9, 9])
    # soup and single keep the unused position, at the end
    for layout in ("soup", "single"):
        np.testing.assert_array_equal(convert(mesh, index=layout).positions[-1], [9, 9, 9])


def test_compact_considers_faces_lines_and_points():
    mesh = mixed_mesh()
    extra_p = np.array([[7, 7, 7], [8, 8, 8]])
    mesh = mesh.replace(positions=np.vstack([extra_p[:1], mesh.positions, extra_p[1:]]),
                        corner_position=mesh.corner_position + 1, line_position=mesh.line_position + 1,
                        point_position=mesh.point_position + 1,
                        texcoords=np.vstack([mesh.texcoords, [[0.9, 0.9]]]),
                        normals=np.vstack([[[1, 0, 0]], mesh.normals]),
                        corner_normal=np.where(mesh.corner_normal >= 0, mesh.corner_normal + 1, -1))
    out, report = convert_with_report(mesh, compact=True)
    assert counts(out) == (11, 6, 2)
    assert (report["positions"]["unused_dropped"], report["texcoords"]["unused_dropped"],
            report["normals"]["unused_dropped"]) == (2, 1, 1)
    # position 9 (index 10 now) is used only by a point, 6 and 7 also by a line: all kept
    assert_same_surface(mesh, out)
    single = convert(mesh, index="single", compact=True)
    # 13 distinct face-corner tuples, 4 more from the lines, 3 from the points; the 2 unused go
    assert len(single.positions) == len(single.texcoords) == len(single.normals) == 20


def test_colors_and_w_travel_with_positions():
    mesh = Mesh.from_polygons([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]], [[0, 1, 2], [3, 2, 1]])
    mesh.colors = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]], float)
    mesh.position_w = np.array([1, 2, 3, 1], float)
    soup = convert(mesh, index="soup")
    np.testing.assert_array_equal(soup.colors, mesh.colors[mesh.corner_position])
    np.testing.assert_array_equal(soup.position_w, [1, 2, 3, 1, 3, 2])
    back = convert(soup, weld=True)
    assert len(back.positions) == 3
    np.testing.assert_array_equal(back.colors, mesh.colors[:3])
    # same xyz, different colour: two vertices, also when welding with a tolerance
    mesh.colors[3] = [0.5, 0.5, 0.5]
    assert len(convert(mesh, weld=True, tolerance=0.1).positions) == 4


def test_lines_and_points_only():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]], float)
    mesh = Mesh(positions=p, line_start=np.array([0, 4], np.int64),
                line_position=np.array([0, 1, 2, 3], np.int64), line_texcoord=np.full(4, -1, np.int64),
                line_object=np.full(1, -1, np.int32), line_group=np.full(1, -1, np.int32),
                line_material=np.full(1, -1, np.int32), point_start=np.array([0, 1], np.int64),
                point_position=np.array([3], np.int64), point_object=np.full(1, -1, np.int32),
                point_group=np.full(1, -1, np.int32), point_material=np.full(1, -1, np.int32)).validate()
    out = convert(mesh, index="multi").validate()
    # the closed polyline 0 1 2 0 keeps its four corners (lines are not cyclic)
    np.testing.assert_array_equal(out.line_position, [0, 1, 2, 0])
    np.testing.assert_array_equal(out.point_position, [0])
    assert len(out.positions) == 3


# ------------------------------------------------------------------------------------ welding


def brute_force_greedy(points: np.ndarray, radius: float) -> np.ndarray:
    """The definition, by looking at every pair: each point joins the earliest cluster whose
    first point is within radius, else opens one. Returns the cluster of each point."""
    reps: list[int] = []
    out = np.empty(len(points), np.int64)
    for i, p in enumerate(points):
        for c, r in enumerate(reps):
            with np.errstate(over="ignore"):  # 1e300 apart: inf, not within
                near = np.sum((points[r] - p) ** 2) <= radius * radius
            if near:
                out[i] = c
                break
        else:
            out[i] = len(reps)
            reps.append(i)
    return out


def test_weld_at_tolerance_equal_to_grid_spacing_matches_the_definition():
    rng = np.random.default_rng(7)
    h = 0.25  # exactly representable: many pairs sit at distance exactly h, on cell boundaries
    g = np.stack(np.meshgrid(np.arange(8), np.arange(7), np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    exact_grid = g * h
    inverse, first = weld_rows(exact_grid, h)
    np.testing.assert_array_equal(inverse, brute_force_greedy(exact_grid, h))
    assert len(first) == len(np.unique(brute_force_greedy(exact_grid, h)))
    # jittered grid: neighbours at distance h +- 2 % in or out of the tolerance at random
    jittered = exact_grid + rng.uniform(-0.01, 0.01, exact_grid.shape) * h
    jittered = jittered[rng.permutation(len(jittered))]
    inverse, first = weld_rows(jittered, h)
    expected = brute_force_greedy(jittered, h)
    np.testing.assert_array_equal(inverse, expected)
    assert 30 < len(first) < len(jittered)  # something merged, not everything
    # every point within h of the point that stands for it
    assert np.linalg.norm(jittered - jittered[first[inverse]], axis=1).max() <= h


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(*[st.integers(-6, 6)] * 3), min_size=1, max_size=60),
       st.sampled_from([0.5, 1.0, 1.5, 2.0, 0.25]), st.integers(0, 2**32 - 1))
def test_weld_matches_the_definition_on_generated_points(cells, radius, seed):
    # lattice points at spacing 0.5: many pairs at exactly the tolerance, on cell boundaries
    points = np.array(cells, float) * 0.5
    rng = np.random.default_rng(seed)
    points = points + rng.choice([0.0, 1e-9, -1e-9], points.shape)
    inverse, first = weld_rows(points, radius)
    np.testing.assert_array_equal(inverse, brute_force_greedy(points, radius))
    np.testing.assert_array_equal(first, np.unique(inverse, return_index=True)[1])


def test_weld_far_from_the_origin_stays_linear_and_exact():
    import time

    # |x| / tolerance > 2**61: the float spacing there (1.9e-6) dwarfs the tolerance, so only
    # equal coordinates merge; these points must not all share one search cell (quadratic)
    x = 1e10 + np.arange(40000) * 2.0**-19
    far = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    far = np.vstack([far, far[::5]])
    start = time.perf_counter()
    inverse, first = weld_rows(far, 1e-12)
    assert time.perf_counter() - start < 2.0
    assert len(first) == 40000
    np.testing.assert_array_equal(inverse[40000:], np.arange(0, 40000, 5))
    # near the origin the same tolerance still merges; mixed scales in one call
    mixed = np.array([[0, 0, 0], [1e-20, 0, 0], [3e-20, 0, 0], [1, 0, 0], [1 + 2**-52, 0, 0],
                      [-1e300, 1, 1], [-1e300, 1, 1]])
    np.testing.assert_array_equal(weld_rows(mixed, 1.5e-20)[0], brute_force_greedy(mixed, 1.5e-20))
    np.testing.assert_array_equal(weld_rows(mixed, 1.5e-20)[0], [0, 0, 1, 2, 3, 4, 4])


def test_weld_on_a_line_does_not_chain():
    x = np.arange(11, dtype=float)[:, None] * np.array([[0.5, 0, 0]])
    inverse, first = weld_rows(x, 0.5)
    # greedy: 0 opens, 1 joins 0, 2 opens (1.0 from 0), 3 joins 2, ...
    np.testing.assert_array_equal(inverse, [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5])


def test_weld_jittered_grid_soup_restores_the_grid_mesh():
    rng = np.random.default_rng(3)
    n = 20
    spacing = 0.1
    ij = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    positions = np.column_stack([ij * spacing, np.zeros(len(ij))])
    k = np.arange(n - 1)
    a = (k[:, None] * n + k[None, :]).ravel()
    quads = np.stack([a, a + n, a + n + 1, a + 1], 1)
    grid = Mesh.from_polygons(positions, quads)
    soup = convert(grid, index="soup")
    soup.positions += rng.uniform(-1e-4, 1e-4, soup.positions.shape) * spacing
    # exact welding merges nothing, welding within 1 % of the spacing restores the grid
    assert len(convert(soup, weld=True).positions) == len(soup.positions)
    welded = convert(soup, weld=True, tolerance=0.01 * spacing)
    assert len(welded.positions) == n * n and welded.n_faces == (n - 1) ** 2
    assert len(np.unique(welded.corner_position.reshape(-1, 4), axis=0)) == (n - 1) ** 2


def test_weld_is_deterministic():
    rng = np.random.default_rng(1)
    p = rng.random((3000, 3))
    a = weld_rows(p, 0.05)
    b = weld_rows(p.copy(), 0.05)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    # clusters numbered by first occurrence
    assert (np.diff(a[1]) > 0).all() and a[0][0] == 0


def test_exact_duplicate_count_matches_igl():
    igl = pytest.importorskip("igl")
    rng = np.random.default_rng(5)
    values = rng.integers(0, 6, (4000, 3)).astype(float) / 4
    _, first = weld_rows(values, 0.0)
    sv, _, _ = igl.remove_duplicate_vertices(values, 0.0)
    assert len(first) == len(sv) == len(np.unique(values, axis=0))


def test_uv_and_normal_tolerances():
    angles = np.radians([0.0, 1.0, 2.5, 90.0])
    normals = np.column_stack([np.sin(angles), np.zeros(4), np.cos(angles)]) * [[1], [2], [1], [1]]
    assert len(weld_directions(normals, 0.0)[1]) == 4
    assert len(weld_directions(normals, 0.5)[1]) == 4
    np.testing.assert_array_equal(weld_directions(normals, 1.2)[0], [0, 0, 1, 2])
    np.testing.assert_array_equal(weld_directions(normals, 3.0)[0], [0, 0, 0, 1])
    zero = np.array([[0, 0, 0], [0, 0, 1e-300], [0, 0, 0]], float)
    np.testing.assert_array_equal(weld_directions(zero, 10)[0], [0, 1, 0])

    mesh = seamed_cube()
    soup = convert(mesh, index="soup")
    soup.texcoords += np.arange(len(soup.texcoords))[:, None] % 2 * 1e-7
    assert len(convert(soup, weld=True).texcoords) > 14
    assert len(convert(soup, weld=True, uv_tolerance=1e-6).texcoords) == 14


def test_collapsed_faces_dropped_and_repeated_corners_removed():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1e-9, 0, 0], [2, 0, 0]], float)
    # triangle 0 4 3 collapses (0 ~ 4), quad 0 1 2 4 loses its repeated last corner (4 ~ 0),
    # quad 0 4 1 5 loses corner 4 -> a triangle; the line 0 4 1 loses a corner
    faces = [[0, 4, 3], [0, 1, 2, 4], [0, 4, 1, 5], [1, 2, 3]]
    mesh = Mesh.from_polygons(p, faces, texcoords=np.zeros((1, 2)), face_texcoords=[[0] * 3, [0] * 4,
                                                                                    [0] * 4, [0] * 3])
    mesh.face_group[:] = [0, 1, 2, 3]
    mesh.group_names = list("abcd")
    mesh.line_start = np.array([0, 3, 5], np.int64)
    mesh.line_position = np.array([0, 4, 1, 0, 4], np.int64)
    mesh.line_texcoord = np.full(5, -1, np.int64)
    for name in ("line_object", "line_group", "line_material"):
        setattr(mesh, name, np.full(2, -1, np.int32))
    with pytest.warns(MeshtoolWarning, match="dropped 1 face.*dropped 1 line.*removed 3 repeated"):
        out, report = convert_with_report(mesh.validate(), weld=True, tolerance=1e-6)
    out.validate()
    assert (report["faces_dropped"], report["lines_dropped"], report["corners_removed"]) == (1, 1, 3)
    np.testing.assert_array_equal(out.face_start, [0, 3, 6, 9])
    np.testing.assert_array_equal(out.corner_position, [0, 1, 2, 0, 1, 4, 1, 2, 3])
    np.testing.assert_array_equal(out.face_group, [1, 2, 3])
    np.testing.assert_array_equal(out.line_position, [0, 1])


def test_single_with_weld():
    rng = np.random.default_rng(11)
    soup = convert(seamed_cube(), index="soup")
    soup.positions += rng.uniform(-1e-7, 1e-7, soup.positions.shape)
    single = convert(soup, index="single", weld=True, tolerance=1e-5).validate()
    assert counts(single) == (24, 24, 24)
    assert len(np.unique(single.positions.round(4), axis=0)) == 8


def test_empty_meshes():
    empty = Mesh()
    for layout in ("multi", "single", "soup"):
        out = convert(empty, index=layout, compact=True).validate()
        assert counts(out) == (0, 0, 0) and out.n_faces == 0
    only_points = Mesh(positions=np.zeros((3, 3)))
    assert len(convert(only_points, weld=True).positions) == 1
    assert len(convert(only_points, compact=True).positions) == 0


def test_alternating_face_dropped():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1e-12], [1, 0, 1e-12]], float)
    mesh = Mesh.from_polygons(p, [[0, 1, 2, 3]])
    with pytest.warns(MeshtoolWarning, match="dropped 1 face"):
        out = convert(mesh, weld=True, tolerance=1e-9)
    assert out.n_faces == 0


def test_bad_arguments():
    mesh = seamed_cube()
    with pytest.raises(ValueError, match="choose one"):
        convert(mesh, index="soup", weld=True)
    with pytest.raises(ValueError, match="index must be"):
        convert(mesh, index="double")
    with pytest.raises(ValueError, match="tolerance"):
        convert(mesh, weld=True, tolerance=-1)
    with pytest.raises(ValueError, match="needs weld=True"):
        convert(mesh, index="multi", uv_tolerance=0.1)


# ------------------------------------------------------------------------------------ hypothesis


@st.composite
def polygon_meshes(draw):
    """Meshes without duplicate or unused values, faces of 3 to 6 distinct positions, corners that
    have a texcoord and/or normal or not, a few groups; in first-use order."""
    nv = draw(st.integers(3, 12))
    cells = draw(st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4), st.integers(-4, 4)),
                          min_size=nv, max_size=nv, unique=True))
    positions = np.array(cells, float) * 0.5
    nt = draw(st.integers(1, 6))
    texcoords = np.column_stack([np.arange(nt) * 0.125, np.zeros(nt)])
    normals = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], float)
    nf = draw(st.integers(1, 8))
    faces, ft, fn = [], [], []
    for _ in range(nf):
        k = draw(st.integers(3, min(6, nv)))
        faces.append(draw(st.permutations(range(nv)))[:k])
        ft.append([draw(st.integers(-1, nt - 1)) for _ in range(k)])
        fn.append([draw(st.integers(-1, 2)) for _ in range(k)])
    mesh = Mesh.from_polygons(positions, faces, texcoords=texcoords, face_texcoords=ft, normals=normals,
                              face_normals=fn)
    mesh.group_names = ["g0", "g1"]
    mesh.face_group[:] = draw(st.lists(st.integers(-1, 1), min_size=nf, max_size=nf))
    mesh.face_smoothing[:] = draw(st.lists(st.integers(0, 3), min_size=nf, max_size=nf))
    mesh = convert(mesh.validate(), compact=True)
    return first_use_order(mesh)


@settings(max_examples=60, deadline=None)
@given(polygon_meshes())
def test_round_trips_on_generated_meshes(mesh):
    soup = convert(mesh, index="soup").validate()
    assert_same_surface(mesh, soup)
    back = convert(soup, weld=True).validate()
    assert back.equals(mesh), back.differences(mesh)
    single = convert(mesh, index="single").validate()
    assert len(single.positions) == len(set(zip(mesh.corner_position, mesh.corner_texcoord,
                                                mesh.corner_normal, strict=True)))
    assert_same_surface(mesh, single)
    again = convert(single, index="multi").validate()
    assert counts(again) == counts(mesh)
    assert again.equals(mesh), again.differences(mesh)


# ------------------------------------------------------------------------------------ CLI


def test_cli_plain_convert_is_read_and_write(tmp_path, meshtool_cli, data):
    out = tmp_path / "out.obj"
    code, _, err = meshtool_cli("convert", data / "mixed.obj", "-o", out)
    assert code == 0 and err == ""
    expected = meshtool.format_obj(meshtool.read_obj(data / "mixed.obj"))
    assert out.read_bytes() == expected


def test_cli_weld_reports_and_round_trips(tmp_path, meshtool_cli, data):
    soup = tmp_path / "soup.obj"
    code, _, err = meshtool_cli("convert", data / "cube.obj", "--index", "soup", "-o", soup)
    assert code == 0
    assert "positions 8 -> 24" in err
    code, out, err = meshtool_cli("convert", soup, "--weld", "--crosscheck")
    assert code == 0, err
    assert "positions 24 -> 8, 16 merged" in err
    assert "normals 24 -> 6, 18 merged" in err
    assert err.count("crosscheck:") == 4 and "FAIL" not in err
    assert "crosscheck: positions written vs igl.remove_duplicate_vertices: deviation 0" in err
    back = meshtool.parse_obj(out)
    original = meshtool.read_obj(data / "cube.obj")
    assert counts(back) == counts(original)
    assert_same_surface(original, back)


def test_cli_usage_errors(meshtool_cli, data):
    code, _, err = meshtool_cli("convert", data / "cube.obj", "--index", "soup", "--weld")
    assert code == 2 and "choose one" in err
    code, _, err = meshtool_cli("convert", data / "cube.obj", "--tolerance", "0.1")
    assert code == 2 and "need --weld" in err
    code, _, err = meshtool_cli("convert", data / "cube.obj", "--weld", "--tolerance", "-1")
    assert code == 2


def test_cli_warning_counts_dropped_faces(tmp_path, meshtool_cli):
    src = tmp_path / "thin.obj"
    src.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0.001 0\nf 1 2 3\nf 1 2 4\n")
    code, out, err = meshtool_cli("convert", src, "--weld", "--tolerance", "0.01")
    assert code == 0
    assert "meshtool: warning: convert: merging positions dropped 1 face(s)" in err
    assert "positions 4 -> 3, 1 merged" in err
    assert out.decode().count("\nf ") == 1


def test_crosscheck_fails_when_counts_differ(monkeypatch):
    from meshtool.refs import index as ref

    mesh = convert(seamed_cube(), index="soup")
    results = ref.crosscheck_convert(mesh, 0.0)
    assert all(r["ok"] for r in results) and len(results) == 3
    monkeypatch.setattr(ref, "igl_distinct_positions", lambda p, e=0.0: 7)
    results = ref.crosscheck_convert(mesh, 0.0)
    assert not results[0]["ok"] and results[0]["deviation"] == 1


def test_import_meshtool_stays_light():
    import subprocess
    import sys

    code = ("import sys, meshtool; meshtool.convert; meshtool.transform; "
            "print(any(m in sys.modules for m in ('igl', 'trimesh', 'scipy', 'vtk')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_no_warnings_for_clean_conversions():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for layout in ("multi", "single", "soup"):
            convert(mixed_mesh(), index=layout)


@pytest.mark.parametrize("name", ["cube.obj", "mixed.obj", "sphere.obj", "lines_points.obj"])
def test_round_trips_on_data_files(data, name):
    mesh = meshtool.read_obj(data / name)
    multi = convert(mesh, index="multi")  # drops the unused texcoords some of these files have
    for there in (convert(mesh, index="soup"), convert(mesh, index="single")):
        assert_same_surface(mesh, there)
        back = convert(there, weld=True).validate()
        assert counts(back) == counts(multi)
        assert_same_surface(mesh, back)


def test_cli_crosscheck_mismatch_exits_1(monkeypatch, data):
    from click.testing import CliRunner

    from meshtool.cli import main
    from meshtool.refs import index as ref

    runner = CliRunner()
    ok = runner.invoke(main, ["convert", str(data / "cube.obj"), "--index", "multi", "--crosscheck"])
    assert ok.exit_code == 0, ok.output
    monkeypatch.setattr(ref, "trimesh_merged_vertices", lambda *a, **k: 9)
    bad = runner.invoke(main, ["convert", str(data / "cube.obj"), "--index", "multi", "--crosscheck"])
    assert bad.exit_code == 1
    assert "FAIL [meshtool 8, reference 9]" in bad.stderr


def test_weld_crosscheck_compares_meshtool_welded_positions_with_the_reference():
    """With a tolerance the crosscheck compares meshtool's welded positions with its own greedy
    clustering (scipy cKDTree): a correct weld passes, one that kept a wrong position fails."""
    from meshtool.refs.index import crosscheck_convert

    points = np.array([[0, 0, 0], [0.001, 0, 0], [1, 0, 0], [1, 0.0015, 0], [0, 1, 0]], float)
    mesh = Mesh.from_polygons(points, [[0, 2, 4], [1, 3, 4]])
    welded = meshtool.convert(mesh, weld=True, tolerance=0.01)
    assert len(welded.positions) == 3
    checks = {c["what"]: c for c in crosscheck_convert(mesh, 0.01, welded=welded)}
    assert checks["positions after welding"]["ok"] and checks["welded positions"]["ok"]
    wrong = welded.replace(positions=welded.positions + [[0, 0, 0], [0, 1e-3, 0], [0, 0, 0]])
    checks = {c["what"]: c for c in crosscheck_convert(mesh, 0.01, welded=wrong)}
    assert not checks["welded positions"]["ok"] and checks["welded positions"]["deviation"] == 1e-3


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-5, 5), max_size=30))
def test_unique_values_is_np_unique(values):
    a = np.array(values, dtype=np.int32)
    got = unique_values(a)
    assert got.dtype == np.int32 and np.array_equal(got, np.unique(a))


def test_unique_values_examples():
    assert unique_values(np.array([3, 1, 3, 0, 1], np.int64)).tolist() == [0, 1, 3]
    assert unique_values(np.zeros(0, np.int64)).tolist() == []
    assert unique_values(np.array([7])).tolist() == [7]
