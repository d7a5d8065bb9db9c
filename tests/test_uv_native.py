"""uv-check's native passes (meshtool.ops._uv_measures) and its topology thread give numpy's and the
one-thread results exactly: per-triangle measures to the bit, stretch, column bounds (the sign of a
zero bound too), grid cells, and whole reports."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import meshtool
from meshtool.errors import InputError
from meshtool.mesh import Mesh
from meshtool.ops.uv import analyze_uv, checks_stretch, context, geometry, uv_check
from meshtool.ops.uv import overlap as uv_overlap

DATA = Path(__file__).resolve().parent.parent / "data"


def bits(x: np.ndarray) -> np.ndarray:
    """The float64 values as integers, every nan as one value (its payload is no result)."""
    out = x.view(np.int64).copy()
    out[np.isnan(x)] = -1
    return out


def noisy_mesh(seed: int = 7, quads: bool = False) -> Mesh:
    """A bumpy grid with random UVs: both windings, zero-area and repeated-corner faces."""
    rng = np.random.default_rng(seed)
    n = 12
    x, y = np.meshgrid(np.arange(n + 1) / n, np.arange(n + 1) / n, indexing="xy")
    pos = np.column_stack([x.ravel(), y.ravel(), 0.1 * rng.standard_normal(x.size)])
    uv = rng.random((x.size, 2))
    a = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    q = np.stack([a, a + 1, a + n + 2, a + n + 1], axis=1)
    faces = q if quads else np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    faces[3] = [faces[3][0]] * faces.shape[1]  # all corners at one position: no 3D area
    faces[5, 1] = faces[5, 0]  # a repeated corner
    uv[faces[7]] = uv[faces[7][0]]  # no UV area
    return Mesh.from_polygons(pos, faces, texcoords=uv, face_texcoords=faces)


@pytest.mark.parametrize("quads", [False, True])
def test_native_triangle_measures_are_numpys_to_the_bit(quads):
    mesh = noisy_mesh(quads=quads)
    ctx = context.UVContext(mesh, meshtool.ops.uv.resolve_options({}))
    assert len(ctx.tri_face) == 288  # 144 quads cut in two, or 288 triangles
    # triangle k as corners 3k..3k+2 (a triangle mesh), and as listed corners
    for corners in ((ctx.tri_corner,) if quads else (None, ctx.tri_corner)):
        native = geometry.triangle_measures(mesh, ctx.corner_uv, ctx.tri_uv, corners, backend="native")
        numpy_ = geometry.triangle_measures(mesh, ctx.corner_uv, ctx.tri_uv, corners, backend="numpy")
        for a, b in zip(native, numpy_, strict=True):
            np.testing.assert_array_equal(bits(a), bits(b))
        assert np.isnan(native[2]).sum() >= 1  # the face with no 3D area has no Jacobian


def test_native_stretch_is_numpys():
    mesh = noisy_mesh()
    options = meshtool.ops.uv.resolve_options({})
    ctx = context.UVContext(mesh, options, backend="native")
    measurable = meshtool.ops.uv.checks_faces.degeneracy(ctx).measurable
    native = checks_stretch.stretch_faces(ctx)
    numpy_ = checks_stretch.stretch_faces(context.UVContext(mesh, options, backend="numpy"))
    # faces 3 and 5 have no 3D area, face 7 no UV area: not measured
    assert {3, 5, 7} <= set(np.flatnonzero(~measurable).tolist())
    assert np.isfinite(native[0]).sum() == measurable.sum() == 283
    for a, b in zip(native, numpy_, strict=True):
        np.testing.assert_array_equal(bits(a), bits(b))


def test_column_bounds_and_the_sign_of_a_zero_bound():
    x = np.array([[0.5, -0.0], [0.0, 2.0], [-0.0, 0.0], [3.0, 1.0], [0.25, 0.0]])
    lo, hi = uv_overlap.column_bounds(x)
    np.testing.assert_array_equal(lo, [0.0, 0.0])
    np.testing.assert_array_equal(np.signbit(lo), np.signbit([x[:, 0].min(), x[:, 1].min()]))
    np.testing.assert_array_equal(hi, [3.0, 2.0])
    y = np.array([[0.0, 5.0], [1.0, -2.0], [0.5, 7.0], [0.0, -1.0], [2.0, 3.0]])  # no -0.0: native
    lo, hi = uv_overlap.column_bounds(y)
    assert lo.tolist() == [0.0, -2.0] and not np.signbit(lo[0]) and hi.tolist() == [2.0, 7.0]
    strided = np.arange(12.0).reshape(3, 4)[:, ::2]  # not contiguous: numpy's passes
    assert [b.tolist() for b in uv_overlap.column_bounds(strided)] == [[0.0, 2.0], [8.0, 10.0]]
    assert [b.tolist() for b in uv_overlap.column_bounds(np.zeros((0, 2)))] == [[0.0, 0.0], [0.0, 0.0]]


def test_native_grid_cells_are_numpys():
    rng = np.random.default_rng(11)
    tri = rng.random((500, 1, 2)) + 0.03 * rng.standard_normal((500, 3, 2))
    tri[:4] *= 40.0  # boxes spanning many cells: big
    lo, hi = uv_overlap.boxes(tri)
    native = uv_overlap.grid_layout(lo, hi, 0.01, backend="native")
    numpy_ = uv_overlap.grid_layout(lo, hi, 0.01, backend="numpy")
    assert native[0] == numpy_[0] > 0.01  # the cell doubled until the big boxes were few
    for a, b in zip(native[1:], numpy_[1:], strict=True):
        np.testing.assert_array_equal(a, b)
    # the grid's extent alone: numpy's from the cells, the same
    cell, origin, nx, ny, big = uv_overlap.grid_layout(lo, hi, 0.01, extent=True, backend="native")
    assert uv_overlap.grid_layout(lo, hi, 0.01, extent=True, backend="numpy")[2:4] == (nx, ny)
    assert (cell, nx, ny) == (native[0], int(native[3][:, 0].max()) + 1, int(native[3][:, 1].max()) + 1)
    np.testing.assert_array_equal(big, native[4])


def test_grid_extent_is_grid_layouts_extent():
    rng = np.random.default_rng(12)
    tri = rng.random((800, 1, 2)) + 0.03 * rng.standard_normal((800, 3, 2))
    tri[:5] *= 40.0  # big boxes: the cell doubles
    lo, hi = uv_overlap.boxes(tri)
    cell, origin, c0, c1, big = uv_overlap.grid_layout(lo, hi, 0.01)
    got = uv_overlap.grid_layout(lo, hi, 0.01, extent=True)
    assert got[0] == cell > 0.01
    np.testing.assert_array_equal(got[1], origin)
    assert got[2:4] == (int(c1[:, 0].max()) + 1, int(c1[:, 1].max()) + 1)
    np.testing.assert_array_equal(got[4], big)
    assert len(big) > 0


def test_dense_grid_candidates_are_the_sparse_kernels_in_order():
    # boxes on exact cell boundaries, zero-area triangles, big boxes, pairs within a group: the
    # dense kernel (cells computed inside, entries filled backwards) reports the sorted-entries
    # kernel's pairs in the same cell order
    from meshtool.core.native import load

    kernel = load("meshtool.ops._uv")
    n = 30
    g = np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2) / n
    tri = np.concatenate([np.stack([g, g + [1 / n, 0], g + [0, 1 / n]], 1),
                          np.stack([g + 0.5 / n, g + [1.5 / n, 0.5 / n], g + [0.5 / n, 1.5 / n]], 1)])
    tri[::7, 2] = tri[::7, 1]  # no area
    tri[:3] *= 5.0
    tri = np.ascontiguousarray(tri)
    area = uv_overlap.signed_areas(tri)
    group = np.arange(len(tri)) // 3
    lo, hi = uv_overlap.boxes(tri)
    cell, origin, nx, ny, big = uv_overlap.grid_layout(lo, hi, uv_overlap.grid_cell_size(lo, hi), extent=True)
    skip = (area == 0).astype(np.uint8)
    skip[big] = 1
    dense = kernel.dense_grid_candidates(tri, area, group, lo, hi, origin, cell, skip, nx, ny)
    cell2, origin2, entry_box, cell_start, cell_x, cell_y, big2 = uv_overlap.grid_entries(lo, hi, cell)
    assert cell2 == cell and big2.tolist() == big.tolist()
    sparse = kernel.grid_overlap_candidates(tri, area, group, entry_box, cell_start, cell_x, cell_y,
                                            origin2, cell2)
    assert len(dense[0]) > 100
    np.testing.assert_array_equal(dense[0], sparse[0])
    np.testing.assert_array_equal(dense[1], sparse[1])
    with pytest.raises(ValueError, match="outside the grid"):
        kernel.dense_grid_candidates(tri, area, group, lo, hi, origin, cell, skip, nx - 1, ny)


def _arrays(analysis) -> dict:
    return {k: v for k, v in dataclasses.asdict(analysis).items() if isinstance(v, np.ndarray)}


@pytest.mark.parametrize("path", ["sphere.obj", "mixed.obj", "cube.obj"])
def test_reports_without_the_native_passes_are_the_same(path):
    mesh = meshtool.read_obj(DATA / path)
    native = analyze_uv(mesh, "native", resolution=256)
    numpy_ = analyze_uv(mesh, "numpy", resolution=256)
    assert analyze_uv(mesh, resolution=256).report == native.report == uv_check(mesh, "numpy", resolution=256)
    assert native.report == numpy_.report
    for name, value in _arrays(native).items():
        np.testing.assert_array_equal(value, _arrays(numpy_)[name], err_msg=name)


def test_topology_thread_gives_the_one_thread_result(monkeypatch):
    mesh = noisy_mesh(quads=True)
    monkeypatch.setenv("MESHTOOL_THREADS", "1")
    alone = analyze_uv(mesh, resolution=512)
    monkeypatch.setattr(context, "THREAD_MIN_CORNERS", 0)
    monkeypatch.setenv("MESHTOOL_THREADS", "2")
    started = []
    real = context.threading.Thread

    def spy(*args, **kwargs):
        started.append(kwargs.get("name"))
        return real(*args, **kwargs)

    monkeypatch.setattr(context.threading, "Thread", spy)
    threaded = analyze_uv(mesh, resolution=512)
    assert started == ["meshtool-uv-topology"]
    assert threaded.report == alone.report and threaded.report["checks"]["islands"]["count"] >= 1
    for name, value in _arrays(threaded).items():
        np.testing.assert_array_equal(value, _arrays(alone)[name], err_msg=name)


def test_an_error_on_the_topology_thread_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(context, "THREAD_MIN_CORNERS", 0)
    monkeypatch.setenv("MESHTOOL_THREADS", "2")

    def broken(*args):
        raise InputError("texcoords[0] is broken")

    monkeypatch.setattr(context, "uv_edge_topology", broken)
    with pytest.raises(InputError, match=r"texcoords\[0\] is broken"):
        uv_check(noisy_mesh())
