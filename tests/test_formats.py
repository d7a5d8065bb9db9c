"""meshtool.formats: glTF/GLB, PLY, STL, OFF written and read back (by meshtool, trimesh, pyvista,
the Khronos glTF-Validator), the loss listing, --fail-on-loss, bad files (exit 3, located)."""

import json
import os
import struct

import numpy as np
import pytest
from conftest import DATA, run_meshtool
from helpers_gltf import validate

import meshtool
from meshtool import formats
from meshtool.errors import InputError, MeshtoolWarning
from meshtool.obj import parse_obj
from meshtool.ops.index import convert
from meshtool.ops.triangulate import triangulate

F32 = dict(rtol=0, atol=2e-7)


def _obj(name):
    return parse_obj((DATA / name).read_bytes(), source=name)


def _write(mesh, path, to_format=None):
    """meshtool.write (format by extension, or to_format), as `convert -o PATH` runs it."""
    meshtool.write(mesh, path, to_format)
    return path


def _read(path):
    return meshtool.read(path)


def _corner_table(mesh):
    """One sorted row per triangle corner set: positions, texcoords, normals (float32-rounded)."""
    tri = triangulate(mesh) if not mesh.is_triangle_mesh() else mesh
    cp, ct, cn = (a.reshape(-1, 3) for a in (tri.corner_position, tri.corner_texcoord, tri.corner_normal))
    cols = [tri.positions[cp].reshape(len(cp), -1)]
    if (ct >= 0).all():
        cols.append(tri.texcoords[ct, :2].reshape(len(cp), -1))
    if (cn >= 0).all():
        cols.append(tri.normals[cn].reshape(len(cp), -1))
    table = np.concatenate(cols, axis=1).astype(np.float32)
    return table[np.lexsort(table.T[::-1])]


@pytest.mark.parametrize("name", ["sphere.obj", "mixed.obj", "cube.obj", "lines_points.obj"])
@pytest.mark.parametrize("ext", ["glb", "gltf"])
def test_gltf_passes_the_khronos_validator(tmp_path, name, ext):
    path = _write(_obj(name), tmp_path / f"out.{ext}")
    issues = validate(path)
    assert issues["numErrors"] == 0, issues["messages"]
    assert issues["numWarnings"] == 0, issues["messages"]


@pytest.mark.parametrize("name", ["sphere.obj", "mixed.obj", "cube.obj"])
def test_obj_glb_obj_keeps_every_corner(tmp_path, name):
    mesh = _obj(name)
    back = _read(_write(mesh, tmp_path / "m.glb"))
    tri = triangulate(mesh)
    assert back.n_faces == tri.n_faces
    assert back.is_triangle_mesh()
    np.testing.assert_allclose(_corner_table(back), _corner_table(tri), **F32)
    # objects, groups and materials come back by name, face for face
    assert sorted(back.group_names) == sorted(n for n in mesh.group_names)
    assert back.material_names == mesh.material_names
    for attr in ("group", "material"):
        names_b = getattr(back, attr + "_names")
        names_a = getattr(mesh, attr + "_names")
        got = sorted((names_b[i] if i >= 0 else "") for i in getattr(back, "face_" + attr))
        want = sorted((names_a[i] if i >= 0 else "") for i in getattr(tri, "face_" + attr))
        assert got == want


def test_sphere_glb_layout(tmp_path):
    mesh = _obj("sphere.obj")
    data = _write(mesh, tmp_path / "s.glb").read_bytes()
    magic, version, length = struct.unpack_from("<III", data)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    doc = json.loads(data[20:20 + struct.unpack_from("<I", data, 12)[0]])
    (prim,) = doc["meshes"][0]["primitives"]
    assert sorted(prim["attributes"]) == ["NORMAL", "POSITION", "TEXCOORD_0"]
    single = convert(mesh, index="single", compact=True)
    assert doc["accessors"][prim["attributes"]["POSITION"]]["count"] == len(single.positions) == 559
    assert doc["accessors"][prim["indices"]]["componentType"] == 5123   # uint16: 559 vertices
    assert doc["accessors"][prim["indices"]]["count"] == 3 * 960


