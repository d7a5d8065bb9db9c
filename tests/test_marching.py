"""Marching cubes and squares: the case tables, watertightness, exact-iso handling, references."""

from __future__ import annotations

import numpy as np
import pytest

from meshtool.core.geometry import face_areas, signed_volume
from meshtool.core.topology import EdgeTopology, topology_report
from meshtool.errors import InputError, MeshtoolWarning, UsageError
from meshtool.ops import marching
from meshtool.ops.marching import chain_segments, marching_cubes, marching_cubes_slabs, marching_squares
from meshtool.ops.marching import tables as cell


def _grid(n, lo=-1.5, hi=1.5):
    g = np.linspace(lo, hi, n)
    return np.meshgrid(g, g, g, indexing="ij"), g[1] - g[0]


def _closed_box(v):
    v = v.copy()
    v[0] = v[-1] = 1.0
    v[:, 0] = v[:, -1] = 1.0
    v[:, :, 0] = v[:, :, -1] = 1.0
    return v


def _edge_use(mesh):
    topo = EdgeTopology(mesh)
    return topo.edge_face_count, topo


# ------------------------------------------------------------------------------- the case table

def _all_configurations():
    tables = marching.cube_tables()
    amb_mask, amb_rank, cfg_base, cfg_ntri, cfg_tris, cfg_ncentre, cfg_centre = tables
    for case in range(256):
        faces = cell.ambiguous_faces(case)
        for bits in range(1 << len(faces)):
            decisions = {f: bool((bits >> r) & 1) for r, f in enumerate(faces)}
            cfg = cfg_base[case] + bits
            tris = [tuple(t) for t in cfg_tris[cfg, : cfg_ntri[cfg]].tolist()]
            yield case, decisions, tris, int(cfg_ncentre[cfg])


def test_every_configuration_is_a_set_of_disks_bounded_by_its_face_segments():
    n_configs = 0
    for case, decisions, tris, ncentre in _all_configurations():
        n_configs += 1
        segments = cell.face_segments(case, decisions)
        directed = [(t[q], t[(q + 1) % 3]) for t in tris for q in range(3)]
        assert len(set(directed)) == len(directed), (case, decisions)      # no edge twice the same way
        unpaired = sorted(d for d in directed if (d[1], d[0]) not in set(directed))
        # the triangles' boundary is exactly the face segments, in their direction, so the
        # neighbouring cell (which sees the same face values) closes it
        assert unpaired == sorted(segments), (case, decisions)
        for a, b in directed:
            if (a, b) in segments or a >= 12 or b >= 12:
                continue
            # an interior edge never lies in a cell face
            assert not (cell.EDGE_FACES[a] & cell.EDGE_FACES[b]), (case, decisions, a, b)
        crossing = {e for e, (c0, c1) in enumerate(cell.EDGE_CORNERS)
                    if ((case >> c0) & 1) != ((case >> c1) & 1)}
        used = {e for t in tris for e in t if e < 12}
        assert used == crossing
        assert ncentre == len({e for t in tris for e in t if e >= 12})
    assert n_configs == len(marching.cube_tables()[3])


def test_classic_table_equals_libigl_for_every_case():
    igl = pytest.importorskip("igl")
    corners = cell.CORNER.astype(float)
    grid = np.array([[x, y, z] for z in range(2) for y in range(2) for x in range(2)], float)
    mid = {tuple(((corners[a] + corners[b]) / 2).tolist()): e
           for e, (a, b) in enumerate(cell.EDGE_CORNERS)}
    for case in range(256):
        vol = np.ones((2, 2, 2))
        for c in range(8):
            if (case >> c) & 1:
                vol[tuple(cell.CORNER[c])] = -1.0
        V, F, _ = igl.marching_cubes(vol.ravel(order="F"), grid, 2, 2, 2, 0.0)
        theirs = sorted(tuple(np.roll(t, -int(np.argmin(t))).tolist())
                        for t in (np.array([mid[tuple(V[v].tolist())] for v in f]) for f in F))
        ours = sorted(tuple(np.roll(t, -int(np.argmin(t))).tolist())
                      for t in (np.array([int(ch, 16) for ch in s]) for s in cell.CLASSIC[case].split()))
        assert ours == theirs, case
        # and where no face is ambiguous meshtool uses exactly that table
        if not cell.ambiguous_faces(case):
            if case in (0, 255):   # all outside / all inside: nothing, and a warning that says so
                with pytest.warns(MeshtoolWarning, match="^no triangles: the field is"):
                    m = marching_cubes(vol)
            else:
                m = marching_cubes(vol)
            assert m.n_faces == len(F)


