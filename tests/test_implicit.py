"""implicit(): shapes, CSG by min/max, normals, limits; the implicit and contour commands."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from meshtool.cli import main
from meshtool.core.geometry import face_areas
from meshtool.core.topology import topology_report
from meshtool.errors import InputError, MeshtoolWarning, UsageError
from meshtool.ops.implicit import implicit
from meshtool.ops.marching import marching_cubes

BOX = (-1.5, -1.5, -1.5, 1.5, 1.5, 1.5)


def test_unit_sphere_at_resolution_64():
    m = implicit("x^2 + y^2 + z^2 - 1", BOX, 64)
    r = topology_report(m)
    assert r["watertight"] and r["consistently_oriented"]
    assert r["genus"] == 0 and r["components"] == 1
    assert r["volume"] == pytest.approx(4 / 3 * math.pi, rel=0.01)
    assert face_areas(m).sum() == pytest.approx(4 * math.pi, rel=0.01)
    assert np.abs(np.linalg.norm(m.positions, axis=1) - 1).max() < 2e-3
    m.validate()


def test_torus_has_genus_one():
    m = implicit("torus(1, 0.35)", (-1.5, -1.5, -0.5, 1.5, 1.5, 0.5), (61, 61, 21))
    r = topology_report(m)
    assert r["watertight"] and r["genus"] == 1
    assert r["volume"] == pytest.approx(2 * math.pi ** 2 * 1 * 0.35 ** 2, rel=0.02)


def test_two_disjoint_shapes_and_a_double_torus_genus():
    m = implicit("min(sphere(-0.8, 0, 0, 0.5), sphere(0.8, 0, 0, 0.5))", BOX, 48)
    r = topology_report(m)
    assert r["components"] == 2 and r["genus"] == 0
    two = implicit("min(torus(-0.7, 0, 0, 0.6, 0.22), torus(0.7, 0, 0, 0.6, 0.22))",
                   (-2, -1, -0.5, 2, 1, 0.5), (81, 41, 21))
    r = topology_report(two)
    assert r["watertight"] and r["components"] == 1 and r["genus"] == 2


LENS = math.pi * (4 * 1 + 1) * (2 * 1 - 1) ** 2 / 12   # two unit spheres, centres 1 apart


@pytest.mark.parametrize("expr, volume", [
    ("min(sphere(-0.5, 0, 0, 1), sphere(0.5, 0, 0, 1))", 2 * 4 / 3 * math.pi - LENS),   # union
    ("max(sphere(-0.5, 0, 0, 1), sphere(0.5, 0, 0, 1))", LENS),                          # intersection
    ("max(sphere(-0.5, 0, 0, 1), -sphere(0.5, 0, 0, 1))", 4 / 3 * math.pi - LENS),       # difference
    ("box(0.5, 0.7, 0.9)", 8 * 0.5 * 0.7 * 0.9),
    ("cylinder(0.8, 0.6)", math.pi * 0.64 * 1.2),
])
def test_csg_by_min_max_and_shapes_have_the_expected_volume(expr, volume):
    m = implicit(expr, (-2, -1.5, -1.5, 2, 1.5, 1.5), (81, 61, 61))
    r = topology_report(m)
    assert r["watertight"] and r["genus"] == 0
    assert r["volume"] == pytest.approx(volume, rel=0.01)


def test_normals_from_the_gradient_are_unit_and_outward():
    m = implicit("x^2 + y^2 + z^2 - 1", BOX, 32, normals=True)
    assert m.normals.shape == m.positions.shape
    assert np.array_equal(m.corner_normal, m.corner_position)
    assert np.abs(np.linalg.norm(m.normals, axis=1) - 1).max() < 1e-12
    exact = m.positions / np.linalg.norm(m.positions, axis=1)[:, None]
    assert np.einsum("ij,ij->i", m.normals, exact).min() > 1 - 1e-9
    # a crease (box edge, min of planes): still unit, still outward
    b = implicit("box(0.6, 0.6, 0.6)", BOX, 25, normals=True)
    assert np.abs(np.linalg.norm(b.normals, axis=1) - 1).max() < 1e-12
    assert (np.einsum("ij,ij->i", b.normals, b.positions) > 0).all()


def test_implicit_equals_marching_cubes_of_the_sampled_grid():
    expr = "sin(3*x)*cos(3*y) + sin(3*y)*cos(3*z) + sin(3*z)*cos(3*x)"
    shape = (70, 23, 31)   # 70 x-planes: several slabs
    m = implicit(expr, (-2, -1, -1.5, 2, 1, 1.5), shape)
    spacing = np.array([4, 2, 3]) / (np.array(shape) - 1)
    axes = [lo + np.arange(n) * h for lo, n, h in zip((-2, -1, -1.5), shape, spacing, strict=True)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    f = np.sin(3 * X) * np.cos(3 * Y) + np.sin(3 * Y) * np.cos(3 * Z) + np.sin(3 * Z) * np.cos(3 * X)
    ref = marching_cubes(f, 0.0, spacing, (-2, -1, -1.5))
    assert np.abs(m.positions - ref.positions).max() < 1e-12
    assert np.array_equal(m.corner_position, ref.corner_position)


def test_iso_and_resolution_forms():
    a = implicit("x^2 + y^2 + z^2", BOX, (20, 20, 20), iso=1.0)
    b = implicit("x^2 + y^2 + z^2 - 1", BOX, 20)
    assert np.allclose(a.positions, b.positions, atol=1e-12) and a.n_faces == b.n_faces


def test_limits_and_bad_arguments():
    with pytest.raises(UsageError, match=r"has 999,997,000,002,999,999 cells, more than the limit of "
                                         r"134,217,728"):
        implicit("x", (0, 0, 0, 1, 1, 1), 1000000)      # refused before allocating anything
    with pytest.raises(UsageError, match="more than the limit of 1,000"):
        implicit("x", (0, 0, 0, 1, 1, 1), 12, max_cells=1000)
    with pytest.raises(UsageError, match="x1 = 0 must be larger than x0 = 1"):
        implicit("x", (1, 0, 0, 0, 1, 1), 8)
    with pytest.raises(UsageError, match="6 numbers"):
        implicit("x", (0, 0, 0, 1, 1), 8)
    with pytest.raises(UsageError, match="at least 2"):
        implicit("x", (0, 0, 0, 1, 1, 1), (8, 1, 8))
    with pytest.raises(InputError, match=r"not finite \(nan\) at x=-1, y=0, z=0"):
        implicit("sqrt(x) - 0.5", (-1, 0, 0, 1, 1, 1), 9)
    with pytest.raises(InputError, match="column 2"):
        implicit("x.y", BOX, 8)
    # option values are UsageErrors (exit 2, also ValueErrors); bad formulas and fields InputErrors
    with pytest.raises(UsageError, match="iso must be finite"):
        implicit("x", BOX, 8, iso=float("nan"))
    with pytest.raises(ValueError, match="resolution must be whole numbers, got 7.5"):
        implicit("x", BOX, 7.5)
    with pytest.raises(UsageError, match="bounds must be numbers, not 'box'"):
        implicit("x", "box", 8)


# ------------------------------------------------------------------------------- command line

def run(*args):
    result = CliRunner().invoke(main, [str(a) for a in args])
    return result.exit_code, result.output


def test_cli_implicit_writes_a_watertight_obj(tmp_path):
    out = tmp_path / "s.obj"
    code, text = run("implicit", "x^2 + y^2 + z^2 - 1", "--bounds", "-1.5,-1.5,-1.5,1.5,1.5,1.5",
                     "--resolution", "24", "--normals", "-o", out)
    assert code == 0, text
    assert "implicit: grid 24x24x24" in text
    import meshtool

    m = meshtool.read_obj(out)
    r = topology_report(m)
    assert r["watertight"] and r["genus"] == 0 and len(m.normals) == len(m.positions)


@pytest.mark.parametrize("args, code, fragment", [
    (["implicit", "x.real", "--bounds", "0,0,0,1,1,1"], 3, "column 2: attribute access"),
    (["implicit", "__import__('os')", "--bounds", "0,0,0,1,1,1"], 3, "column 1: name '__import__'"),
    (["implicit", "x", "--bounds", "0,0,0,1,1,1", "--resolution", "100000"], 2, "more than the limit"),
    (["implicit", "x", "--bounds", "0,0,0,1,1,1", "--resolution", "20", "--max-cells", "100"], 2,
     "limit of 100"),
    (["implicit", "x", "--bounds", "0,0,0,1,1"], 2, "expected 6 numbers"),
    (["implicit", "x", "--bounds", "0,0,0,1,1,1", "--resolution", "1.5"], 2, "whole numbers"),
    (["implicit", "x"], 2, "--bounds"),
    (["implicit", "log(x)", "--bounds", "-1,-1,-1,1,1,1", "--resolution", "5"], 3, "not finite"),
    # digits that are not ASCII: a located error, not an internal one (exit 4)
    (["implicit", "x²+y^2+z^2-1", "--bounds", "-1,-1,-1,1,1,1"], 3,
     "expression: column 2: superscript '²' is not allowed: write powers with '^' (x^2, not x²)\n"
     "    x²+y^2+z^2-1\n     ^"),
    (["implicit", "x+①", "--bounds", "-1,-1,-1,1,1,1"], 3,
     "column 3: '①' (CIRCLED DIGIT ONE) is not a number here: only the ASCII digits 0-9 are"),
    (["implicit", "x+١", "--bounds", "-1,-1,-1,1,1,1"], 3, "column 3: '١' (ARABIC-INDIC DIGIT ONE)"),
    (["implicit", "x+１", "--bounds", "-1,-1,-1,1,1,1"], 3, "column 3: '１' (FULLWIDTH DIGIT ONE)"),
])
def test_cli_implicit_errors(args, code, fragment, tmp_path):
    out = tmp_path / "never.obj"
    got, text = run(*args, "-o", out)
    assert got == code, text
    assert fragment in text
    assert "Traceback" not in text
    assert not out.exists()


def test_cli_implicit_crosscheck_passes(tmp_path):
    pytest.importorskip("igl")
    code, text = run("implicit", "sphere(1) + 0.05*sin(7*x)", "--bounds", "-1.5,-1.5,-1.5,1.5,1.5,1.5",
                     "--resolution", "28", "-o", tmp_path / "out.obj", "--crosscheck")
    assert code == 0, text
    assert "crosscheck: triangle count vs libigl marching_cubes: deviation 0" in text
    assert "FAIL" not in text


def test_cli_contour_npy_3d_2d_and_vti(tmp_path):
    g = np.linspace(-1, 1, 21)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    np.save(tmp_path / "v.npy", X ** 2 + Y ** 2 + Z ** 2)
    code, text = run("contour", tmp_path / "v.npy", "--iso", "0.5", "--spacing", "0.1,0.1,0.1",
                     "--origin", "-1,-1,-1", "-o", tmp_path / "v.obj")
    assert code == 0, text
    import meshtool

    m = meshtool.read_obj(tmp_path / "v.obj")
    r = topology_report(m)
    assert r["watertight"] and r["volume"] == pytest.approx(4 / 3 * math.pi * 0.5 ** 1.5, rel=0.03)
    # 2D: marching squares, OBJ 'l' elements
    np.save(tmp_path / "i.npy", X[:, :, 0] ** 2 + Y[:, :, 0] ** 2)
    code, text = run("contour", tmp_path / "i.npy", "--iso", "0.25", "-o", tmp_path / "i.obj")
    assert code == 0, text
    assert "1 lines (1 closed)" in text
    data = (tmp_path / "i.obj").read_text()
    lines = [ln for ln in data.splitlines() if ln.startswith("l ")]
    assert len(lines) == 1 and lines[0].split()[1] == lines[0].split()[-1]
    # a .vti image read by pyvista carries its own spacing and origin
    pv = pytest.importorskip("pyvista")
    img = pv.ImageData(dimensions=X.shape, spacing=(0.1, 0.1, 0.1), origin=(-1, -1, -1))
    img.point_data["f"] = (X ** 2 + Y ** 2 + Z ** 2).ravel(order="F")
    img.save(tmp_path / "v.vti")
    code, text = run("contour", tmp_path / "v.vti", "--iso", "0.5", "-o", tmp_path / "w.obj")
    assert code == 0, text
    w = meshtool.read_obj(tmp_path / "w.obj")
    assert np.allclose(np.sort(w.positions, axis=0), np.sort(m.positions, axis=0), atol=1e-12)


def test_cli_contour_errors(tmp_path):
    code, text = run("contour", tmp_path / "missing.npy", "-o", tmp_path / "o.obj")
    assert code == 3 and "no such file" in text
    (tmp_path / "bad.npy").write_bytes(b"not numpy")
    code, text = run("contour", tmp_path / "bad.npy", "-o", tmp_path / "o.obj")
    assert code == 3 and "bad.npy: not a .npy file" in text
    np.save(tmp_path / "objects.npy", np.array([{"a": 1}], dtype=object))   # never unpickled
    code, text = run("contour", tmp_path / "objects.npy", "-o", tmp_path / "o.obj")
    assert code == 3 and "not a readable .npy array" in text
    (tmp_path / "bad.vti").write_text("garbage")
    code, text = run("contour", tmp_path / "bad.vti", "-o", tmp_path / "o.obj")
    assert code == 3 and "bad.vti: not a readable image" in text
    np.save(tmp_path / "one.npy", np.zeros(5))
    code, text = run("contour", tmp_path / "one.npy", "-o", tmp_path / "o.obj")
    assert code == 3 and "1 dimension(s)" in text
    v = np.zeros((3, 3, 3))
    v[1, 1, 1] = np.inf
    np.save(tmp_path / "inf.npy", v)
    code, text = run("contour", tmp_path / "inf.npy", "-o", tmp_path / "o.obj")
    assert code == 3 and "inf.npy: the field is not finite (inf) at [1, 1, 1]" in text
    (tmp_path / "x.txt").write_text("1 2 3")
    code, text = run("contour", tmp_path / "x.txt", "-o", tmp_path / "o.obj")
    assert code == 3 and "unknown volume format" in text
    assert not (tmp_path / "o.obj").exists()


def test_cli_contour_reads_npy_from_stdin(tmp_path):
    import io

    g = np.linspace(-1, 1, 15)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    buffer = io.BytesIO()
    np.save(buffer, X ** 2 + Y ** 2 + Z ** 2 - 0.5)
    result = CliRunner().invoke(main, ["contour", "-", "-o", str(tmp_path / "s.obj")],
                                input=buffer.getvalue())
    assert result.exit_code == 0, result.output
    import meshtool

    assert topology_report(meshtool.read_obj(tmp_path / "s.obj"))["watertight"]
    result = CliRunner().invoke(main, ["contour", "-"], input=b"garbage")
    assert result.exit_code == 3 and "<stdin>: not a .npy file" in result.output


def test_cli_crosscheck_exits_1_when_the_mesh_deviates(monkeypatch, tmp_path):
    pytest.importorskip("igl")
    import meshtool.ops.implicit as implicit_module

    real = implicit_module.implicit

    def shifted(*args, **kwargs):   # a marching cubes that is off by 1e-6 of the box
        mesh = real(*args, **kwargs)
        mesh.positions = mesh.positions + 3e-6
        return mesh

    monkeypatch.setattr(implicit_module, "implicit", shifted)
    code, text = run("implicit", "sphere(1)", "--bounds", "-1.5,-1.5,-1.5,1.5,1.5,1.5", "--resolution", "20",
                     "-o", tmp_path / "out.obj", "--crosscheck")
    assert code == 1, text
    assert "crosscheck: edge vertex positions vs libigl marching_cubes" in text and "FAIL" in text


def test_modules_import_no_heavy_library():
    import subprocess
    import sys

    code = ("import sys, meshtool.cli.implicit, meshtool.cli.contour, meshtool.ops.implicit, "
            "meshtool.ops.marching, meshtool.ops.expr; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('vtk', 'vtkmodules', 'pyvista', 'igl', 'skimage', 'scipy', 'trimesh', 'manifold3d')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# ------------------------------------------------------------------------------- empty results

def test_implicit_with_no_surface_in_the_box_says_why(tmp_path):
    from conftest import run_meshtool

    out = tmp_path / "empty.obj"
    code, stdout, err = run_meshtool("implicit", "x^2 + y^2 + z^2 - 1", "--bounds", "2,2,2,3,3,3",
                                     "--resolution", "8", "-o", out)
    assert code == 0 and stdout == b""
    assert err == ("meshtool: warning: no triangles: the field ranges from 11 to 26 on the grid, and iso 0 "
                   "is not above any of it, so nothing is inside (inside: value < iso); the surface does "
                   "not pass through the box: move or widen --bounds (or change --iso)\n"
                   "implicit: grid 8x8x8, 0 vertices, 0 triangles\n")
    assert out.read_bytes() == b""
    # a box inside the shape: everything inside
    with pytest.warns(MeshtoolWarning, match=r"^no triangles: the field ranges from -9\.75256 to -8\.26795 "
                                             r"on the grid, and iso 0 is above all of it, so everything"):
        assert implicit("sphere(10)", (-1, -1, -1, 1, 1, 1), 8).n_faces == 0
    # a result with triangles says nothing
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert implicit("sphere(1)", BOX, 8).n_faces > 0


def test_contour_of_a_mask_at_iso_0_says_use_half(tmp_path):
    from conftest import run_meshtool

    mask = np.zeros((8, 8, 8), bool)
    mask[2:6, 2:6, 2:6] = True
    np.save(tmp_path / "mask.npy", mask)
    code, _, err = run_meshtool("contour", tmp_path / "mask.npy", "-o", tmp_path / "m.obj")
    assert code == 0
    assert err == ("meshtool: warning: no triangles: the field ranges from 0 to 1 on the grid, and iso 0 is "
                   "not above any of it, so nothing is inside (inside: value < iso); it looks like a 0/1 "
                   "mask: use --iso 0.5\ncontour: 8x8x8 volume, 0 vertices, 0 triangles\n")
    code, _, err = run_meshtool("contour", tmp_path / "mask.npy", "--iso", "0.5", "-o", tmp_path / "m.obj")
    assert code == 0 and err == "contour: 8x8x8 volume, 96 vertices, 188 triangles\n"
    np.save(tmp_path / "image.npy", np.arange(12.0).reshape(3, 4))
    code, _, err = run_meshtool("contour", tmp_path / "image.npy", "--iso", "20", "-o", tmp_path / "i.obj")
    assert code == 0
    assert err == ("meshtool: warning: no lines: the field ranges from 0 to 11 on the grid, and iso 20 is "
                   "above all of it, so everything is inside (inside: value < iso); choose an --iso between "
                   "0 and 11 (e.g. 5.5)\ncontour: 3x4 image, 0 lines (0 closed), 0 vertices\n")


def test_contour_bad_grid_option_exits_2_and_a_bad_grid_in_the_file_exits_3(tmp_path):
    pv = pytest.importorskip("pyvista")
    np.save(tmp_path / "v.npy", np.arange(64.0).reshape(4, 4, 4) - 30)
    code, text = run("contour", tmp_path / "v.npy", "--spacing", "1,0,1", "-o", tmp_path / "o.obj")
    assert code == 2 and "spacing must be positive and finite, got 1.0,0.0,1.0" in text
    code, text = run("contour", tmp_path / "v.npy", "--iso", "inf", "-o", tmp_path / "o.obj")
    assert code == 2 and "iso must be finite" in text
    image = pv.ImageData(dimensions=(4, 4, 4), spacing=(1, 0, 1))
    image.point_data["f"] = np.arange(64.0) - 30
    image.save(tmp_path / "bad.vti")
    code, text = run("contour", tmp_path / "bad.vti", "-o", tmp_path / "o.obj")
    assert code == 3 and f"{tmp_path / 'bad.vti'}: spacing must be positive and finite" in text


def test_a_refused_crosscheck_writes_nothing(tmp_path):
    out = tmp_path / "c.obj"
    code, text = run("implicit", "x", "--bounds", "0,0,0,1,1,1", "--resolution", "400", "--crosscheck",
                     "-o", out)
    assert code == 2 and "--crosscheck samples the whole grid" in text
    assert not out.exists()


@pytest.mark.parametrize("args", [["--bounds", "\u0660,0,0,1_0,1,1"], ["--iso", "\u0663"], ["--iso", "1_0"]])
def test_option_numbers_are_ascii_only(tmp_path, args):
    """As in expressions, only ASCII digits are numbers in option values (float() takes more)."""
    out = tmp_path / "x.obj"
    base = ["--bounds", "0,0,0,1,1,1"] if args[0] == "--iso" else []
    code, text = run("implicit", "x-0.5", *base, *args, "--resolution", "8", "-o", out)
    assert code == 2 and not out.exists(), text
