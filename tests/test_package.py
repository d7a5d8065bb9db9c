"""meshtool package: the OBJ, its MTL files and its textures in one directory, paths rewritten."""

import json
import os

import pytest

import meshtool

MTL = "my materials.mtl"
MISSING = ("meshtool: warning: map_Ks texture 'missing spec.png' of material 'blender' ({}:32) not found: "
           "written unchanged")


def _maps(path):
    return [(t.kind, t.path) for m in meshtool.read_mtl(path).materials.values() for t in m.maps]


def test_copy_writes_everything_and_info_finds_the_textures(meshtool_cli, data, tmp_path):
    pkg = tmp_path / "pkg"
    code, _, err = meshtool_cli("package", data / "mtl" / "textured.obj", "-o", pkg)
    assert code == 0
    assert MISSING.format(data / "mtl" / MTL) in err
    assert f"package: {pkg}/textured.obj, 1 MTL file(s), 3 texture(s) copied, 1 texture(s) not found" in err
    files = sorted(str(p.relative_to(pkg)) for p in pkg.rglob("*") if p.is_file())
    # C:\\Users\\artist\\Desktop\\checker.png (found beside the MTL) goes to textures/
    assert files == [MTL, "textured.obj", "textures/bump map.png", "textures/checker.png",
                     "textures/oak wood.png"]
    oak = "textures/oak wood.png"
    assert (pkg / oak).read_bytes() == (data / "mtl" / oak).read_bytes()
    mesh = meshtool.read_obj(pkg / "textured.obj")
    assert mesh.mtllibs == [MTL] and mesh.n_faces == 6
    assert mesh.equals(meshtool.read_obj(data / "mtl" / "textured.obj"))
    assert _maps(pkg / MTL) == [("map_Kd", "textures/oak wood.png"), ("map_Pr", "textures/oak wood.png"),
                                ("norm", "textures/bump map.png"), ("map_Kd", "textures/checker.png"),
                                ("bump", "textures/bump map.png"), ("map_Ks", "missing spec.png")]
    wood = meshtool.read_mtl(pkg / MTL).materials["wood"]
    assert wood.maps[0].options == {"-s": [1.0, 1.0, 1.0], "-o": [0.0, 0.0, 0.0], "-bm": [0.5],
                                    "-clamp": "on"}
    assert wood.colours["Kd"] == (0.6, 0.4, 0.2)
    _, out, _ = meshtool_cli("info", pkg / "textured.obj", "--json")
    r = json.loads(out)
    assert [t["found"] for t in r["textures"]] == [True] * 5 + [False]
    assert all(t["resolved"] is None or t["resolved"].startswith(str(pkg)) for t in r["textures"])


def test_strict_exits_1_but_writes(meshtool_cli, data, tmp_path):
    code, _, err = meshtool_cli("package", data / "mtl" / "textured.obj", "-o", tmp_path / "p", "--strict",
                                "-q")
    assert code == 1 and err == ""
    assert (tmp_path / "p" / "textured.obj").exists()


@pytest.mark.parametrize("mode", ["relative", "absolute", "strip", "keep"])
def test_other_texture_modes(meshtool_cli, data, tmp_path, mode):
    pkg = tmp_path / "pkg"
    code, _, err = meshtool_cli("package", data / "mtl" / "textured.obj", "-o", pkg, "--textures", mode)
    assert code == 0
    assert sorted(p.name for p in pkg.iterdir()) == [MTL, "textured.obj"]
    maps = _maps(pkg / MTL)
    src = data / "mtl"
    expected = {
        "relative": [os.path.relpath(src / p, pkg) for p in ("textures/oak wood.png", "textures/oak wood.png",
                                                              "textures/bump map.png", "checker.png",
                                                              "textures/bump map.png")]
                    + ["missing spec.png"],
        "absolute": [str(src / p) for p in ("textures/oak wood.png", "textures/oak wood.png",
                                            "textures/bump map.png", "checker.png", "textures/bump map.png")]
                    + ["missing spec.png"],
        "keep": ["textures/oak wood.png", "textures/oak wood.png", "textures/bump map.png",
                 "C:\\Users\\artist\\Desktop\\checker.png", "textures\\bump map.png", "missing spec.png"],
        "strip": [],
    }[mode]
    assert [p for _, p in maps] == expected
    assert ("missing spec.png" in err) == (mode != "strip")
    if mode in ("relative", "absolute"):  # the package finds every texture that exists
        # (paths out of the package: read back only where allowed, docs/conventions.md)
        code, out, err = meshtool_cli("info", pkg / "textured.obj", "--json")
        assert code == 3 and "outside the asset's directory" in err
        _, out, _ = meshtool_cli("info", pkg / "textured.obj", "--json", "--allow-outside", src)
        assert sum(t["found"] for t in json.loads(out)["textures"]) == 5


def test_broken_mtl_is_a_located_error(meshtool_cli, data, tmp_path):
    code, _, err = meshtool_cli("package", data / "mtl" / "broken.obj", "-o", tmp_path / "p")
    assert code == 3
    assert err == f"meshtool: error: {data / 'mtl' / 'broken.mtl'}:3: Kd: number expected, found 'x'\n"
    assert not (tmp_path / "p").exists()


def test_missing_mtllib_is_a_warning(meshtool_cli, data, tmp_path):
    code, _, err = meshtool_cli("package", data / "cube.obj", "-o", tmp_path / "p")
    assert code == 0 and "meshtool: warning: mtllib 'cube.mtl' not found: written unchanged" in err
    assert meshtool.read_obj(tmp_path / "p" / "cube.obj").mtllibs == ["cube.mtl"]
    code, _, _ = meshtool_cli("package", data / "cube.obj", "-o", tmp_path / "q", "--strict")
    assert code == 1


def test_refuses_the_input_directory_and_stdin(meshtool_cli, data, tmp_path):
    obj = tmp_path / "a.obj"
    obj.write_bytes((data / "cube.obj").read_bytes())
    code, _, err = meshtool_cli("package", obj, "-o", tmp_path)
    assert code == 2 and "the package would replace it" in err
    code, _, err = meshtool_cli("package", "-", "-o", tmp_path / "p", input=b"v 0 0 0\n")
    assert code == 2 and "package needs an input file" in err


def test_name_collisions_get_suffixes(meshtool_cli, tmp_path):
    src = tmp_path / "src"
    (src / "a").mkdir(parents=True)
    (src / "b").mkdir()
    (src / "a" / "wood.png").write_bytes(b"A")
    (src / "b" / "wood.png").write_bytes(b"B")
    (src / "m.mtl").write_text("newmtl x\nmap_Kd ../src/a/wood.png\nnewmtl y\nmap_Kd /elsewhere/b/wood.png\n"
                               "map_Ks b/wood.png\n")
    (src / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n")
    code, _, err = meshtool_cli("package", src / "m.obj", "-o", tmp_path / "p")
    assert code == 0, err
    # ../src/a/wood.png leaves the package: textures/wood.png; /elsewhere/b/wood.png is not there and
    # its file name beside the MTL is not either; b/wood.png stays where it is
    assert _maps(tmp_path / "p" / "m.mtl") == [("map_Kd", "textures/wood.png"),
                                               ("map_Kd", "/elsewhere/b/wood.png"), ("map_Ks", "b/wood.png")]
    assert (tmp_path / "p" / "textures" / "wood.png").read_bytes() == b"A"
    assert (tmp_path / "p" / "b" / "wood.png").read_bytes() == b"B"