def test_classic_table_equals_vtk_flying_edges_up_to_orientation():
    pv = pytest.importorskip("pyvista")
    corners = cell.CORNER.astype(float)
    mid = {tuple(((corners[a] + corners[b]) / 2).tolist()): e
           for e, (a, b) in enumerate(cell.EDGE_CORNERS)}
    for case in range(1, 255):
        vol = np.ones((2, 2, 2))
        for c in range(8):
            if (case >> c) & 1:
                vol[tuple(cell.CORNER[c])] = -1.0
        image = pv.ImageData(dimensions=(2, 2, 2))
        image.point_data["s"] = vol.ravel(order="F")
        contour = image.contour([0.0], scalars="s", method="flying_edges")
        points = np.asarray(contour.points, dtype=float)
        faces = contour.faces.reshape(-1, 4)[:, 1:]
        theirs = sorted(tuple(sorted(mid[tuple(points[v].tolist())] for v in f)) for f in faces)
        ours = sorted(tuple(sorted(int(ch, 16) for ch in t)) for t in cell.CLASSIC[case].split())
        assert ours == theirs, case


# ------------------------------------------------------------------------------- smooth fields

def test_smooth_field_matches_libigl_vertex_for_vertex_and_triangle_for_triangle():
    igl = pytest.importorskip("igl")
    (X, Y, Z), h = _grid(40)
    f = X ** 2 + Y ** 2 + Z ** 2 - 1 + 0.1 * np.sin(5 * X)
    m = marching_cubes(f, 0.0, (h, h, h), (-1.5, -1.5, -1.5))
    nx, ny, nz = f.shape
    gi, gj, gk = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    grid = np.stack([g.ravel(order="F") for g in (gi, gj, gk)], 1) * h - 1.5
    V, F, _ = igl.marching_cubes(f.ravel(order="F"), grid, nx, ny, nz, 0.0)
    assert len(V) == len(m.positions) and len(F) == m.n_faces == 6428
    from scipy.spatial import cKDTree

    dist, match = cKDTree(V).query(m.positions)
    assert dist.max() < 1e-9
    assert len(np.unique(match)) == len(V)
    ours = {tuple(np.roll(t, -int(np.argmin(t)))) for t in match[m.triangles()]}
    theirs = {tuple(np.roll(t, -int(np.argmin(t)))) for t in F}
    assert ours == theirs   # same triangles, same orientation


def test_outward_orientation_and_spacing_origin():
    (X, Y, Z), h = _grid(30)
    f = X ** 2 + Y ** 2 + Z ** 2 - 1
    m = marching_cubes(f, 0.0, (h, 2 * h, 3 * h), (1.0, 2.0, 3.0))
    # an ellipsoid with semi-axes 1, 2, 3 centred at (2.5, 5, 7.5)
    assert signed_volume(m) == pytest.approx(4 / 3 * np.pi * 6, rel=0.02)
    assert m.positions.min(axis=0) == pytest.approx([1.5, 3.0, 4.5], abs=0.05)
    # every triangle faces away from the centre
    c = m.positions[m.triangles()].mean(axis=1) - [2.5, 5.0, 7.5]
    p = m.positions[m.triangles()]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.einsum("ij,ij->i", n, c) > 0).all()


def test_iso_value_and_dtypes():
    (X, Y, Z), h = _grid(24)
    r2 = X ** 2 + Y ** 2 + Z ** 2
    a = marching_cubes(r2 - 1.0, 0.0)
    b = marching_cubes(r2, 1.0)
    assert np.allclose(a.positions, b.positions, atol=1e-12)
    assert np.array_equal(a.corner_position, b.corner_position)
    c = marching_cubes((r2 - 1).astype(np.float32))
    assert c.n_faces == a.n_faces
    assert np.abs(c.positions - a.positions).max() < 1e-5


@pytest.mark.parametrize("slab", [1, 2, 5, 39])
def test_slab_size_does_not_change_the_result(slab):
    rng = np.random.default_rng(5)
    v = rng.standard_normal((40, 11, 9))
    whole = marching_cubes_slabs(v.shape, lambda i0, i1: v[i0: i1 + 1], slab=39)
    part = marching_cubes_slabs(v.shape, lambda i0, i1: v[i0: i1 + 1], slab=slab)
    assert np.array_equal(whole.positions, part.positions)
    assert np.array_equal(whole.corner_position, part.corner_position)


# ------------------------------------------------------------------------------- random fields

