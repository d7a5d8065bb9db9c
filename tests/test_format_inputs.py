"""Untrusted input in the other formats: values the readers refuse (exit 3, located), counts checked
against the bytes before memory is reserved, the empty OFF meshtool writes, JSON nested past any
parser's depth, what a GLB/glTF drops listed as the other formats list it, and binary formats
piped into standard input told apart by their magic bytes."""

from __future__ import annotations

import hashlib
import json
import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, run_meshtool

import meshtool
from meshtool import formats
from meshtool.ops.index import convert

TRIANGLE = b"v 0 0 0\nv 1.5 0 0\nv 0 1 0\nf 1 2 3\n"


def _single(obj: bytes = TRIANGLE):
    return convert(meshtool.parse_obj(obj, "t.obj"), index="single", compact=True)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _refused(tmp_path, name: str, data: bytes, expected: str, commands=("info", "convert", "normals")):
    """Each command exits 3 with exactly `expected` (after 'meshtool: error: PATH'), the input as it
    was, nothing written."""
    src = tmp_path / name
    src.write_bytes(data)
    digest = _digest(src)
    for command in commands:
        out = tmp_path / f"out-{command}.obj"
        args = [command, src] + ([] if command == "info" else ["-o", out])
        code, stdout, stderr = run_meshtool(*args)
        assert code == 3, (command, stderr)
        assert stderr.strip() == f"meshtool: error: {src}{expected}", (command, stderr)
        assert not out.exists() and _digest(src) == digest


# ------------------------------------------------------------------ non-finite positions

def test_off_nan_and_inf_are_refused_with_the_line(tmp_path):
    data = b"OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"
    _refused(tmp_path, "nan.off", data, ":4: OFF: vertex 1: non-finite coordinate (nan 0 0)")
    data = b"OFF\n# a comment\n3 1 0\n0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n"
    _refused(tmp_path, "inf.off", data, ":6: OFF: vertex 2: non-finite coordinate (0 -inf 0)")


def test_off_nan_makes_diff_exit_3_not_hausdorff_na(tmp_path):
    src = tmp_path / "nan.off"
    src.write_bytes(b"OFF\n3 1 0\n0 0 0\nNaN 0 0\n0 1 0\n3 0 1 2\n")
    code, _, stderr = run_meshtool("diff", DATA / "cube.obj", src)
    assert code == 3 and "OFF: vertex 1: non-finite coordinate" in stderr


def _glb_with(value: float) -> bytes:
    """A GLB triangle whose one 1.5 coordinate is `value` (patched in the binary chunk)."""
    data = bytearray(formats.write("glb", _single()))
    at = data.find(struct.pack("<f", 1.5))
    data[at:at + 4] = struct.pack("<f", value)
    return bytes(data)


def test_glb_nan_and_inf_positions_are_refused_with_the_accessor_and_vertex(tmp_path):
    expected = ": glTF: accessor 0 (mesh 0 primitive 0 POSITION): vertex 1: non-finite value (nan, 0.0, 0.0)"
    _refused(tmp_path, "nan.glb", _glb_with(float("nan")), expected)
    expected = ": glTF: accessor 0 (mesh 0 primitive 0 POSITION): vertex 1: non-finite value (inf, 0.0, 0.0)"
    _refused(tmp_path, "inf.glb", _glb_with(float("inf")), expected)


def test_gltf_position_overflowing_in_the_node_transform_is_refused(tmp_path):
    doc = json.loads(formats.write("gltf", _single()))
    doc["nodes"][0]["scale"] = [1.5e308, 1, 1]   # 1.5 x 1.5e308 overflows
    src = tmp_path / "big.gltf"
    src.write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("info", src)
    assert code == 3 and "POSITION): vertex 1: non-finite value (inf, 0.0, 0.0)" in stderr


# ------------------------------------------------------------------ counts against the bytes

def _ply(face_count: int) -> bytes:
    header = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
              b"property float y\nproperty float z\nelement face 1\n"
              b"property list uint int vertex_indices\nend_header\n")
    body = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes()
    return header + body + struct.pack("<I", face_count) + struct.pack("<3i", 0, 1, 2)


def test_ply_face_list_count_0xffffffff_is_refused_before_memory(tmp_path):
    data = _ply(0xFFFFFFFF)
    at = data.index(b"end_header\n") + 11 + 36
    _refused(tmp_path, "huge.ply", data,
             f": byte {at}: element face row 0 of 1: truncated (a list of 4294967295 values needs "
             "17179869184 bytes, 16 left)")
    assert formats.read("ply", _ply(3), "ok.ply").n_faces == 1


def test_ply_ascii_list_length_inf_and_unicode_counts_are_refused(tmp_path):
    head = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    data = head + (b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                   b"0 0 0\n1 0 0\n0 1 0\ninf 0 1 2\n")
    src = tmp_path / "inf.ply"
    src.write_bytes(data)
    code, _, stderr = run_meshtool("info", src)
    assert code == 3 and stderr.strip() == \
        f"meshtool: error: {src}:13: element face row 0: list length inf is not a count"
    src.write_bytes(head.replace(b"vertex 3", "vertex \u00b3".encode()) + b"end_header\n")
    code, _, stderr = run_meshtool("info", src)
    assert code == 3 and f"{src}:3: bad header line 'element vertex" in stderr


def test_gltf_accessor_count_without_a_buffer_view_is_checked(tmp_path):
    doc = json.loads(formats.write("gltf", _single()))
    doc["accessors"][0].pop("bufferView")
    doc["accessors"][0]["count"] = 10**12
    src = tmp_path / "count.gltf"
    src.write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("info", src)
    assert code == 3 and stderr.strip() == (
        f"meshtool: error: {src}: glTF: accessor 0 (mesh 0 primitive 0 POSITION): count 1000000000000 "
        "without a bufferView is more than the file's buffers hold (42 bytes)")


