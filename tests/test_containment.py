"""Whose files: an asset's references (glTF buffer and image URIs, OBJ mtllib, MTL map_*) resolve
only inside its own directory tree (meshtool.core.containment, docs/conventions.md); every command
that follows references refuses one outside with exit 3, naming the reference and its file, leaves
every input as it was and writes nothing; --allow-outside (lint: allow-outside) lets it through."""

from __future__ import annotations

import base64
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, run_meshtool

import meshtool
from meshtool import formats
from meshtool.core import containment
from meshtool.errors import InputError
from meshtool.ops.render.images import encode

TRIANGLE = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"


def _png() -> bytes:
    return encode([np.full((2, 2, 4), 200, np.uint8)])


def _tree(tmp_path: Path) -> dict[str, Path]:
    """asset/ (the inputs) and outside/ (what they must not reach): a glTF whose buffer is outside,
    one whose image is outside, an OBJ whose mtllib is outside and one whose MTL's texture is."""
    asset, outside = tmp_path / "asset", tmp_path / "outside"
    asset.mkdir()
    outside.mkdir()
    mesh = meshtool.parse_obj(TRIANGLE, "t.obj")
    from meshtool.ops.index import convert

    single = convert(mesh, index="single", compact=True)
    doc = json.loads(formats.write("gltf", single))
    buffer = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    (outside / "buf.bin").write_bytes(buffer)
    (outside / "tex.png").write_bytes(_png())
    (outside / "m.mtl").write_text("newmtl m\nKd 1 0 0\n")
    doc["buffers"][0]["uri"] = str(outside / "buf.bin")           # an absolute path
    (asset / "buffer.gltf").write_text(json.dumps(doc))
    inside = json.loads(formats.write("gltf", single))
    inside["images"] = [{"uri": "../outside/tex.png"}]            # a ../ climb
    inside["textures"] = [{"source": 0}]
    inside["materials"] = [{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    for p in inside["meshes"][0]["primitives"]:
        p["material"] = 0
    (asset / "image.gltf").write_text(json.dumps(inside))
    (asset / "mtllib.obj").write_bytes(b"mtllib ../outside/m.mtl\nusemtl m\n" + TRIANGLE)
    (asset / "tex.mtl").write_text("# a texture outside\nnewmtl m\nmap_Kd ../outside/tex.png\n")
    (asset / "texture.obj").write_bytes(b"mtllib tex.mtl\nusemtl m\n" + TRIANGLE)
    return {"asset": asset, "outside": outside}


def _hashes(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


# (input, the reference named, the file named as holding it)
CASES = [("buffer.gltf", "buf.bin", "buffer.gltf"), ("image.gltf", "../outside/tex.png", "image.gltf"),
         ("mtllib.obj", "../outside/m.mtl", "mtllib.obj"), ("texture.obj", "../outside/tex.png", "tex.mtl:3")]


def _commands(src: Path, out: Path) -> dict[str, list]:
    return {"info": ["info", src], "render": ["render", src, "-o", out / "r.png", "--color", "texture"],
            "package": ["package", src, "-o", out / "pkg"],
            "convert": ["convert", src, "-o", out / "c.glb", "--embed"],
            "convert-stl": ["convert", src, "-o", out / "c.stl"],
            "lint": ["lint", src, "--select", "ALL"]}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["info", "render", "package", "convert", "convert-stl", "lint"])
def test_every_command_refuses_a_reference_outside(tmp_path, case, command):
    tree = _tree(tmp_path)
    name, reference, holder = case
    out = tmp_path / "out"
    out.mkdir()
    before = _hashes(tmp_path)
    code, stdout, stderr = run_meshtool(*_commands(tree["asset"] / name, out)[command])
    # (an STL holds no materials, but an OBJ's MTL files and textures are still resolved: the
    # output may not overwrite them, so one outside the tree is refused there too)
    assert code == 3, stderr
    assert "Traceback" not in stderr
    line = next(x for x in stderr.splitlines() if x.startswith("meshtool: error:"))
    assert f"{tree['asset'] / holder.split(':')[0]}" in line and reference in line, line
    assert holder in line and "outside the asset's directory" in line and "--allow-outside" in line, line
    assert _hashes(tmp_path) == before   # every input as it was, and nothing written
    assert not any(out.iterdir())
    assert b"root:" not in stdout


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["info", "render", "package", "convert", "lint"])
def test_allow_outside_lets_it_through(tmp_path, case, command):
    tree = _tree(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    args = _commands(tree["asset"] / case[0], out)[command]
    code, stdout, stderr = run_meshtool(*args, "--allow-outside", tree["outside"])
    assert code in (0, 1), stderr    # lint may find something: not an input error
    assert "outside the asset" not in stderr
    if command == "package":
        copied = sorted(p.name for p in (out / "pkg").rglob("*") if p.is_file())
        assert case[0].replace(".gltf", ".obj") in copied
        if case[0] in ("texture.obj", "image.gltf"):
            assert "tex.png" in copied
    if command == "convert":
        glb = formats.read("glb", (out / "c.glb").read_bytes(), "c.glb")
        assert glb.n_faces == 1
        if case[0] in ("texture.obj", "image.gltf"):   # --embed read the allowed texture
            assert _png() in (out / "c.glb").read_bytes()


def test_glb_buffer_uri_to_etc_passwd_is_refused_not_converted(tmp_path):
    """The reproducer: a .gltf whose buffer is /etc/passwd converted to STL exited 0 with root:x:0:0
    in the STL."""
    tree = _tree(tmp_path)
    doc = json.loads((tree["asset"] / "buffer.gltf").read_text())
    doc["buffers"][0]["uri"] = "/etc/passwd"
    doc["buffers"][0]["byteLength"] = 36
    src = tree["asset"] / "evil.gltf"
    src.write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("convert", src, "-o", tmp_path / "x.stl")
    assert code == 3
    assert stderr.strip() == (f"meshtool: error: {src}: glTF: buffer 0: uri '/etc/passwd' refers to "
                              f"/etc/passwd, outside the asset's directory {tree['asset']} "
                              "(--allow-outside PATH to allow it)")
    assert not (tmp_path / "x.stl").exists()


@pytest.mark.parametrize("uri", ["file:///etc/passwd", "file:/etc/passwd", "%2e%2e/outside/buf.bin",
                                 "sub/../../outside/buf.bin", "link/buf.bin"])
def test_every_spelling_of_outside_is_refused(tmp_path, uri):
    tree = _tree(tmp_path)
    os.symlink(tree["outside"], tree["asset"] / "link")   # a symlink inside that escapes
    doc = json.loads((tree["asset"] / "buffer.gltf").read_text())
    doc["buffers"][0]["uri"] = uri
    src = tree["asset"] / "evil.gltf"
    src.write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("info", src)
    assert code == 3
    assert f"uri {uri!r} refers to" in stderr and "outside the asset's directory" in stderr


def test_a_buffer_inside_a_subdirectory_and_data_uris_are_fine(tmp_path):
    tree = _tree(tmp_path)
    (tree["asset"] / "bin").mkdir()
    os.replace(tree["outside"] / "buf.bin", tree["asset"] / "bin" / "b.bin")
    doc = json.loads((tree["asset"] / "buffer.gltf").read_text())
    doc["buffers"][0]["uri"] = "bin/b.bin"
    (tree["asset"] / "ok.gltf").write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("info", tree["asset"] / "ok.gltf")
    assert code == 0, stderr
    code, stdout, _ = run_meshtool("convert", DATA / "cube.obj", "-o", tmp_path / "c.gltf")
    assert code == 0 and run_meshtool("info", tmp_path / "c.gltf")[0] == 0   # data: URIs


def test_a_missing_reference_outside_is_refused_like_an_existing_one(tmp_path):
    """Decided by name: the answer does not tell whether a file outside exists."""
    tree = _tree(tmp_path)
    (tree["asset"] / "gone.obj").write_bytes(b"mtllib ../outside/nothing.mtl\n" + TRIANGLE)
    code, _, stderr = run_meshtool("info", tree["asset"] / "gone.obj")
    assert code == 3 and "'../outside/nothing.mtl' refers to" in stderr


def test_absolute_texture_of_another_machine_is_found_by_its_name_inside(tmp_path):
    tree = _tree(tmp_path)
    (tree["asset"] / "tex.png").write_bytes(_png())
    (tree["asset"] / "abs.mtl").write_text(f"newmtl m\nmap_Kd {tree['outside'] / 'tex.png'}\n")
    (tree["asset"] / "abs.obj").write_bytes(b"mtllib abs.mtl\nusemtl m\n" + TRIANGLE)
    code, stdout, stderr = run_meshtool("info", tree["asset"] / "abs.obj")
    assert code == 0, stderr
    assert "textures (1): " in stdout.decode() and "not found" not in stdout.decode()
    (tree["asset"] / "tex.png").unlink()
    code, _, stderr = run_meshtool("info", tree["asset"] / "abs.obj")
    assert code == 3 and f"{tree['asset'] / 'abs.mtl'}:2: '{tree['outside'] / 'tex.png'}'" in stderr


def test_lint_config_allow_outside(tmp_path):
    tree = _tree(tmp_path)
    src = tree["asset"] / "texture.obj"
    (tree["asset"] / "meshtool.toml").write_text('[lint]\nallow-outside = ["../outside"]\n')
    code, _, stderr = run_meshtool("lint", src, "--select", "MT5")
    assert code == 0, stderr
    (tree["asset"] / "meshtool.toml").write_text('[lint]\nallow-outside = "../outside"\n')
    code, _, stderr = run_meshtool("lint", src, "--select", "MT5")
    assert code == 2 and "allow-outside: expected a list of paths" in stderr


def test_lint_refuses_a_reference_only_where_a_rule_looks(tmp_path):
    """lint's files layer (meshtool.files.lint_inputs) finds the MTL files and textures up front but
    keeps a reference outside as that library's or texture's error: only a rule that looks at it
    refuses the file (exit 3), so `--select MT1` lints the same files as before the move."""
    from meshtool.files.lint_inputs import material_files

    tree = _tree(tmp_path)
    for name, looks, ignores, where in [("mtllib.obj", "MT502", "MT1", "mtllib.obj"),
                                        ("texture.obj", "MT503", "MT501", "tex.mtl:3")]:
        src = tree["asset"] / name
        code, _, stderr = run_meshtool("lint", src, "--select", ignores)
        assert code == 0, stderr
        code, _, stderr = run_meshtool("lint", src, "--select", looks)
        assert code == 3 and f"{where}: '../outside/" in stderr and "outside the asset" in stderr, stderr
    def found(name):
        return material_files(meshtool.read_obj(tree["asset"] / name), str(tree["asset"] / name))

    (library,) = found("texture.obj")
    assert (library.index, library.name, library.error) == (0, "tex.mtl", None)
    assert list(library.scan.materials) == ["m"]
    (lookup,) = library.found
    assert isinstance(lookup, InputError) and lookup.line == 3
    with pytest.raises(InputError, match="outside the asset"):
        library.texture_found(0)
    (library,) = found("mtllib.obj")
    assert library.scan is None and library.found == [] and "outside the asset" in str(library.error)


def test_batch_refuses_and_allows_per_item(tmp_path):
    tree = _tree(tmp_path)
    out, report = tmp_path / "out", tmp_path / "r.jsonl"
    before = _hashes(tree["asset"])
    code, _, stderr = run_meshtool("batch", tree["asset"] / "texture.obj", tree["asset"] / "buffer.gltf",
                                   "--out", f"{out}/{{stem}}.glb", "--report", report, "--progress", "none",
                                   "--", "convert", "--embed")
    assert code == 3, stderr
    records = [json.loads(line) for line in report.read_text().splitlines()]
    assert [r["status"] for r in records] == ["bad_input", "bad_input"]
    assert all("outside the asset's directory" in r["error"] for r in records)
    assert not out.exists() or not any(out.iterdir())
    assert _hashes(tree["asset"]) == before
    code, _, stderr = run_meshtool("batch", tree["asset"] / "texture.obj", tree["asset"] / "buffer.gltf",
                                   "--out", f"{out}/{{stem}}.glb", "--progress", "none",
                                   "--", "convert", "--embed", "--allow-outside", tree["outside"])
    assert code == 0, stderr
    assert sorted(p.name for p in out.iterdir()) == ["buffer.glb", "texture.glb"]


def test_the_rule_in_python():
    root = os.path.realpath("/tmp")
    assert containment.is_inside("/tmp/a/b", root)
    assert not containment.is_inside("/tmp/../etc/passwd", root)
    with pytest.raises(InputError, match=r"^m.mtl:4: 'x' refers to /etc/x, outside"):
        containment.check_inside("/etc/x", root, "x", "m.mtl", 4)
    with containment.allow_outside(["/etc"]):
        assert containment.is_inside("/etc/x", root)
    assert not containment.is_inside("/etc/x", root)
    with pytest.raises(InputError, match="names another machine"):
        containment.resolve_uri("file://host/x", "/tmp", root, "a.gltf", "buffer 0")
    with pytest.raises(InputError, match="cannot be read"):
        containment.resolve_uri("http://example.com/x.bin", "/tmp", root, "a.gltf", "buffer 0")