@pytest.mark.parametrize("seed", range(12))
def test_random_field_positive_on_the_border_is_watertight(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(4, 16, 3))
    v = _closed_box(rng.standard_normal(shape))
    m = marching_cubes(v)
    count, topo = _edge_use(m)
    assert m.n_faces > 0
    assert (count == 2).all()                      # every edge used by exactly two triangles
    assert topo.consistently_oriented()
    assert face_areas(m).min() > 0
    tri = np.sort(m.triangles(), axis=1)
    assert len(np.unique(tri, axis=0)) == len(tri)  # no duplicate triangles
    report = topology_report(m)
    assert report["watertight"]
    assert report["volume"] > 0   # faces outward around the inside (negative) regions


def test_random_fields_have_ambiguous_faces_and_centre_vertices_resolved():
    # noise makes every kind of ambiguous face; the decider cells with loops around the cell
    # need an extra vertex: they must appear and still close up
    rng = np.random.default_rng(11)
    v = _closed_box(rng.standard_normal((24, 24, 24)))
    m = marching_cubes(v)
    u = m.positions
    on_grid_line = (np.abs(u - np.round(u)) < 1e-12).sum(axis=1)
    assert (on_grid_line < 2).sum() > 0            # extra (cell-centre) vertices were used
    count, topo = _edge_use(m)
    assert (count == 2).all() and topo.consistently_oriented()


def test_open_random_field_has_boundary_only_on_the_box():
    rng = np.random.default_rng(2)
    v = rng.standard_normal((9, 10, 11))
    m = marching_cubes(v)
    count, topo = _edge_use(m)
    assert count.max() == 2
    boundary = topo.edges[count == 1]
    p = m.positions[boundary.ravel()]
    on_box = (np.isclose(p, 0) | np.isclose(p, np.array(v.shape) - 1)).any(axis=1)
    assert on_box.all()
    assert topo.consistently_oriented()


@pytest.mark.parametrize("seed", range(10))
def test_values_exactly_at_iso_give_no_zero_area_or_duplicate_triangles(seed):
    rng = np.random.default_rng(100 + seed)
    shape = tuple(rng.integers(4, 12, 3))
    v = rng.choice([-1.0, 0.0, 0.0, 1.0], shape)   # many grid points exactly at iso
    v = _closed_box(v) if seed % 2 else v
    m = marching_cubes(v)
    count, topo = _edge_use(m)
    if m.n_faces == 0:
        return
    assert face_areas(m).min() > 0
    tri = np.sort(m.triangles(), axis=1)
    assert len(np.unique(tri, axis=0)) == len(tri)
    assert count.max() == 2 and topo.consistently_oriented()
    if seed % 2:
        assert (count == 2).all()
    # no two vertices at the same place
    assert len(np.unique(m.positions, axis=0)) == len(m.positions)


def test_vertex_on_grid_points_are_welded():
    # the plane x = 3 passes through grid points: each vertex is one grid point, no slivers
    v = np.broadcast_to((np.arange(8.0) - 3.0)[:, None, None], (8, 5, 6)).copy()
    m = marching_cubes(v)
    assert len(m.positions) == 5 * 6
    assert np.all(m.positions[:, 0] == 3.0)
    assert m.n_faces == 2 * 4 * 5
    assert face_areas(m).sum() == pytest.approx(4 * 5)
    # a single point exactly at iso in an inside region: its bubble has no volume and vanishes
    w = _closed_box(-np.ones((7, 7, 7)))
    ref = marching_cubes(w)
    w[3, 3, 3] = 0.0
    m = marching_cubes(w)
    assert m.n_faces == ref.n_faces and np.array_equal(m.positions, ref.positions)


def test_bad_volumes_are_input_errors():
    with pytest.raises(InputError, match="3D array"):
        marching_cubes(np.zeros((4, 4)))
    with pytest.raises(InputError, match="at least 2 points"):
        marching_cubes(np.zeros((4, 1, 4)))
    v = np.zeros((4, 5, 6))
    v[2, 3, 1] = np.nan
    with pytest.raises(InputError, match=r"not finite \(nan\) at \[2, 3, 1\]"):
        marching_cubes(v)
    with pytest.raises(UsageError, match="spacing must be positive"):   # an option, exit 2
        marching_cubes(np.zeros((3, 3, 3)), spacing=(1, 0, 1))
    with pytest.raises(UsageError, match="iso must be finite"):
        marching_cubes(np.zeros((3, 3, 3)), iso=np.inf)
    with pytest.raises(UsageError, match="iso must be a number, not 'half'"):
        marching_squares(np.zeros((3, 3)), iso="half")
    with pytest.raises(UsageError, match="origin needs 2 numbers, got 4"):
        marching_squares(np.zeros((3, 3)), origin=(0, 0, 0, 0))
    with pytest.raises(InputError, match="must hold numbers"):
        marching_cubes(np.array([[["a", "b"]] * 2] * 2))


