"""meshtool info: counts, degrees, bbox, names and topology, as JSON and as text."""

import json
import math

import numpy as np
import pytest

import meshtool
from meshtool.core.topology import EdgeTopology, topology_report
from meshtool.mesh import Mesh


def test_cube_info(data):
    r = meshtool.info(meshtool.read_obj(data / "cube.obj"))
    assert (r["positions"], r["texcoords"], r["normals"], r["faces"], r["corners"]) == (8, 18, 6, 6, 24)
    assert r["face_degrees"] == {"4": 6}
    assert r["bbox"] == [[-1, -1, -1], [1, 1, 1]]
    assert r["objects"] == ["cube"] and r["materials"] == ["red"] and r["mtllibs"] == ["cube.mtl"]
    t = r["topology"]
    # UV seams are not boundaries: the cube is closed by positions
    assert t == {"edges": 12, "boundary_edges": 0, "nonmanifold_edges": 0, "components": 1, "euler": 2,
                 "watertight": True, "consistently_oriented": True, "genus": 0, "volume": 8.0}


def test_mixed_info(data):
    r = meshtool.info(meshtool.read_obj(data / "mixed.obj"))
    assert r["face_degrees"] == {"3": 2, "4": 3, "6": 2}
    assert r["groups"] == ["left", "right", "top", "lshape"]
    assert r["materials"] == ["blue", "green"]
    assert r["smoothing_groups"] == [0, 1, 2]
    assert r["corner_attributes"] == {"texcoord": 14, "normal": 14}
    t = r["topology"]
    # grid part: 12 positions, 17 edges (3x4 grid lines) ; L-shape: 6 positions, 6 edges
    assert t["edges"] == 17 + 6
    assert t["components"] == 2
    assert t["boundary_edges"] == 10 + 6
    assert t["euler"] == (12 - 17 + 6) + (6 - 6 + 1)
    assert t["watertight"] is False and t["volume"] is None and t["genus"] is None


def test_sphere_volume_and_genus(data):
    r = meshtool.info(meshtool.read_obj(data / "sphere.obj"))
    t = r["topology"]
    assert t["watertight"] and t["genus"] == 0 and t["euler"] == 2
    # an inscribed polyhedron: a bit less than the ball's volume
    assert 0.95 * 4 / 3 * math.pi < t["volume"] < 4 / 3 * math.pi


def test_flipped_face_is_inconsistent_and_nonmanifold_counted(data):
    cube = meshtool.read_obj(data / "cube.obj")
    flipped = cube.copy()
    flipped.corner_position[0:4] = flipped.corner_position[0:4][::-1]
    t = topology_report(flipped)
    assert t["watertight"] and not t["consistently_oriented"]
    # three triangles on one edge: non-manifold
    m = Mesh.from_polygons(np.eye(3).tolist() + [[0, 0, 0], [1, 1, 1]], [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    topo = EdgeTopology(m)
    assert len(topo.nonmanifold_edges()) == 1
    assert topology_report(m)["nonmanifold_edges"] == 1


def test_inside_out_volume_is_negative(data):
    cube = meshtool.read_obj(data / "cube.obj")
    cube.corner_position = cube.corner_position.reshape(-1, 4)[:, ::-1].ravel().copy()
    assert topology_report(cube)["volume"] == pytest.approx(-8.0)


def test_info_cli_json_one_and_many(data, meshtool_cli):
    code, out, err = meshtool_cli("info", data / "cube.obj", "--json")
    assert code == 0, err
    one = json.loads(out)
    assert one["path"].endswith("cube.obj") and one["faces"] == 6
    for key in ("positions", "texcoords", "normals", "faces", "corners", "lines", "points",
                "face_degrees", "bbox", "objects", "groups", "materials", "topology"):
        assert key in one
    code, out, _ = meshtool_cli("info", data / "cube.obj", data / "lines_points.obj", "--json")
    many = json.loads(out)
    assert [m["lines"] for m in many] == [0, 2] and [m["points"] for m in many] == [0, 2]


def test_info_cli_text_and_stdin(data, meshtool_cli):
    code, out, err = meshtool_cli("info", input=(data / "cube.obj").read_bytes())
    assert code == 0, err
    text = out.decode()
    assert text.startswith("<stdin>")
    assert "faces 6 (quads 6)" in text
    assert "watertight, consistently oriented, volume 8" in text


def test_info_cli_bad_input_exit_3_no_traceback(tmp_path, meshtool_cli):
    bad = tmp_path / "bad.obj"
    bad.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    code, out, err = meshtool_cli("info", bad)
    assert code == 3
    assert err.startswith(f"meshtool: error: {bad}:4: ")
    assert "out of range" in err and "Traceback" not in err
    code, _, err = meshtool_cli("info", tmp_path / "missing.obj")
    assert code == 3 and "no such file" in err


def test_import_is_cheap():
    import subprocess
    import sys

    code = ("import sys, meshtool, meshtool.cli; "
            "heavy = [m for m in ('vtk', 'pyvista', 'igl', 'trimesh', 'manifold3d', 'skimage', 'matplotlib', "
            "'scipy') if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == ""


# ------------------------------------------------------------------ volume at any scale (issue 11)
@pytest.mark.parametrize("scale, volume, note", [
    (1e100, 8e300, None),
    (1e-100, 8e-300, None),
    (1e200, None, "8e+600 is beyond float64's range (1.8e+308)"),
    (1e-200, None, "8e-600 is below float64's normal range (2.2e-308)"),
])
def test_volume_at_huge_and_tiny_scales(data, scale, volume, note):
    cube = meshtool.read_obj(data / "cube.obj")
    t = meshtool.info(cube.replace(positions=cube.positions * scale))["topology"]
    if volume is None:
        # JSON has no inf, and inf (or 0) would be wrong: the volume is finite, only not a float64
        assert t["volume"] is None and t["volume_note"] == note
    else:
        assert t["volume"] == pytest.approx(volume, rel=1e-14) and "volume_note" not in t


def test_signed_volume_does_not_overflow_far_from_the_origin(data):
    from meshtool.core.geometry import signed_volume, volume_parts, volume_text

    cube = meshtool.read_obj(data / "cube.obj")
    assert signed_volume(cube.replace(positions=cube.positions * 1e300)) == math.inf
    assert volume_text(*volume_parts(cube.replace(positions=cube.positions * 1e300))) == "8e+900"
    # coordinates at the top of float64's range: the extent (3.4e308) itself is not a float64
    assert volume_text(*volume_parts(cube.replace(positions=cube.positions * 1.7e308))) == "3.9304e+925"
    assert signed_volume(cube.replace(positions=cube.positions + 1e10)) == 8.0


def test_info_cli_volume_beyond_float64(tmp_path, data, meshtool_cli):
    big = tmp_path / "big.obj"
    code, _, err = meshtool_cli("transform", data / "cube.obj", "--scale", "1e200", "-o", big)
    assert code == 0, err
    code, out, _ = meshtool_cli("info", big, "--json")
    t = json.loads(out)["topology"]
    assert t["volume"] is None and t["volume_note"].startswith("8e+600 is beyond")
    code, out, _ = meshtool_cli("info", big)
    assert "volume 8e+600 is beyond float64's range" in out.decode()
