"""One MTL policy for every command (issue 26): an MTL other tools write (a material name with
blanks, an empty newmtl, a texture option the spec does not have) is read by info, convert,
package, render and lint alike, each saying the same in a warning; convert lists what glTF
cannot hold of it, and refuses with --fail-on-loss; package writes it back as it was."""

import pytest
from conftest import DATA, run_meshtool

MTL = b"newmtl My Material\nKd 1 0 0\nmap_Kd -colorspace sRGB tex.png\nnewmtl\nKd 0 1 0\n"
OBJ = b"mtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl My Material\nf 1/1 2/2 3/3\n"
WARNINGS = ["meshtool: warning: {d}/x.mtl:4: newmtl without a name: read as the material ''",
            "meshtool: warning: {d}/x.mtl: texture options not modelled, kept as written: -colorspace (1)"]


@pytest.fixture
def asset(tmp_path):
    (tmp_path / "x.mtl").write_bytes(MTL)
    (tmp_path / "x.obj").write_bytes(OBJ)
    (tmp_path / "tex.png").write_bytes((DATA / "mtl" / "checker.png").read_bytes())
    return tmp_path


@pytest.mark.parametrize("args", [
    ["info"], ["convert", "-o", "{d}/out.glb"], ["package", "-o", "{d}/pkg"],
    ["render", "-o", "{d}/x.png", "--size", "32,32"], ["lint"],
], ids=lambda a: a[0])
def test_every_command_reads_it_and_says_the_same(asset, args):
    d = str(asset)
    code, _, err = run_meshtool(args[0], f"{d}/x.obj", *[a.format(d=d) for a in args[1:]])
    assert code == 0, err
    lines = err.splitlines()
    if args[0] != "lint":   # lint reports on stdout and keeps its stderr for errors
        for warning in WARNINGS:
            assert warning.format(d=d) in lines


def test_convert_lists_what_gltf_cannot_hold_and_fail_on_loss_refuses(asset):
    d = str(asset)
    code, _, err = run_meshtool("convert", f"{d}/x.obj", "-o", f"{d}/x.glb", "--fail-on-loss")
    assert code == 1
    assert "GLB: dropped map_Kd -colorspace of 1 material (--fail-on-loss" in err
    assert not (asset / "x.glb").exists()


def test_package_writes_the_options_back(asset):
    d = str(asset)
    code, _, err = run_meshtool("package", f"{d}/x.obj", "-o", f"{d}/pkg")
    assert code == 0, err
    assert (asset / "pkg" / "x.mtl").read_bytes() == (
        b"newmtl My Material\nKd 1 0 0\nmap_Kd -colorspace sRGB tex.png\n\nnewmtl \nKd 0 1 0\n")


def test_an_obj_whose_materials_no_mtl_defines_lists_them_on_the_way_to_gltf(tmp_path):
    code, _, err = run_meshtool("convert", str(DATA / "mixed.obj"), "-o", str(tmp_path / "m.glb"),
                                "--fail-on-loss")
    assert code == 1
    assert "the definitions of 2 materials no MTL file gave (written as the default colour)" in err


def test_convert_says_when_a_texture_the_output_refers_to_does_not_exist(tmp_path):
    (tmp_path / "x.mtl").write_bytes(b"newmtl a\nKd 1 0 0\nmap_Kd gone.png\n")
    (tmp_path / "x.obj").write_bytes(b"mtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl a\n"
                                     b"f 1/1 2/1 3/1\n")
    code, _, err = run_meshtool("convert", str(tmp_path / "x.obj"), "-o", str(tmp_path / "x.gltf"))
    assert code == 0
    assert "meshtool: warning: 1 texture the output refers to not found: gone.png (written as its name)" \
        in err
    import json

    doc = json.loads((tmp_path / "x.gltf").read_text())
    assert [image["uri"] for image in doc["images"]] == ["gone.png"]