def test_crosscheck_against_the_three_references():
    pytest.importorskip("igl")
    pytest.importorskip("skimage")
    pytest.importorskip("pyvista")
    from meshtool.refs.marching import crosscheck_marching

    (X, Y, Z), h = _grid(32)
    f = np.sqrt(X ** 2 + Y ** 2 + Z ** 2) - 1
    m = marching_cubes(f, 0.0, (h, h, h), (-1.5, -1.5, -1.5))
    results = crosscheck_marching(f, 0.0, (h, h, h), (-1.5, -1.5, -1.5), m)
    assert all(r["ok"] for r in results), results
    by = {(r["what"], r["reference"]): r for r in results}
    assert by["triangle count", "libigl marching_cubes"]["deviation"] == 0
    assert by["surface area", "VTK flying edges"]["deviation"] < 1e-6
    assert by["enclosed volume", "libigl marching_cubes"]["deviation"] < 1e-12
    # a wrong mesh is caught
    bad = m.copy()
    bad.positions = bad.positions * 1.001
    assert not all(r["ok"] for r in crosscheck_marching(f, 0.0, (h, h, h), (-1.5, -1.5, -1.5), bad))


# ------------------------------------------------------------------------------- marching squares

def _lines(mesh):
    return [mesh.line_position[mesh.line_start[k]: mesh.line_start[k + 1]] for k in range(mesh.n_lines)]


def test_marching_squares_circle_is_one_closed_counter_clockwise_loop():
    g = np.linspace(-1.5, 1.5, 61)
    h = g[1] - g[0]
    X, Y = np.meshgrid(g, g, indexing="ij")
    m = marching_squares(X ** 2 + Y ** 2 - 1, 0.0, (h, h), (-1.5, -1.5, 0.25))
    assert m.n_faces == 0 and m.n_lines == 1
    (line,) = _lines(m)
    assert line[0] == line[-1] and len(line) == len(m.positions) + 1
    p = m.positions[line]
    area = 0.5 * np.sum(p[:-1, 0] * p[1:, 1] - p[1:, 0] * p[:-1, 1])
    assert area == pytest.approx(np.pi, rel=2e-3)   # positive: counter-clockwise around the inside
    assert np.all(m.positions[:, 2] == 0.25)
    assert np.abs(np.hypot(p[:, 0], p[:, 1]) - 1).max() < 0.01
    m.validate()


def test_marching_squares_open_lines_and_saddles():
    g = np.arange(6.0)
    X, Y = np.meshgrid(g, g, indexing="ij")
    m = marching_squares(X - 2.5)    # inside: x < 2.5, one open line along +y (inside on its left)
    (line,) = _lines(m)
    p = m.positions[line]
    assert line[0] != line[-1]
    assert np.all(p[:, 0] == 2.5) and np.all(np.diff(p[:, 1]) > 0)
    # a saddle cell: the bilinear saddle decides which two corners the two segments cut off
    img = np.array([[-1.0, 1.0], [1.0, -1.0]])
    for shift, cut in ((-0.5, {(1, 0), (0, 1)}), (0.5, {(0, 0), (1, 1)})):
        m = marching_squares(img + shift)   # saddle value = shift: inside when negative
        assert m.n_lines == 2
        cut_off = {tuple(np.round(m.positions[line, :2].mean(axis=0)).astype(int).tolist())
                   for line in _lines(m)}
        assert cut_off == cut


def test_marching_squares_matches_find_contours():
    pytest.importorskip("skimage")
    from skimage import measure

    g = np.linspace(0, 1, 40)
    X, Y = np.meshgrid(g, g, indexing="ij")
    img = np.sin(7 * X) * np.cos(5 * Y)
    m = marching_squares(img, 0.1)
    theirs = np.concatenate(measure.find_contours(img, 0.1))
    from scipy.spatial import cKDTree

    d, _ = cKDTree(theirs).query(m.positions[:, :2])
    assert d.max() < 1e-12
    d, _ = cKDTree(m.positions[:, :2]).query(theirs)
    assert d.max() < 1e-12
    assert m.n_lines == len(measure.find_contours(img, 0.1))