def test_trimesh_and_pyvista_read_what_meshtool_writes(tmp_path):
    import pyvista as pv
    import trimesh

    mesh = _obj("sphere.obj")
    single = convert(mesh, index="single", compact=True)
    for ext in ("glb", "gltf", "ply", "stl", "off"):
        path = _write(mesh, tmp_path / f"s.{ext}")
        tm = trimesh.load(path, process=False, force="mesh")
        assert len(tm.faces) == 960, ext
        if ext in ("glb", "gltf", "ply"):
            np.testing.assert_allclose(tm.visual.uv, single.texcoords, **F32)
    for ext in ("glb", "ply", "stl"):
        pvm = pv.read(tmp_path / f"s.{ext}")
        pvm = pvm.combine() if isinstance(pvm, pv.MultiBlock) else pvm
        assert pvm.n_cells == 960, ext
        if ext == "glb":
            uv = np.asarray(pvm.point_data["TEXCOORD_0"])
            flipped = np.column_stack([single.texcoords[:, 0], 1 - single.texcoords[:, 1]])
            np.testing.assert_allclose(uv, flipped, **F32)
        if ext == "ply":
            np.testing.assert_allclose(np.asarray(pvm.active_texture_coordinates), single.texcoords, **F32)


@pytest.mark.parametrize("to", ["ply", "ply-double", "ply-ascii"])
def test_ply_round_trip_keeps_polygons_float32_or_exact(tmp_path, to):
    """Binary PLY stores float32 (each value rounded once, the rounding counted in a warning);
    ply-double and ply-ascii store float64: nothing rounded."""
    mesh = _obj("mixed.obj")
    with pytest.warns(MeshtoolWarning) as record:
        path = _write(mesh, tmp_path / "m.ply", to_format=to)
    data = path.read_bytes()
    assert data.startswith(b"ply\nformat " + (b"ascii" if to == "ply-ascii" else b"binary_"))
    assert (b"property float x\n" in data) == (to == "ply")
    assert (b"property double x\n" in data) == (to != "ply")
    rounding = [str(w.message) for w in record if "rounded" in str(w.message)]
    # mixed.obj: 6 of its texcoords are not float32 numbers (0.1, 0.7, ...), its positions are
    assert rounding == (["PLY: 6 of 208 values rounded to float32 (6 texcoord; --to ply-double writes "
                         "float64)"] if to == "ply" else [])
    back = _read(path)
    single = convert(mesh, index="single", compact=True)
    rounded = (lambda a: a.astype(np.float32).astype(np.float64)) if to == "ply" else (lambda a: a)
    # 2 triangles, 3 quads, 2 hexagons
    np.testing.assert_array_equal(back.face_degrees(), mesh.face_degrees())
    np.testing.assert_array_equal(back.positions, rounded(single.positions))
    np.testing.assert_array_equal(back.positions[back.corner_position],
                                  rounded(mesh.positions[mesh.corner_position]))
    has_t = mesh.corner_texcoord >= 0
    np.testing.assert_array_equal(back.texcoords[back.corner_position[has_t]],
                                  rounded(mesh.texcoords[mesh.corner_texcoord[has_t]]))
    assert (back.texcoords != single.texcoords).sum() == (6 if to == "ply" else 0)


def test_ply_reads_big_endian_mixed_lists_colours_and_wedge_texcoords(tmp_path):
    header = (b"ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
              b"property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
              b"element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n"
              b"element edge 1\nproperty int a\nproperty int b\nend_header\n")
    vert = np.zeros(5, np.dtype([("p", ">f4", 3), ("c", "u1", 3)]))
    vert["p"] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]]
    vert["c"] = [[255, 0, 0]] * 5
    quad = struct.pack(">B4iB8f", 4, 0, 1, 2, 3, 8, 0, 0, 1, 0, 1, 1, 0, 1)
    tri = struct.pack(">B3iB6f", 3, 1, 4, 2, 6, .5, 0, 1, 0, .5, 1)
    data = header + vert.tobytes() + quad + tri + struct.pack(">2i", 0, 1)
    mesh = formats.read("ply", data, "t.ply")
    assert mesh.face_degrees().tolist() == [4, 3]
    assert mesh.corner_position.tolist() == [0, 1, 2, 3, 1, 4, 2]
    assert mesh.texcoords[mesh.corner_texcoord].tolist()[4] == [0.5, 0.0]
    assert mesh.colors.tolist()[0] == [1.0, 0.0, 0.0]
    with pytest.raises(InputError, match=r"byte \d+: element face row 1 of 2: truncated"):
        formats.read("ply", data[:-30], "t.ply")


@pytest.mark.parametrize("to", ["stl", "stl-ascii"])
def test_stl_round_trip_float32_and_weld(tmp_path, to):
    mesh = _obj("sphere.obj")
    path = _write(mesh, tmp_path / "s.stl", to_format=to)
    if to == "stl":
        assert len(path.read_bytes()) == 84 + 50 * 960
    back = _read(path)
    assert back.n_faces == 960 and len(back.positions) == 2880    # a triangle soup
    np.testing.assert_array_equal(back.positions, mesh.positions[mesh.corner_position].astype(np.float32))
    code, out, err = run_meshtool("convert", path, "--weld", "-o", tmp_path / "w.obj")
    assert code == 0, err
    welded = parse_obj((tmp_path / "w.obj").read_bytes())
    soup = mesh.positions[mesh.corner_position].astype(np.float32)
    assert len(welded.positions) == len(np.unique(soup, axis=0))
    assert welded.n_faces == 960


