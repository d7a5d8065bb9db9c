"""meshtool.transform / `meshtool transform`: steps in order, normals, mirrors, bad matrices."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshtool
from meshtool import InputError, Mesh
from meshtool.core.topology import topology_report
from meshtool.ops.transform import compose, rotation, scaling, shear, transform, translation

CUBE_OBJ = b"""o box
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 1 0 0
vn 0 1 0
vn -1 0 0
g sides
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 2/1/4 3/2/4 7/3/4 6/4/4
f 3/1/5 4/2/5 8/3/5 7/4/5
f 4/1/6 1/2/6 5/3/6 8/4/6
l 1/1 2/2 3/3
p 7
"""


def box() -> Mesh:
    """Unit cube, outward quads, flat normals, a polyline with texcoords and a point."""
    return meshtool.parse_obj(CUBE_OBJ).validate()


def random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


# ------------------------------------------------------------------------------------ op


def test_translate_then_rotate_differs_from_rotate_then_translate():
    mesh = box()
    a = transform(mesh, compose(mesh, [("translate", (1, 0, 0)), ("rotate", ("z", 90))]))
    b = transform(mesh, compose(mesh, [("rotate", ("z", 90)), ("translate", (1, 0, 0))]))
    # position 2 is (1, 0, 0): translate -> (2, 0, 0), rotate -> (0, 2, 0); the other way (1, 1, 0)
    np.testing.assert_array_equal(a.positions[1], [0, 2, 0])
    np.testing.assert_array_equal(b.positions[1], [1, 1, 0])


def test_rotation_by_quarter_turns_is_exact():
    r = rotation("z", 90)
    np.testing.assert_array_equal(r[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(rotation("x", -270)[:3, :3], rotation("x", 90)[:3, :3])
    # arbitrary axis: 120 degrees about (1, 1, 1) cycles the axes x -> y -> z
    np.testing.assert_allclose(rotation((1, 1, 1), 120)[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_normals_after_rotation_are_the_rotated_normals():
    rng = np.random.default_rng(2)
    mesh = box()
    mesh.normals = rng.normal(size=(6, 3))
    mesh.normals /= np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    axis = rng.normal(size=3)
    out = transform(mesh, rotation(axis, 37.5))
    r = rotation(axis, 37.5)[:3, :3]
    np.testing.assert_allclose(out.normals, mesh.normals @ r.T, atol=1e-15)
    np.testing.assert_array_equal(out.texcoords, mesh.texcoords)


def test_normals_use_the_inverse_transpose_and_are_renormalized():
    mesh = box()
    mesh.normals = np.array([[1, 1, 0], [0, 0, 0], [0, 0, 2], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    out = transform(mesh, scaling(2, 1, 1))
    # a plane x = y scaled by 2 in x becomes x = 2 y: normal (1, 2, 0) / sqrt 5, not (2, 1, 0)
    np.testing.assert_allclose(out.normals[0], np.array([1, 2, 0]) / math.sqrt(5), atol=1e-15)
    np.testing.assert_array_equal(out.normals[1], [0, 0, 0])
    np.testing.assert_array_equal(out.normals[2], [0, 0, 1])
    tiny = transform(mesh.replace(normals=np.array([[1e-300, 0, 0]] * 6)), scaling(3))
    np.testing.assert_array_equal(tiny.normals, [[1, 0, 0]] * 6)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_mirror_keeps_volume_positive_and_winding_consistent(axis):
    mesh = box()
    before = topology_report(mesh)
    assert before["consistently_oriented"] and before["volume"] == pytest.approx(1.0)
    out = transform(mesh, compose(mesh, [("mirror", (axis,)), ("scale", (2,))]))
    after = topology_report(out)
    assert after["watertight"] and after["consistently_oriented"]
    assert after["volume"] == pytest.approx(8.0, rel=1e-14)
    # corner order reversed with its attributes, first corner kept: face 1 was
    # 1/1/1 4/4/1 3/3/1 2/2/1, is now 1/1/1 2/2/1 3/3/1 4/4/1
    np.testing.assert_array_equal(out.corner_position[:8], [0, 1, 2, 3, 4, 7, 6, 5])
    np.testing.assert_array_equal(out.corner_texcoord[:8], [0, 1, 2, 3, 0, 3, 2, 1])
    # lines are reversed too, points untouched
    np.testing.assert_array_equal(out.line_position, [2, 1, 0])
    np.testing.assert_array_equal(out.line_texcoord, [2, 1, 0])
    np.testing.assert_array_equal(out.point_position, [6])
    # the mirrored normal of the face x = 1 (normal +x) points along the mirrored axis
    i = {"x": 0, "y": 1, "z": 2}[axis]
    expected = np.eye(3)[0] * (-1 if i == 0 else 1)
    np.testing.assert_allclose(out.normals[3], expected, atol=1e-15)


def test_rotation_does_not_reverse_faces():
    mesh = box()
    out = transform(mesh, rotation("y", 180))
    np.testing.assert_array_equal(out.corner_position, mesh.corner_position)
    assert topology_report(out)["volume"] == pytest.approx(1.0)


def test_center_and_fit_use_the_bbox_at_that_point():
    mesh = box()
    out = transform(mesh, compose(mesh, [("scale", (1, 2, 4)), ("center", ()), ("fit", (2.0,))]))
    np.testing.assert_allclose(out.positions.min(axis=0), [-0.25, -0.5, -1.0], atol=1e-15)
    np.testing.assert_allclose(out.positions.max(axis=0), [0.25, 0.5, 1.0], atol=1e-15)
    # fit keeps the bbox centre where it is
    moved = transform(mesh, compose(mesh, [("translate", (10, 0, 0)), ("fit", (3.0,))]))
    np.testing.assert_allclose(moved.positions.min(axis=0), [9.0, -1.0, -1.0], atol=1e-13)
    np.testing.assert_allclose(moved.positions.max(axis=0), [12.0, 2.0, 2.0], atol=1e-13)


def test_shear_definition():
    mesh = box()
    out = transform(mesh, shear("xy", 0.5))
    # x += 0.5 y: position 3 (1, 1, 0) -> (1.5, 1, 0)
    np.testing.assert_array_equal(out.positions[2], [1.5, 1, 0])
    np.testing.assert_array_equal(out.positions[4], [0, 0, 1])
    assert topology_report(out)["volume"] == pytest.approx(1.0)


def test_projective_matrix_divides_by_w():
    mesh = box()
    m = np.eye(4)
    m[3, 2] = 1.0  # w = z + 1
    out = transform(mesh, m)
    np.testing.assert_allclose(out.positions[6], [0.5, 0.5, 0.5])  # (1, 1, 1) / 2
    np.testing.assert_array_equal(out.positions[0], [0, 0, 0])


@pytest.mark.parametrize("matrix, message", [
    (np.diag([1.0, 1.0, 0.0, 1.0]), "singular"),
    (np.diag([1.0, 1e-20, 1.0, 1.0]), "singular"),
    (np.where(np.eye(4) > 0, np.nan, 0.0), "NaN or infinite"),
    (np.diag([1.0, np.inf, 1.0, 1.0]), "NaN or infinite"),
    (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, -1, 0.5]], float), "w = -0.5"),
    (np.eye(3), "16 numbers"),
])
def test_bad_matrices_raise_input_error(matrix, message):
    with pytest.raises(InputError, match=message):
        transform(box(), matrix)


def test_overflow_is_an_error():
    mesh = box()
    mesh.positions *= 4
    with pytest.raises(InputError, match="overflows"):
        transform(mesh, scaling(1e308))


@st.composite
def affine_matrices(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    m = np.eye(4)
    scales = np.exp(rng.uniform(-2, 2, 3)) * rng.choice([-1, 1], 3)
    m[:3, :3] = random_rotation(rng) @ np.diag(scales) @ random_rotation(rng)
    m[:3, 3] = rng.uniform(-100, 100, 3)
    return m


@settings(max_examples=50, deadline=None)
@given(affine_matrices(), st.integers(0, 1000))
def test_transform_then_inverse_gives_back_the_input(m, seed):
    rng = np.random.default_rng(seed)
    mesh = box()
    mesh.positions = rng.uniform(-10, 10, mesh.positions.shape)
    mesh.normals = rng.normal(size=mesh.normals.shape)
    mesh.normals /= np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    there = transform(mesh, m)
    back = transform(there, np.linalg.inv(m))
    np.testing.assert_allclose(back.positions, mesh.positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.normals, mesh.normals, rtol=0, atol=1e-12)
    # orientation flips twice (or never): the corners are where they were
    np.testing.assert_array_equal(back.corner_position, mesh.corner_position)
    np.testing.assert_array_equal(back.line_position, mesh.line_position)
    # and the volume keeps its sign through a mirror
    volume = topology_report(mesh)["volume"]
    assert topology_report(there)["volume"] == pytest.approx(abs(np.linalg.det(m[:3, :3])) * volume,
                                                             rel=1e-9)


def test_api_name():
    assert meshtool.transform is transform
    out = meshtool.transform(box(), translation(0, 0, 1))
    np.testing.assert_array_equal(out.positions[0], [0, 0, 1])


# ------------------------------------------------------------------------------------ CLI


def run(cli, *args):
    code, out, err = cli("transform", "-", *args, input=CUBE_OBJ)
    return code, out, err


def test_cli_option_order_matters(meshtool_cli):
    code, out, err = run(meshtool_cli, "--translate", "1,0,0", "--rotate", "z,90")
    assert code == 0, err
    np.testing.assert_array_equal(meshtool.parse_obj(out).positions[1], [0, 2, 0])
    code, out, _ = run(meshtool_cli, "--rotate", "z,90", "--translate", "1,0,0")
    np.testing.assert_array_equal(meshtool.parse_obj(out).positions[1], [1, 1, 0])
    # interleaved repeats: translate, scale, translate
    code, out, _ = run(meshtool_cli, "--translate", "1,0,0", "--scale", "2", "--translate", "0,0,1")
    np.testing.assert_array_equal(meshtool.parse_obj(out).positions[1], [4, 0, 1])
    code, out, _ = run(meshtool_cli, "--translate", "0,0,1", "--scale", "2", "--translate", "1,0,0")
    np.testing.assert_array_equal(meshtool.parse_obj(out).positions[1], [3, 0, 2])


def test_cli_mirror_reports_and_crosschecks(meshtool_cli):
    code, out, err = run(meshtool_cli, "--mirror", "y", "--shear", "xz,0.25", "--center", "--crosscheck")
    assert code == 0, err
    assert "determinant -1: mirrored, corner order reversed in 6 face(s) and 1 line(s)" in err
    assert err.count("crosscheck:") == 3 and "FAIL" not in err
    mesh = meshtool.parse_obj(out)
    assert topology_report(mesh)["volume"] == pytest.approx(1.0)
    np.testing.assert_allclose(mesh.positions.min(axis=0) + mesh.positions.max(axis=0), 0, atol=1e-15)


@pytest.mark.parametrize("args, message", [
    (["--scale", "0"], "singular"),
    (["--scale", "1,0,1"], "singular"),
    (["--matrix", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 0"], "singular"),
    (["--matrix", "nan,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"], "NaN or infinite"),
    (["--matrix", "1,0,0,0,0,1,0,0,0,0,1,0,0,0,-1,0.5"], "w = -0.5"),
    (["--matrix", "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,inf"], "NaN or infinite"),
])
def test_cli_bad_matrices_exit_3_and_write_nothing(meshtool_cli, tmp_path, args, message):
    target = tmp_path / "out.obj"
    code, out, err = meshtool_cli("transform", "-", "-o", target, *args, input=CUBE_OBJ)
    assert code == 3
    assert err.startswith("meshtool: error: ") and message in err and "Traceback" not in err
    assert not target.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["--rotate", "w,30"], ["--rotate", "0,0,0,30"], ["--scale", "1,2"],
                                  ["--shear", "xx,1"], ["--matrix", "1,2,3"], ["--fit", "0"],
                                  ["--translate", "a,b,c"]])
def test_cli_malformed_steps_are_usage_errors(meshtool_cli, args):
    code, _, err = run(meshtool_cli, *args)
    assert code == 2, err


def test_cli_crosscheck_detects_a_wrong_result():
    from meshtool.refs.transform import crosscheck_transform

    mesh = box()
    m = compose(mesh, [("rotate", ("x", 30)), ("mirror", ("z",))])
    good = transform(mesh, m)
    assert all(r["ok"] for r in crosscheck_transform(mesh, good, m))
    wrong_winding = good.replace(corner_position=mesh.corner_position)
    results = {r["what"]: r["ok"] for r in crosscheck_transform(mesh, wrong_winding, m)}
    assert not results["signed volume (outward faces stay outward)"]
    wrong_normals = good.replace(normals=mesh.normals @ m[:3, :3].T * 2)
    assert not {r["what"]: r["ok"] for r in crosscheck_transform(mesh, wrong_normals, m)}["normals"]


def test_cli_crosscheck_mismatch_exits_1(monkeypatch, data):
    from click.testing import CliRunner

    from meshtool.cli import main
    from meshtool.refs import transform as ref

    runner = CliRunner()
    args = ["transform", str(data / "cube.obj"), "--rotate", "1,2,3,40", "--crosscheck"]
    ok = runner.invoke(main, args)
    assert ok.exit_code == 0, ok.stderr
    assert ok.stderr.count(" ok") == 3
    monkeypatch.setattr(ref, "reference_positions", lambda p, m: p @ m[:3, :3].T + m[:3, 3] + 1e-9)
    bad = runner.invoke(main, args)
    assert bad.exit_code == 1
    assert "crosscheck: positions" in bad.stderr and "FAIL" in bad.stderr


# ------------------------------------------------------------------ underflow and overflow (issue 11)
@pytest.mark.parametrize("args, message", [
    (("--scale", "1e-320"), "the transform underflows at step 1 (scale): the composed scale is below "
                            "the smallest normal float64 (2.2e-308)"),
    (("--fit", "1e-320"), "the transform underflows at step 1 (fit): the composed scale is below "
                          "the smallest normal float64 (2.2e-308)"),
    (("--matrix", "1e-320,0,0,0,0,1e-320,0,0,0,0,1e-320,0,0,0,0,1"),
     "the transform matrix underflows (singular values 1e-320, 1e-320, 1e-320, below the smallest "
     "normal float64 2.2e-308): it is numerically singular"),
    (("--scale", "1e-200", "--scale", "1e-200"), "the transform underflows at step 2 (scale): the "
                                                 "composed scale is below the smallest normal float64"),
    (("--scale", "1e200", "--scale", "1e200"), "the transform overflows at step 2 (scale): the composed "
                                               "matrix has an infinite entry"),
])
def test_cli_transform_that_underflows_or_overflows_is_refused(tmp_path, data, args, message):
    from conftest import run_meshtool

    rc, _, err = run_meshtool("transform", data / "cube.obj", *args, "-o", tmp_path / "out.obj")
    assert rc == 3 and err.startswith(f"meshtool: error: {message}")
    assert "Traceback" not in err and not (tmp_path / "out.obj").exists()


def test_transform_positions_that_underflow_are_refused_and_big_determinants_print(tmp_path, data):
    from conftest import run_meshtool

    from meshtool.ops.transform import determinant_text, scaling, transform

    cube = meshtool.read_obj(data / "cube.obj")
    tiny = transform(cube, scaling(1e-300))  # 1e-300 coordinates are normal floats: fine
    assert tiny.positions.max() == pytest.approx(1e-300)
    with pytest.raises(InputError, match="the transform underflows: the largest coordinate 1e-300 becomes"):
        transform(tiny, scaling(1e-10))
    assert determinant_text(scaling(1e300)) == "1e+900" and determinant_text(scaling(-1e300)) == "-1e+900"
    assert determinant_text(scaling(2.0)) == "8"
    rc, _, err = run_meshtool("transform", data / "cube.obj", "--scale", "1e300", "-o", tmp_path / "o.obj")
    assert rc == 0 and "determinant 1e+900" in err