def test_ply_element_of_no_properties_with_a_huge_count(tmp_path):
    data = _ply(3).replace(b"element face 1", b"element nothing 99999999999999\nelement face 1")
    mesh = formats.read("ply", data, "x.ply")
    assert mesh.n_faces == 1


# ------------------------------------------------------------------ the empty OFF

def test_the_empty_off_meshtool_writes_reads_as_an_empty_mesh(tmp_path):
    code, stdout, stderr = run_meshtool("info", "--from", "off", "--json", input=b"OFF\n0 0 0\n")
    assert code == 0, stderr
    report = json.loads(stdout)
    assert (report["positions"], report["faces"], report["corners"]) == (0, 0, 0)
    empty = tmp_path / "empty.off"
    code, _, stderr = run_meshtool("convert", "--from", "off", "-o", empty, input=b"OFF\n0 0 0\n")
    assert code == 0, stderr
    assert empty.read_bytes() == b"OFF\n0 0 0\n"


# ------------------------------------------------------------------ JSON depth, GLB magic

def _glb_of_json(text: bytes) -> bytes:
    text += b" " * ((-len(text)) % 4)
    head = struct.pack("<III", 0x46546C67, 2, 20 + len(text))
    return head + struct.pack("<II", len(text), 0x4E4F534A) + text


@pytest.mark.parametrize("name", ["deep.gltf", "deep.glb"])
def test_json_nested_20000_levels_is_exit_3(tmp_path, name):
    text = b'{"asset": {"version": "2.0"}, "x": ' + b"[" * 20000 + b"]" * 20000 + b"}"
    data = _glb_of_json(text) if name.endswith(".glb") else text
    start = 20 if name.endswith(".glb") else 0
    _refused(tmp_path, name, data, f": byte {start + 35 + 255}: JSON nested too deeply", ("info", "convert"))


@pytest.mark.parametrize("data", [b"", b"GLTF" + bytes(16), b'{"asset": {}}'], ids=["empty", "magic", "json"])
def test_a_glb_that_is_not_one_says_so(tmp_path, data):
    expected = ": byte 0: not a GLB file (it does not start with 'glTF'" + (
        ": the file is empty)" if not data else ")")
    _refused(tmp_path, "x.glb", data, expected, ("info", "convert"))


# ------------------------------------------------------------------ losses of a GLB

def test_glb_lists_unused_positions_and_an_empty_object_as_ply_does(tmp_path):
    src = tmp_path / "unused.obj"
    src.write_bytes(b"v 5 5 5\nv 0 0 0\nv 1 0 0\nv 0 1 0\no empty\no full\nf 2 3 4\n")
    digest = _digest(src)
    listed = {}
    for ext in ("glb", "gltf", "ply", "off", "stl"):
        out = tmp_path / f"x.{ext}"
        code, _, stderr = run_meshtool("convert", src, "-o", out, "--fail-on-loss")
        assert code == 1, (ext, stderr)
        assert not out.exists()
        listed[ext] = stderr
    assert "1 unused position" in listed["glb"] and "1 unused position" in listed["stl"]
    assert "unused position" not in listed["ply"] + listed["off"]   # they keep it
    assert "1 empty object" in listed["glb"] and "1 empty object" in listed["gltf"]
    assert listed["glb"].strip() == ("meshtool: error: GLB: dropped 1 empty object, 1 unused position "
                                     f"(--fail-on-loss: nothing written to {tmp_path / 'x.glb'})")
    assert _digest(src) == digest


# ------------------------------------------------------------------ package warning location

def test_package_warning_for_a_gltf_texture_has_no_none_line(tmp_path):
    doc = json.loads(formats.write("gltf", _single()))
    doc["images"] = [{"uri": "missing.png"}]
    doc["textures"] = [{"source": 0}]
    doc["materials"] = [{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
    src = tmp_path / "evil.gltf"
    src.write_text(json.dumps(doc))
    code, _, stderr = run_meshtool("package", src, "-o", tmp_path / "pkg")
    assert code == 0, stderr
    assert "None" not in stderr
    assert f"map_Kd texture 'missing.png' of material 'm' ({src}) not found: written unchanged" in stderr


# ------------------------------------------------------------------ standard input by magic bytes

@pytest.mark.parametrize("fmt", ["glb", "gltf", "ply", "ply-ascii", "stl", "stl-ascii", "off"])
def test_every_format_piped_into_info_without_from(fmt):
    mesh = _single(meshtool.format_obj(meshtool.read_obj(DATA / "cube.obj")))
    from meshtool.ops.triangulate import triangulate

    data = bytes(formats.write(fmt, convert(triangulate(mesh), index="single", compact=True)))
    assert formats.detect(data) == fmt.split("-")[0]
    code, stdout, stderr = run_meshtool("info", "--json", input=data)
    assert code == 0, stderr
    assert json.loads(stdout)["faces"] == 12


def test_obj_on_stdin_is_still_obj_and_unknown_binary_says_use_from():
    code, stdout, _ = run_meshtool("info", "--json", input=(DATA / "cube.obj").read_bytes())
    assert code == 0 and json.loads(stdout)["faces"] == 6
    code, _, stderr = run_meshtool("info", input=b"\x00\x01\x02binary")
    assert code == 3
    assert "use --from FORMAT" in stderr and stderr.startswith("meshtool: error: <stdin>:1:")
    assert formats.detect(b"v 0 0 0\n") is None and formats.detect(b"") is None
    assert formats.detect(b"# c\n  # d\nOFF 3 1 0\n") == "off"
