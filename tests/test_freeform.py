"""OBJ free-form geometry (issue 27): read into mesh.freeform by both readers alike, written back
in order and losslessly, located errors, and the loss list of formats that cannot hold it."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from meshtool.errors import InputError
from meshtool.obj.reader import parse_obj
from meshtool.obj.reference import parse_obj_reference
from meshtool.obj.writer import format_obj

DATA = Path(__file__).resolve().parent.parent / "data" / "freeform"
ALL = (DATA / "all_statements.obj").read_bytes()
KEYWORDS = {"vp", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole",
            "scrv", "sp", "end", "con", "ctech", "stech", "bsp", "bzp", "cdc", "cdp", "res"}


def read(data: bytes, source="t.obj"):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        native = parse_obj(data, source)
        reference = parse_obj_reference(data, source)
    assert native.differences(reference) == []
    native.validate()
    return native


def keywords(text: bytes) -> set[str]:
    return {line.split()[0].decode() for line in text.splitlines() if line.split()}


def test_every_statement_round_trips():
    assert KEYWORDS <= keywords(ALL)
    mesh = read(ALL)
    text = format_obj(mesh)
    assert KEYWORDS <= keywords(text)
    again = read(text)
    assert mesh.differences(again) == []
    assert format_obj(again) == text                       # the canonical text is a fixed point
    ff = mesh.freeform
    assert [e.kind for e in ff.elements] == [
        "curv2", "curv2", "curv", "surf", "surf", "curv", "curv", "curv", "surf", "bzp", "bsp",
        "cdp", "cdc"]
    curv = ff.elements[2]
    assert curv.attributes.rational and curv.attributes.cstype == "bspline"
    assert curv.attributes.ctech == ("curv", 0.01, 5.0)
    assert curv.control.tolist() == [0, 1, 2, 16] and curv.special.tolist() == [4]
    assert mesh.position_w[16] == 2.0
    surf = ff.elements[3]
    assert surf.control_texcoord.tolist()[:5] == [0, 1, 2, 0, -1]
    assert [(lp.kind, lp.curves) for lp in surf.loops] == [("trim", ((0.0, 4.0, 0),)),
                                                          ("scrv", ((0.0, 1.0, 1),))]
    assert surf.attributes.stech == ("cparma", 2.0, 3.0)
    assert ff.elements[8].attributes.bmat_v == (1.0, -1.0, 0.0, 1.0)
    assert ff.elements[9].attributes.res == (5, 6)
    assert ff.connections[0].surf_2 == 1 and ff.connections[0].after == 5
    # names: the surfaces are in group 'curves' with material 'blue', smoothing 2
    assert mesh.group_names[surf.group] == "curves" and mesh.material_names[surf.material] == "blue"
    assert surf.smoothing == 2
    assert ff.parameter_width.tolist() == [2, 2, 2, 2, 1, 3]
    # the polygons are the same as without the free-form statements
    assert mesh.n_faces == 2 and mesh.face_group.tolist() == [0, 0]


def test_order_among_polygons_and_state_restored():
    data = (b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng a\nf 1 2 3\ng b\ncstype bezier\ndeg 1\n"
            b"curv 0 1 1 2\nparm u 0 1\nend\ng a\nf 1 2 3\nl 1 2\n")
    mesh = read(data)
    (e,) = mesh.freeform.elements
    assert e.at == 1 and mesh.group_names[e.group] == "b"
    text = format_obj(mesh)
    body = text[text.index(b"f 1 2 3"):]
    # the curve stands between the faces, in its group, and the second face is back in 'a'
    assert body.index(b"curv") < body.rindex(b"f 1 2 3")
    again = read(text)
    assert again.differences(mesh) == [] and again.face_group.tolist() == [0, 0]


def test_relative_indices_and_forward_references():
    data = (b"vp 0 0\nvp 1 1\ncstype bezier\ndeg 1\ncurv2 -2 -1\nparm u 0 1\nend\n"
            b"v 0 0 0\nv 1 0 0\ncurv 0 1 -2 -1\nparm u 0 1\nend\ncurv 0 1 3 1\nparm u 0 1\nend\n"
            b"v 2 0 0\n")
    mesh = read(data)
    assert [e.control.tolist() for e in mesh.freeform.elements] == [[0, 1], [0, 1], [2, 0]]


def test_no_freeform_leaves_the_mesh_alone():
    mesh = read(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert mesh.freeform is None
    assert b"vp" not in format_obj(mesh)


def test_copy_and_equality():
    mesh = read(ALL)
    other = mesh.copy()
    assert other.differences(mesh) == [] and other.freeform is not mesh.freeform
    other.freeform.elements[0].control = other.freeform.elements[0].control + 0
    assert other.equals(mesh)
    other.freeform.elements.pop()
    assert other.differences(mesh) == ["freeform"]


HEAD = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\n"


@pytest.mark.parametrize("body, line, message", [
    (b"cstype bspline\ndeg 2\ncurv 0 1 1 2 3 4\nparm u 0 0 0 1 1\nend\n", 8,
     "knot vector of the wrong length: parm u has 5 knots"),
    (b"cstype bspline\ndeg 2\ncurv 0 1 1 2 3 4\nparm u 0 0 0 0.7 0.5 1 1\nend\n", 8,
     "parm u: knots decrease (0.7 then 0.5)"),
    (b"cstype bezier\ndeg 3\ncurv 0 1 1 2\nparm u 0 1\nend\n", 8,
     "degree 3 is above what 2 control points allow"),
    (b"cstype bezier\ndeg 1 1\nsurf 0 1 0 1 1 2 4 3\nparm u 0 1\nparm v 0 1\ntrim 0 1 3\nend\n", 11,
     "trim: curv2 3 does not exist (0 defined before it)"),
    (b"cstype bezier\ndeg 1\ncurv 0 1 1 2\nparm u 0 1\n", 8, "'curv' has no 'end'"),
    (b"cstype bezier\ndeg 1\ncurv 0 1 1 2\nparm u 0 1\ncurv 0 1 1 2\n", 10,
     "'curv' (line 8) has no 'end' before this 'curv'"),
    (b"cstype bezier\ndeg 1 1\nsurf 0 1 0 1 1 2 3 4 5\nparm u 0 1\nparm v 0 1\nend\n", 8,
     "the surf has 5"),
    (b"cstype bezier\ndeg 1\ncurv 0 1 1 2\nparm u 0 1 1\nend\n", 8, "parameter values must increase"),
    (b"parm u 0 1\n", 6, "'parm' outside a curv/curv2/surf body"),
    (b"cstype nurbs\n", 6, "'cstype' needs [rat] and one of"),
    (b"deg 1\ncurv 0 1 1 2\nparm u 0 1\nend\n", 7, "'curv' without a 'cstype' before it"),
    (b"cstype bezier\ndeg 1\ncurv 0 1 1 9\nparm u 0 1\nend\n", 8,
     "curv: position index 9 out of range (file has 5)"),
    (b"cstype bmatrix\ndeg 1\nstep 1\nbmat u 1 0 0\ncurv 0 1 1 2\nparm u 0 1\nend\n", 10,
     "bmatrix 'curv' needs 'bmat u' with 4 values"),
    (b"cstype bezier\ndeg 1\ncurv 0 5 1 2\nparm u 0 1\nend\n", 8,
     "'curv' parameter range 0.0..5.0 is not inside 0.0..1.0"),
    (b"con 1 0 1 1 1 0 1 1\n", 6, "con: surface 1 does not exist"),
])
def test_located_errors(body, line, message):
    for parse in (parse_obj, parse_obj_reference):
        with pytest.raises(InputError) as info:
            parse(HEAD + body, "bad.obj")
        assert info.value.line == line and message in info.value.message, info.value.message


def test_error_exit_code(tmp_path):
    path = tmp_path / "bad.obj"
    path.write_bytes(HEAD + b"cstype bspline\ndeg 2\ncurv 0 1 1 2 3 4\nparm u 0 0 0 1 1\nend\n")
    run = subprocess.run([sys.executable, "-m", "meshtool", "info", str(path)],
                         capture_output=True, text=True)
    assert run.returncode == 3
    assert f"{path}:8: knot vector of the wrong length" in run.stderr
    assert "Traceback" not in run.stderr


def test_other_formats_list_the_loss(tmp_path):
    import meshtool

    mesh = read(ALL)
    with pytest.warns(Warning, match=r"7 free-form curves, 6 free-form surfaces, 6 parameter "
                                     r"vertices"):
        meshtool.write(mesh, tmp_path / "x.stl")
    meshtool.write(mesh, tmp_path / "x.obj")
    assert meshtool.read(tmp_path / "x.obj").differences(mesh) == []


def test_used_positions_keep_control_points():
    mesh = read(ALL)
    used = mesh.used_positions()
    assert used[mesh.freeform.control_positions()].all() and used[16]


def test_large_free_form_text_streams_in_order():
    faces = b"f 1 2 3\n" * 70000
    data = HEAD + faces + b"cstype bezier\ndeg 1\n" + b"curv 0 1 1 2\nparm u 0 1\nend\n" * 3000 + faces
    mesh = parse_obj(data)
    chunks: list[bytes] = []
    format_obj(mesh, write=chunks.append, threads=2)
    text = b"".join(chunks)
    assert text == format_obj(mesh, threads=1)
    assert parse_obj(text).differences(mesh) == []
    assert np.all(np.array([e.at for e in mesh.freeform.elements]) == 70000)


def test_convert_remaps_the_control_points():
    from meshtool.ops.index import convert
    from meshtool.ops.tessellate import tessellate

    mesh = read((DATA / "teapot.obj").read_bytes())
    mesh = mesh.replace(positions=np.concatenate([mesh.positions, [[9.0, 9.0, 9.0]]]))
    before = tessellate(mesh, steps=3)[0]
    for options, count in (({"index": "multi"}, 295), ({"compact": True}, 302)):
        result = convert(mesh, **options)
        result.validate()
        assert len(result.positions) == count
        after = tessellate(result, steps=3)[0]
        assert np.array_equal(before.positions[before.corner_position],
                              after.positions[after.corner_position])
    # a surface's texture vertices count as used
    patch = read((DATA / "bezier_patch.obj").read_bytes())
    assert len(convert(patch, compact=True).texcoords) == 16


@pytest.mark.parametrize("index", ["single", "soup"])
@pytest.mark.parametrize("name", ["teapot.obj", "all_statements.obj", "bezier_patch.obj"])
def test_single_and_soup_keep_the_free_form(index, name):
    """A control point is a vertex like a corner: the single layout gives it one index for its
    position, texcoord and normal, the soup its own rows; the shapes stay the same."""
    from meshtool.ops.index import convert
    from meshtool.ops.tessellate import tessellate

    mesh = read((DATA / name).read_bytes())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = convert(mesh, index=index)
    result.validate()
    assert result.freeform is not None
    refs, before = mesh.freeform.control_references(), result.freeform.control_references()
    for table, old, new in zip(("positions", "texcoords", "normals"), refs, before, strict=True):
        has = old >= 0
        assert np.array_equal(new >= 0, has)
        assert np.array_equal(getattr(result, table)[new[has]], getattr(mesh, table)[old[has]])
    if index == "single":
        assert len(result.texcoords) in (0, len(result.positions))
        assert len(result.normals) in (0, len(result.positions))
        for e in result.freeform.of_kind("surf"):
            for other in (e.control_texcoord, e.control_normal):
                assert ((other == e.control) | (other < 0)).all()
    else:   # every reference its own row
        assert len(np.unique(before[0])) == len(before[0])
    a, b = tessellate(mesh, steps=3)[0], tessellate(result, steps=3)[0]
    n = mesh.n_corners
    assert np.array_equal(a.positions[a.corner_position[n:]], b.positions[b.corner_position[n:]])
    assert np.array_equal(a.texcoords[a.corner_texcoord[n:]], b.texcoords[b.corner_texcoord[n:]])
    assert parse_obj(format_obj(result)).differences(result) == []


@pytest.mark.parametrize("name", sorted(p.name for p in DATA.glob("*.obj")))
def test_the_reference_writer_writes_free_form(name):
    """obj.reference_writer (the oracle, its own code) writes every free-form statement so that
    both readers read the same Mesh back."""
    from meshtool.obj.reference import format_obj_reference

    mesh = read((DATA / name).read_bytes())
    text = format_obj_reference(mesh)
    if name == "all_statements.obj":
        assert KEYWORDS <= keywords(text)
    assert read(text).differences(mesh) == []
    assert format_obj_reference(read(text)) == text


def test_a_connection_before_every_element_stays_there():
    from meshtool.obj.reference import format_obj_reference

    data = (b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvp 0 0\nvp 1 0\ncon 1 0 1 1 1 0 1 1\n"
            b"cstype bezier\ndeg 1\ncurv2 1 2\nparm u 0 1\nend\ndeg 1 1\n"
            b"surf 0 1 0 1 1 2 4 3\nparm u 0 1\nparm v 0 1\nend\n")
    mesh = read(data)
    assert mesh.freeform.connections[0].after == 0
    for write in (format_obj, format_obj_reference):
        assert read(write(mesh)).differences(mesh) == []


def test_info_counts_by_type_and_degree():
    from meshtool.ops.info import info

    report = info(read(ALL))["freeform"]
    assert report["curves"] == 5 and report["trimming_curves"] == 2 and report["surfaces"] == 6
    assert report["by_type"]["curv rat bspline 2"] == 1 and report["by_type"]["surf bezier 3x3"] == 2
    assert "freeform" not in info(read(b"v 0 0 0\n"))


def _with_vn_controls() -> bytes:
    """all_statements.obj with a surface whose control points are v/vt/vn, and a quad and a face
    that collapses before the free-form elements."""
    return (ALL.replace(b"vn 0 0 1\n", b"vn 0 0 1\nvn 0 1 0\n")
            .replace(b"surf 0 1 0 1 1/1 2/2 3/3 4/1 5 6", b"surf 0 1 0 1 1/1/2 2/2/2 3/3/1 4/1 5//2 6")
            .replace(b"l 1 2 3\n", b"l 1 2 3\nf 1 2 3 7\nf 1 1 1 2\n"))


@pytest.mark.parametrize("command", [["convert"], ["convert", "--index", "multi"],
                                     ["transform"], ["transform", "--scale", "1"], ["normals"],
                                     ["triangulate"]])
def test_commands_keep_every_statement(tmp_path, command):
    """Every free-form statement goes through the commands that do not change it, in place among
    the polygons (a quad cut in two, a collapsed face dropped before them), and its v/vt/vn
    control points still name the same values (normals makes a new normal table)."""
    src = tmp_path / "a.obj"
    src.write_bytes(_with_vn_controls())
    mesh = read(src.read_bytes())
    run = subprocess.run([sys.executable, "-m", "meshtool", *command, str(src), "-o",
                          str(tmp_path / "b.obj")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out = read((tmp_path / "b.obj").read_bytes())
    assert KEYWORDS <= keywords((tmp_path / "b.obj").read_bytes())
    a, b = mesh.freeform, out.freeform
    assert np.array_equal(a.parameters, b.parameters) and a.connections == b.connections
    for x, y in zip(a.elements, b.elements, strict=True):
        assert (x.kind, x.attributes, x.range, x.loops) == (y.kind, y.attributes, y.range, y.loops)
        for table, index in (("positions", "control"), ("texcoords", "control_texcoord"),
                             ("normals", "control_normal")):
            i, j = getattr(x, index), getattr(y, index)
            if i is not None:
                assert np.array_equal(i >= 0, j >= 0)
                assert np.array_equal(getattr(mesh, table)[i[i >= 0]], getattr(out, table)[j[j >= 0]])
        # after the same polygons: 3 faces; the quad in 2 and the collapsed face in 2 (zero
        # area) triangles; the collapsed face dropped by merging
        assert x.at == 3 and y.at == {"triangulate": 5, "multi": 2}.get(command[-1], 3)
    if command[0] != "normals":
        assert np.array_equal(out.normals[out.freeform.of_kind("surf")[0].control_normal[:3]],
                              [[0, 1, 0], [0, 1, 0], [0, 0, 1]])


def test_the_samples_are_what_the_script_writes(tmp_path):
    """data/freeform/*.obj is exactly what make_freeform.py writes (edit the script, then run it)."""
    import importlib.util

    here = Path(__file__).resolve().parent.parent / "data" / "freeform"
    spec = importlib.util.spec_from_file_location("make_freeform", here / "make_freeform.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path)
    written = {p.name: p.read_bytes() for p in tmp_path.glob("*.obj")}
    assert written == {p.name: p.read_bytes() for p in here.glob("*.obj")}
