"""The native paths of the format writers and of the single-index conversion give exactly what the
numpy code gives (byte for byte, array for array), and their edge cases: PLY values beyond
float32's range, a position shared by very many corner tuples (the unique_rows fallback), bad
indices refused before anything is written."""

import warnings

import numpy as np
import pytest
from conftest import DATA

from meshtool.core.native import load
from meshtool.core.rows import unique_corner_tuples, unique_rows
from meshtool.errors import MeshtoolWarning
from meshtool.formats import gltf, ply, stl
from meshtool.mesh import Mesh
from meshtool.obj import parse_obj
from meshtool.ops.index import convert
from meshtool.ops.triangulate import triangulate

pytestmark = pytest.mark.skipif(load("meshtool.formats._binary", required=False) is None,
                                reason="meshtool.formats._binary is not compiled")


def _single(name, triangles=False):
    mesh = parse_obj((DATA / name).read_bytes(), source=name)
    mesh = triangulate(mesh) if triangles and not mesh.is_triangle_mesh() else mesh
    return convert(mesh, index="single", compact=True)


def _grid(n=40, seed=3):
    """A random-valued single-indexed triangle mesh (every value needs float32 rounding)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    tri = np.concatenate([np.stack([a, a + n, a + 1], 1), np.stack([a + 1, a + n, a + n + 1], 1)])
    normals = rng.normal(size=(n * n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return Mesh.from_triangles(rng.normal(size=(n * n, 3)) * 10, tri, texcoords=rng.random((n * n, 2)),
                               normals=normals)


@pytest.mark.parametrize("name", ["sphere.obj", "mixed.obj", "cube.obj"])
def test_native_writers_give_the_numpy_bytes(name):
    for mesh in (_single(name, triangles=True), _grid()):
        assert bytes(stl.write(mesh, backend="native")) == bytes(stl.write(mesh, backend="numpy"))
        with warnings.catch_warnings(record=True):
            warnings.simplefilter("always")
            for double in (False, True):
                assert bytes(ply.write(mesh, double=double, backend="native")) == \
                    bytes(ply.write(mesh, double=double, backend="numpy"))
        for binary in (True, False):
            assert gltf.write(mesh, binary, backend="native") == gltf.write(mesh, binary, backend="numpy")
    polygons = _single(name)   # PLY keeps polygons: rows of mixed lengths
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert bytes(ply.write(polygons, backend="native")) == bytes(ply.write(polygons, backend="numpy"))


def test_ply_counts_the_rounding_and_keeps_float64_where_float32_overflows():
    mesh = _grid(n=4)
    mesh.positions[5, 1] = 1e300          # beyond float32: the positions are written as double
    for backend in ("native", "numpy"):
        with pytest.warns(MeshtoolWarning) as record:
            data = bytes(ply.write(mesh, backend=backend))
        messages = [str(w.message) for w in record]
        assert b"property double x\nproperty double y\nproperty double z\nproperty float nx\n" in data
        assert b"property float s\nproperty float t\n" in data
        assert messages[-1] == "PLY: positions written as float64: values beyond float32's range"
        assert messages[0] == ("PLY: 80 of 80 values rounded to float32 (48 normal, 32 texcoord; "
                               "--to ply-double writes float64)")
        back = ply.read(data, "m.ply")
        np.testing.assert_array_equal(back.positions, mesh.positions)
        np.testing.assert_array_equal(back.normals, mesh.normals.astype(np.float32))


def test_ply_of_float32_values_rounds_nothing_and_says_nothing():
    mesh = _grid(n=5)
    for table in ("positions", "normals", "texcoords"):
        setattr(mesh, table, getattr(mesh, table).astype(np.float32).astype(np.float64))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        data = bytes(ply.write(mesh))
    np.testing.assert_array_equal(ply.read(data, "c.ply").positions, mesh.positions)


def _tuples(rng, n_corners, n_positions):
    p = rng.integers(0, n_positions, n_corners)
    t = rng.integers(-1, 4, n_corners)
    n = rng.integers(-1, 3, n_corners)
    return p, t, n


@pytest.mark.parametrize("seed", range(5))
def test_unique_corner_tuples_is_unique_rows_of_the_index_triples(seed):
    rng = np.random.default_rng(seed)
    p, t, n = _tuples(rng, 5000, 300 if seed % 2 else 3)
    ref_inverse, ref_first = unique_rows(np.column_stack([p, t, n]).astype(np.float64))
    for backend in ("native", "numpy"):
        inverse, first = unique_corner_tuples(p, t, n, 300, backend)
        np.testing.assert_array_equal(inverse, ref_inverse)
        np.testing.assert_array_equal(first, ref_first)


def test_one_position_with_very_many_tuples_falls_back_to_the_hash_table():
    kernel = load("meshtool.core._corners")
    c = 20000
    p, t, n = np.zeros(c, np.int64), np.arange(c, dtype=np.int64), np.full(c, -1, np.int64)
    assert kernel.unique_tuples_by_position(p, t, n, 1, 8 * c + 4096) is None   # chains too long
    inverse, first = unique_corner_tuples(p, t, n, 1)
    np.testing.assert_array_equal(inverse, np.arange(c))
    np.testing.assert_array_equal(first, np.arange(c))


def test_kernels_refuse_bad_indices_before_writing():
    corners = load("meshtool.core._corners")
    binary = load("meshtool.formats._binary")
    with pytest.raises(ValueError, match="out of range"):
        zero = np.zeros(2, np.int64)
        corners.unique_tuples_by_position(np.array([0, 5]), zero, zero, 5, 100)
    out = np.zeros(84 + 50, np.uint8)
    with pytest.raises(ValueError, match="out of range"):
        binary.stl_records(np.zeros((3, 3)), np.array([0, 1, 3]), out, 84)
    with pytest.raises(ValueError, match="too short"):
        binary.stl_records(np.zeros((3, 3)), np.array([0, 1, 2, 0, 1, 2]), out, 84)
    assert not out.any()
    with pytest.raises(ValueError, match="does not fit"):
        binary.ply_faces(np.array([0, 3]), np.array([0, -1, 2]), np.zeros(13, np.uint8), 0, 1)
    with pytest.raises(ValueError, match="out of range"):
        binary.mark_used(np.array([0, 4]), np.zeros(4, np.uint8))