def test_off_round_trip(tmp_path):
    mesh = _obj("mixed.obj")
    back = _read(_write(mesh, tmp_path / "m.off"))
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.face_start, mesh.face_start)
    np.testing.assert_array_equal(back.corner_position, mesh.corner_position)


def test_loss_is_listed_and_fail_on_loss_exits_1(tmp_path):
    code, _, err = run_meshtool("convert", DATA / "mixed.obj", "-o", tmp_path / "m.stl")
    assert code == 0
    assert err == ("meshtool: warning: STL: dropped 12 texcoords, 1 normal, 4 groups, 2 materials, "
                   "2 smoothing groups, 5 polygons triangulated\n")
    code, _, err = run_meshtool("convert", DATA / "mixed.obj", "-o", tmp_path / "f.ply", "--fail-on-loss")
    assert code == 1
    assert err == ("meshtool: error: PLY: dropped 4 groups, 2 materials, 2 smoothing groups "
                   f"(--fail-on-loss: nothing written to {tmp_path / 'f.ply'})\n")
    assert not (tmp_path / "f.ply").exists()
    code, _, err = run_meshtool("convert", DATA / "sphere.obj", "-o", tmp_path / "s.glb", "--fail-on-loss")
    assert (code, err) == (0, "")


def test_from_and_to_on_pipes(tmp_path):
    ply = _write(_obj("sphere.obj"), tmp_path / "s.ply").read_bytes()
    code, out, err = run_meshtool("triangulate", "--from", "ply", "--to", "glb", input=ply)
    assert code == 0, err
    assert out[:4] == b"glTF"
    assert formats.read("glb", out, "<stdout>").n_faces == 960
    code, out, err = run_meshtool("info", "--from", "glb", "--json", input=out)
    assert json.loads(out)["faces"] == 960


def _glb(tmp_path):
    return _write(_obj("sphere.obj"), tmp_path / "s.glb").read_bytes()


def test_bad_glb_files_are_located_input_errors(tmp_path):
    data = _glb(tmp_path)
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + json_len])
    cases = {
        "truncated": (data[:1000], "byte 8: GLB length"),
        "header": (data[:15], "byte 15: GLB header truncated"),
        "json": (data[:20] + b"[" + data[21:], "byte 2[0-9]: JSON: "),
    }
    doc["accessors"][0]["count"] = 10 ** 6
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    rest = data[20 + json_len:]
    big = struct.pack("<III", 0x46546C67, 2, 20 + len(text) + len(rest)) + struct.pack("<II", len(text),
                                                                                        0x4E4F534A)
    cases["accessor"] = (big + text + rest,
                         "accessor 0 (mesh 0 primitive 0 POSITION): bytes 0..12000000 past")
    for what, (bad, message) in cases.items():
        path = tmp_path / f"{what}.glb"
        path.write_bytes(bad)
        code, _, err = run_meshtool("info", path) if what in ("truncated", "accessor") else (3, "", "")
        if what in ("truncated", "accessor"):
            assert code == 3 and message in err and str(path) in err, (what, err)
        with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
            formats.read("glb", bad, str(path))


def test_every_truncation_of_a_binary_file_is_an_input_error(tmp_path):
    mesh = _obj("mixed.obj")
    for ext, name in (("glb", "glb"), ("ply", "ply"), ("stl", "stl")):
        data = _write(mesh, tmp_path / f"m.{ext}").read_bytes()
        for cut in range(0, len(data) - 1, 7):
            try:
                formats.read(name, data[:cut], "t")
            except InputError:
                continue
            raise AssertionError(f"{ext} cut at {cut} of {len(data)} read without an error")


def test_bad_text_files_name_the_line(tmp_path):
    cases = {
        "a.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                  b"0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n", "a.ply:11: 'x' is not a number"),
        "b.ply": (b"ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\nend_header\n1\n2\n",
                  "b.ply:7: element vertex: the file ends at row 2 of 9"),
        "c.off": (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "c.off:6: OFF: vertex index 5 out of range"),
        "d.stl": (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n"
                  b"endsolid\n", "d.stl:2: STL: facet 0 has 2 vertices (needs 3)"),
        "e.stl": (b"\0" * 80 + struct.pack("<I", 5) + b"\0" * 60, "byte 80: 5 facets need 334 bytes"),
        "f.gltf": (b'{"asset": {"version": "2.0"},\n "buffers": [\n', "line 3: JSON"),
    }
    for name, (data, message) in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        code, _, err = run_meshtool("info", path)
        assert code == 3, (name, err)
        assert message in err, (name, err)


