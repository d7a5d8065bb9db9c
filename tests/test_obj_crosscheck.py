"""The reader against independent readers: libigl's readOBJ (V, TC, N, F, FTC, FN) on triangle files
and trimesh (process=False) on positions, on the data/ meshes and generated files."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA

import meshtool
from meshtool.obj.reference import parse_obj_reference

igl = pytest.importorskip("igl")
trimesh = pytest.importorskip("trimesh")


def triangle_file(tmp_path):
    """A triangle mesh with v/vt/vn corners and seams (texcoord and normal indices differ)."""
    rng = np.random.default_rng(7)
    v = rng.normal(size=(30, 3))
    vt = rng.uniform(size=(40, 2))
    vn = rng.normal(size=(25, 3))
    f = rng.integers(0, 30, size=(50, 3))
    ft = rng.integers(0, 40, size=(50, 3))
    fn = rng.integers(0, 25, size=(50, 3))
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += [f"vt {a!r} {b!r}" for a, b in vt.tolist()]
    lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in vn.tolist()]
    lines += ["f " + " ".join(f"{f[i, k] + 1}/{ft[i, k] + 1}/{fn[i, k] + 1}" for k in range(3))
              for i in range(50)]
    path = tmp_path / "tri.obj"
    path.write_text("\n".join(lines) + "\n")
    return path


def igl_read(path):
    V, TC, N, F, FTC, FN = igl.readOBJ(str(path))[:6]
    return [np.asarray(a) for a in (V, TC, N, F, FTC, FN)]


@pytest.mark.parametrize("name", ["sphere.obj", "tri"])
def test_agrees_with_libigl_on_triangle_files(name, tmp_path):
    path = triangle_file(tmp_path) if name == "tri" else DATA / name
    mesh = meshtool.read_obj(path)
    assert mesh.is_triangle_mesh()
    V, TC, N, F, FTC, FN = igl_read(path)
    np.testing.assert_array_equal(mesh.positions, V)
    np.testing.assert_array_equal(mesh.texcoords, TC)
    np.testing.assert_array_equal(mesh.normals, N)
    np.testing.assert_array_equal(mesh.triangles(), F)
    np.testing.assert_array_equal(mesh.corner_texcoord.reshape(-1, 3), FTC)
    np.testing.assert_array_equal(mesh.corner_normal.reshape(-1, 3), FN)


@pytest.mark.parametrize("name", ["cube.obj", "mixed.obj", "sphere.obj"])
def test_positions_agree_with_trimesh(name):
    mesh = meshtool.read_obj(DATA / name)
    # trimesh splits or drops vertices for texture seams unless it keeps the raw positions; with
    # process=False and maintain_order it keeps them in file order
    loaded = trimesh.load(DATA / name, process=False, maintain_order=True, force="mesh")
    theirs = np.asarray(loaded.vertices)
    used = np.unique(mesh.corner_position)
    # every position trimesh reports is one of ours, and every one our faces use is among its
    ours = {tuple(p) for p in mesh.positions.tolist()}
    assert {tuple(p) for p in theirs.tolist()} <= ours
    assert {tuple(p) for p in mesh.positions[used].tolist()} <= {tuple(p) for p in theirs.tolist()}


def test_positions_exactly_as_trimesh_on_plain_triangles(tmp_path):
    path = triangle_file(tmp_path)
    text = path.read_text().splitlines()
    plain = [line for line in text if line.startswith("v ")]
    plain += ["f " + " ".join(c.split("/")[0] for c in line.split()[1:])
              for line in text if line.startswith("f ")]
    path.write_text("\n".join(plain) + "\n")
    mesh = meshtool.read_obj(path)
    loaded = trimesh.load(path, process=False, force="mesh")
    np.testing.assert_array_equal(mesh.positions, np.asarray(loaded.vertices))
    np.testing.assert_array_equal(mesh.triangles(), np.asarray(loaded.faces))


@pytest.mark.parametrize("name", ["cube.obj", "mixed.obj", "lines_points.obj", "sphere.obj"])
def test_data_files_native_equals_reference(name):
    data = (DATA / name).read_bytes()
    assert meshtool.parse_obj(data).differences(parse_obj_reference(data)) == []
    mesh = meshtool.parse_obj(data)
    assert meshtool.parse_obj(meshtool.format_obj(mesh)).differences(mesh) == []