def test_chain_segments():
    # a loop 3 -> 5 -> 4 -> 3 and a path 0 -> 2 -> 1
    seg = np.array([[2, 1], [4, 3], [0, 2], [3, 5], [5, 4]])
    start, pos = chain_segments(seg, 6)
    lines = [pos[start[k]: start[k + 1]].tolist() for k in range(len(start) - 1)]
    assert lines == [[0, 2, 1], [3, 5, 4, 3]]
    start, pos = chain_segments(np.zeros((0, 2), np.int64), 0)
    assert start.tolist() == [0] and len(pos) == 0


def test_values_within_rounding_of_iso_snap_to_grid_points():
    # a plane x = 3 whose grid values there are +-1e-16 instead of 0, on a grid with a spacing
    # that rounds: without snapping, vertices on different edges would land 1e-16 apart
    rng = np.random.default_rng(9)
    v = np.broadcast_to((np.arange(8.0) - 3.0)[:, None, None], (8, 6, 7)).copy()
    v[3] = rng.choice([-1e-16, 1e-16], v[3].shape)
    m = marching_cubes(v, 0.0, (0.02, 0.02, 0.02), (-1.0, -1.0, -1.0))
    p = m.positions
    assert len(np.unique(np.round(p, 12), axis=0)) == len(p)   # no two vertices (nearly) coincide
    assert face_areas(m).min() > 1e-9 * 0.02 ** 2
    count, topo = _edge_use(m)
    assert count.max() == 2 and topo.consistently_oriented()
    assert face_areas(m).sum() == pytest.approx(0.02 ** 2 * 5 * 6, rel=1e-6)   # still the plane


# ------------------------------------------------------------------------------- empty results

def _only_warning(call):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    assert [w.category for w in caught] == [MeshtoolWarning]
    return result, str(caught[0].message)


@pytest.mark.parametrize("make, iso, message", [
    (lambda: np.pad(np.ones((2, 2, 2), bool), 2), 0.0,
     "no triangles: the field ranges from 0 to 1 on the grid, and iso 0 is not above any of it, so "
     "nothing is inside (inside: value < iso); it looks like a 0/1 mask: use --iso 0.5"),
    (lambda: np.pad(np.ones((2, 2, 2), np.uint8), 2), 2.0,
     "no triangles: the field ranges from 0 to 1 on the grid, and iso 2 is above all of it, so "
     "everything is inside (inside: value < iso); it looks like a 0/1 mask: use --iso 0.5"),
    (lambda: np.linspace(-3, 5, 64).reshape(4, 4, 4), 7.5,
     "no triangles: the field ranges from -3 to 5 on the grid, and iso 7.5 is above all of it, so "
     "everything is inside (inside: value < iso); choose an --iso between -3 and 5 (e.g. 1)"),
    (lambda: np.full((3, 3, 3), 2.5), 1.0,
     "no triangles: the field is 2.5 everywhere on the grid, and iso 1 is not above any of it, so "
     "nothing is inside (inside: value < iso); a constant field has none at any iso"),
])
def test_marching_cubes_says_why_nothing_was_found(make, iso, message):
    mesh, said = _only_warning(lambda: marching_cubes(make(), iso))
    assert mesh.n_faces == 0 and len(mesh.positions) == 0
    assert said == message


def test_marching_cubes_range_covers_every_slab():
    # the extremes sit in different slabs: the range is over the whole grid
    volume = np.zeros((40, 3, 3))
    volume[1], volume[-2] = -4.0, 9.0
    mesh, said = _only_warning(lambda: marching_cubes_slabs(
        volume.shape, lambda i0, i1: volume[i0: i1 + 1], 10.0, slab=3))
    assert said.startswith("no triangles: the field ranges from -4 to 9 on the grid, and iso 10 is above")
    # a mesh with triangles says nothing
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert marching_cubes(volume, 1.0).n_faces > 0


def test_marching_squares_says_why_nothing_was_found():
    mesh, said = _only_warning(lambda: marching_squares(np.eye(4, dtype=bool), 0.0))
    assert mesh.n_lines == 0
    assert said == ("no lines: the field ranges from 0 to 1 on the grid, and iso 0 is not above any of "
                    "it, so nothing is inside (inside: value < iso); it looks like a 0/1 mask: use --iso 0.5")
    mesh, said = _only_warning(lambda: marching_squares(np.arange(12.0).reshape(3, 4), -1))
    assert said.endswith("choose an --iso between 0 and 11 (e.g. 5.5)")
