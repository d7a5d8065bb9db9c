"""uv-check coverage: the exact area of the union of the UV faces inside the unit square (or each
face's UDIM tile), against hand-computed unions and shapely.unary_union as the oracle."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from conftest import run_meshtool
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshtool.mesh import Mesh
from meshtool.ops.uv import analyze_uv, uv_check
from meshtool.ops.uv import coverage as uv_coverage
from meshtool.ops.uv import overlap as uv_overlap
from meshtool.refs.uv import crosscheck_uv, shapely_coverage

shapely = pytest.importorskip("shapely")


def quads_mesh(squares):
    """One quad face per square (u0, v0, u1, v1), each with its own positions (a separate island)."""
    positions, texcoords, faces = [], [], []
    for k, (u0, v0, u1, v1) in enumerate(squares):
        uv = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
        positions += [(u, v, float(k)) for u, v in uv]
        texcoords += uv
        faces.append([4 * k + i for i in range(4)])
    return Mesh.from_polygons(np.array(positions, float), faces, texcoords=np.array(texcoords, float),
                              face_texcoords=faces)


def triangles_mesh(tri_uv):
    """One triangle face per UV triangle (K, 3, 2), each its own island, 3D = (u, v, index)."""
    k = len(tri_uv)
    positions = np.column_stack([tri_uv.reshape(-1, 2), np.repeat(np.arange(k, dtype=float), 3)])
    faces = np.arange(3 * k).reshape(k, 3)
    return Mesh.from_polygons(positions, faces, texcoords=tri_uv.reshape(-1, 2), face_texcoords=faces)


def coverage(mesh, **options):
    return uv_check(mesh, **options)["checks"]["islands"]


def shapely_union(tri_uv, box=(0.0, 0.0, 1.0, 1.0)):
    polys = shapely.polygons(tri_uv)
    return float(shapely.area(shapely.intersection(shapely.unary_union(polys), shapely.box(*box))))


def union(tri_uv, backend="auto"):
    """union_areas over the unit square, with the candidates uv-check passes (no group skipped)."""
    signed = uv_overlap.signed_areas(tri_uv)
    i, j = uv_overlap.candidate_pairs(tri_uv, np.arange(len(tri_uv)), signed)
    return float(uv_coverage.union_areas(tri_uv, signed, np.zeros(len(tri_uv), np.int64), np.zeros((1, 2)),
                                         i, j, backend)[0])


# ------------------------------------------------------------------------------------ stacks
@pytest.mark.parametrize("copies", [2, 3, 4])
def test_stacked_unit_quads_cover_the_square_once(copies):
    # the old sum-minus-pairwise formula gave 0% for 3 copies and -200% for 4
    c = coverage(quads_mesh([(0.0, 0.0, 1.0, 1.0)] * copies))
    assert c["coverage"] == pytest.approx(1.0, abs=1e-12)
    assert c["count"] == copies


def test_stacked_quads_through_the_cli(tmp_path):
    path = tmp_path / "stack.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                    + "f 1/1 2/2 3/3 4/4\n" * 4)
    code, out, err = run_meshtool("uv-check", path, "--json", "--warn", "overlap", "--fail", "islands",
                                  "--min-coverage", "0.99")
    assert code == 0, err
    islands = json.loads(out)["checks"]["islands"]
    assert islands["coverage"] == pytest.approx(1.0, abs=1e-12)
    assert islands["min_coverage"] == 0.99 and islands["ok"] is True
    code, out, err = run_meshtool("uv-check", path, "--warn", "overlap")
    assert code == 0, err
    assert "islands       ok    1 island, coverage 100.0% of the unit square" in out.decode()  # shared wedges


@pytest.mark.parametrize("k", [2, 5, 40])
def test_k_identical_triangles_count_once_whatever_their_corner_order(k):
    base = np.array([[0.1, 0.2], [0.7, 0.25], [0.3, 0.9]])
    orders = [[0, 1, 2], [1, 2, 0], [2, 1, 0], [0, 2, 1]]
    tri = np.stack([base[orders[i % 4]] for i in range(k)])
    expected = abs(float(uv_overlap.signed_areas(base[None])[0]))
    assert union(tri) == pytest.approx(expected, rel=1e-12)
    assert union(tri, backend="numpy") == pytest.approx(expected, rel=1e-12)
    assert coverage(triangles_mesh(tri))["coverage"] == pytest.approx(expected, rel=1e-12)


# ------------------------------------------------------------------------------------ known unions
def test_partially_overlapping_squares_exact_union():
    # S_k = [0.1 k, 0.1 k + 0.5]^2, k = 0, 1, 2: 3 x 0.25 - (0.16 + 0.16 + 0.09) + 0.09 = 0.43
    # (sum minus pairwise overlaps would say 0.34)
    mesh = quads_mesh([(0.1 * k, 0.1 * k, 0.1 * k + 0.5, 0.1 * k + 0.5) for k in range(3)])
    assert coverage(mesh)["coverage"] == pytest.approx(0.43, abs=1e-12)
    two = quads_mesh([(0.0, 0.0, 0.5, 0.5), (0.25, 0.25, 0.75, 0.75)])
    assert coverage(two)["coverage"] == pytest.approx(0.4375, abs=1e-12)


def test_island_half_outside_the_unit_square():
    # [0.5, 1.5] x [0.25, 0.75] and a copy slid right onto it: inside only [0.5, 1] x [0.25, 0.75]
    mesh = quads_mesh([(0.5, 0.25, 1.5, 0.75), (0.75, 0.25, 1.75, 0.75), (-0.5, -0.5, 0.0, 0.0)])
    c = uv_check(mesh, warn=["overlap", "out_of_range"])["checks"]
    assert c["islands"]["coverage"] == pytest.approx(0.25, abs=1e-12)
    assert c["out_of_range"]["count"] == 3


def test_udim_tiles_each_clipped_to_the_tile_of_the_face():
    mesh = quads_mesh([(0.1, 0.1, 0.9, 0.9), (0.1, 0.1, 0.9, 0.9),  # stacked in 1001: 0.64
                       (0.7, 0.0, 1.1, 0.05),   # centroid in 1001: adds [0.7, 1] x [0, 0.05] = 0.015
                       (1.0, 0.0, 1.5, 1.0),    # 1002: 0.5 (the straddler adds nothing here)
                       (1.2, 0.2, 1.4, 0.4),    # inside the 1002 quad: nothing more
                       (0.2, 1.2, 0.6, 1.3)])   # 1011: 0.04
    c = coverage(mesh, udim=True)
    assert c["tile_coverage"] == pytest.approx({"1001": 0.655, "1002": 0.5, "1011": 0.04}, abs=1e-12)
    assert c["coverage"] == pytest.approx((0.655 + 0.5 + 0.04) / 3, abs=1e-12)
    cov, tiles = shapely_coverage(mesh, analyze_uv(mesh).tri_corner, analyze_uv(mesh).tri_face, True)
    assert tiles == pytest.approx(c["tile_coverage"], abs=1e-12)


def test_polygon_faces_and_a_self_intersecting_quad():
    # a bowtie quad's ear-cut triangles; union of the analysis' triangles vs shapely
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1]], float)
    texcoords = np.array([[0.1, 0.1], [0.9, 0.9], [0.9, 0.1], [0.1, 0.9], [0.05, 0.5], [0.95, 0.5]])
    faces = [[0, 1, 2, 3], [4, 0, 5, 2]]
    mesh = Mesh.from_polygons(positions, faces, texcoords=texcoords, face_texcoords=faces)
    analysis = analyze_uv(mesh, warn=["overlap"])
    expected, _ = shapely_coverage(mesh, analysis.tri_corner, analysis.tri_face, False)
    assert analysis.report["checks"]["islands"]["coverage"] == pytest.approx(expected, abs=1e-9)


# ------------------------------------------------------------------------------------ oracle
def random_layout(rng, n, copies):
    centre = rng.uniform(-0.3, 1.3, (n, 1, 2))
    tri = centre + rng.normal(0.0, rng.uniform(0.02, 0.4), (n, 3, 2))
    if copies:  # stacked copies (corners rotated) and slid copies
        tri = np.concatenate([tri, tri[:, [1, 2, 0]], tri + rng.uniform(-0.05, 0.05, 2)])
    return tri


@pytest.mark.parametrize("seed", range(12))
def test_random_triangles_match_shapely_union(seed):
    rng = np.random.default_rng(seed)
    tri = random_layout(rng, int(rng.integers(5, 120)), copies=seed % 2 == 1)
    expected = shapely_union(tri)
    assert union(tri) == pytest.approx(expected, abs=1e-9)
    assert union(tri, backend="numpy") == pytest.approx(expected, abs=1e-9)
    assert coverage(triangles_mesh(tri))["coverage"] == pytest.approx(expected, abs=1e-9)


def test_dense_random_cluster_native_and_numpy_agree():
    rng = np.random.default_rng(7)
    tri = rng.uniform(0.2, 0.8, (400, 1, 2)) + rng.normal(0, 0.08, (400, 3, 2))  # ~everything overlaps
    expected = shapely_union(tri)
    assert union(tri) == pytest.approx(expected, abs=1e-9)
    assert union(tri, backend="numpy") == pytest.approx(expected, abs=1e-9)


def test_an_island_stacked_on_a_copy_of_itself():
    # a 2 x 40 x 40 grid island, its exact copy, and a copy slid by a fraction of a cell
    n = 40
    x, y = np.meshgrid(np.linspace(0.1, 0.7, n + 1), np.linspace(0.2, 0.8, n + 1))
    p = np.stack([x.ravel(), y.ravel()], axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    island = np.concatenate([p[np.stack([a, b, d], 1)], p[np.stack([a, d, c], 1)]])
    assert union(np.concatenate([island, island])) == pytest.approx(0.36, abs=1e-12)
    slid = np.concatenate([island, island, island + [0.0037, 0.0051]])
    expected = (0.6 + 0.0037) * (0.6 + 0.0051) - 2 * 0.0037 * 0.0051  # two corner notches
    assert union(slid) == pytest.approx(expected, abs=1e-12)
    assert shapely_union(slid) == pytest.approx(expected, abs=1e-12)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(*[st.floats(-0.5, 1.5, allow_nan=False, width=32)] * 6), min_size=1, max_size=25),
       st.integers(0, 3), st.booleans())
def test_coverage_always_within_zero_and_one(coords, copies, udim):
    tri = np.array(coords, dtype=np.float64).reshape(-1, 3, 2)
    tri = np.concatenate([tri] * (copies + 1))
    c = coverage(triangles_mesh(tri), udim=udim)
    assert 0.0 <= c["coverage"] <= 1.0
    for value in c.get("tile_coverage", {}).values():
        assert 0.0 <= value <= 1.0
    if not udim:
        assert c["coverage"] == pytest.approx(shapely_union(tri), abs=1e-9)


# ------------------------------------------------------------------------------------ crosscheck
def test_crosscheck_compares_coverage_with_shapely():
    mesh = quads_mesh([(0.1 * k, 0.1 * k, 0.1 * k + 0.5, 0.1 * k + 0.5) for k in range(3)])
    rows = [r for r in crosscheck_uv(mesh, analyze_uv(mesh)) if r["what"] == "coverage"]
    assert len(rows) == 1 and rows[0]["ok"] is True and rows[0]["tolerance"] == 1e-9
    assert rows[0]["deviation"] <= 1e-15
    assert rows[0]["note"] == "meshtool 0.43, shapely 0.43"
    udim = quads_mesh([(0.1, 0.1, 0.6, 0.6), (1.2, 0.2, 1.4, 0.4)])
    rows = [r for r in crosscheck_uv(udim, analyze_uv(udim, udim=True)) if r["what"] == "coverage"]
    assert rows[0]["ok"] is True and "(mean of 2 tiles, each compared)" in rows[0]["note"]


def test_crosscheck_coverage_skipped_without_shapely(monkeypatch):
    monkeypatch.setitem(sys.modules, "shapely", None)  # import shapely raises ImportError
    mesh = quads_mesh([(0.0, 0.0, 1.0, 1.0)])
    rows = [r for r in crosscheck_uv(mesh, analyze_uv(mesh)) if r["what"] == "coverage"]
    assert rows == [{"what": "coverage", "reference": "shapely.unary_union of the UV triangles",
                     "deviation": 0.0, "tolerance": 1e-9, "ok": True,
                     "note": "skipped: shapely is not installed (pip install shapely)"}]


def test_crosscheck_cli_prints_the_coverage_row(tmp_path):
    path = tmp_path / "two.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                    "vt 0 0\nvt 0.5 0\nvt 0.5 0.5\nvt 0 0.5\nvt 0.25 0.25\nvt 0.75 0.25\nvt 0.75 0.75\n"
                    "vt 0.25 0.75\nf 1/1 2/2 3/3 4/4\nf 5/5 6/6 7/7 8/8\n")
    code, _, err = run_meshtool("uv-check", path, "--crosscheck", "--warn", "overlap", "-q")
    assert code == 0, err
    assert ("crosscheck: coverage vs shapely.unary_union of the UV triangles: deviation 0 (tolerance 1e-09) "
            "ok [meshtool 0.4375, shapely 0.4375]") in err