def _png_1x1() -> bytes:
    import zlib

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\0\xff\0\0")) + chunk(b"IEND", b""))


@pytest.mark.parametrize("name", ["glb", "gltf"])
def test_gltf_materials_base_colour_and_embedded_texture(tmp_path, name):
    png = tmp_path / "red.png"
    png.write_bytes(_png_1x1())
    mesh = convert(triangulate(_obj("mixed.obj")), index="single", compact=True)
    assert mesh.material_names == ["blue", "green"]
    materials = [{"base_color": (0.0, 0.0, 1.0, 1.0), "texture": str(png)}, None]
    data = formats.write(name, mesh, materials=materials, embed=True)
    doc = json.loads(data[20:20 + struct.unpack_from("<I", data, 12)[0]] if name == "glb" else data)
    blue, green, untextured = doc["materials"]   # blue without its texture: faces with no texcoords
    assert untextured["extras"] == {"meshtool": "untextured", "material": 0}
    assert "baseColorTexture" not in untextured["pbrMetallicRoughness"]
    assert blue["pbrMetallicRoughness"]["baseColorFactor"] == [0.0, 0.0, 1.0, 1.0]
    assert green["pbrMetallicRoughness"]["baseColorFactor"] == [0.8, 0.8, 0.8, 1.0]
    image = doc["images"][blue["pbrMetallicRoughness"]["baseColorTexture"]["index"]]
    if name == "glb":
        assert image["mimeType"] == "image/png" and "bufferView" in image
    else:
        assert image["uri"].startswith("data:image/png;base64,")
    path = tmp_path / f"m.{name}"
    path.write_bytes(data)
    issues = validate(path)
    assert issues["numErrors"] == 0, issues["messages"]
    back = formats.read(name, data, str(path))
    assert back.material_names == ["blue", "green"]


def _json_paths(value, path=()):
    yield path
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _json_paths(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _json_paths(v, (*path, i))


def test_any_json_value_in_any_place_is_read_or_an_input_error(tmp_path):
    """Every field of a real .gltf replaced by values of every JSON type: a mesh or InputError."""
    data = _write(_obj("mixed.obj"), tmp_path / "m.gltf").read_bytes()
    doc = json.loads(data)
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64,"  # the buffer: its own case
    buffer = json.loads(data)["buffers"][0]["uri"]
    replacements = [None, -1, 3, 2 ** 40, "x", [0], {}, True]
    outcomes = {"read": 0, "InputError": 0}
    for path in list(_json_paths(doc))[1:]:
        for value in replacements:
            bad = json.loads(json.dumps(doc))
            bad["buffers"][0]["uri"] = buffer
            target = bad
            for key in path[:-1]:
                target = target[key]
            target[path[-1]] = value
            try:
                formats.read("gltf", json.dumps(bad).encode(), "t.gltf")
                outcomes["read"] += 1
            except InputError:
                outcomes["InputError"] += 1
    assert outcomes["read"] > 100 and outcomes["InputError"] > 100, outcomes


@pytest.mark.parametrize("embed", [False, True])
def test_gltf_materials_come_from_the_mtl(tmp_path, embed):
    """Kd -> baseColorFactor (alpha from d), map_Kd -> baseColorTexture; the texture named by a
    Blender C:\\ path is found by its name beside the MTL, as info and package find it."""
    out = tmp_path / "textured.glb"
    args = ["convert", DATA / "mtl" / "textured.obj", "-o", out, "-q"] + (["--embed"] if embed else [])
    code, _, err = run_meshtool(*args)
    assert code == 0, err
    blob = out.read_bytes()
    doc = json.loads(blob[20:20 + struct.unpack("<I", blob[12:16])[0]])
    by_name = {m["name"]: m["pbrMetallicRoughness"] for m in doc["materials"]}
    assert by_name["wood"]["baseColorFactor"] == [0.6, 0.4, 0.2, 1.0]
    assert by_name["metal"]["baseColorFactor"] == [0.9, 0.9, 0.9, 1.0]
    assert by_name["blender"]["baseColorFactor"][3] == 0.75
    assert "baseColorTexture" in by_name["wood"] and "baseColorTexture" in by_name["blender"]
    if embed:
        assert all("bufferView" in image for image in doc["images"])
    else:
        uris = [image["uri"] for image in doc["images"]]
        assert all(not os.path.isabs(u) for u in uris) and any(u.endswith("oak%20wood.png") for u in uris)
    issues = validate(out)
    assert issues["numErrors"] == 0, issues["messages"]
