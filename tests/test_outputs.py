"""One owner decides every path a command writes (meshtool.output_plan, meshtool.cli.outputs).

Each reproducer of issue 24 checks the exit code and that every file in the test's directory is
byte-identical afterwards (and that nothing new appeared). The class is made impossible, not
patched: every path parameter of every command is an input or a declared output, every command's
body runs behind the plan's check, and open_output refuses a path no plan declared.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import click
import pytest
from conftest import DATA
from helpers_outputs import run_in, tree_hashes

from meshtool.cli import COMMANDS, main
from meshtool.cli.outputs import InputArgument, InputOption, OutputOption, checked
from meshtool.output import write_bytes
from meshtool.output_plan import OutputConflict, OutputPlan, UndeclaredOutput, content_problem, guarded

CUBE = DATA / "cube.obj"
OVER_A = "a.obj is the input a.obj: it would be overwritten"


def _refused(tmp_path, *args, message: str, option: str = "'-o' / '--output'"):
    """Run meshtool in tmp_path: exit 2, `message` in the usage error of `option`, nothing changed."""
    before = tree_hashes(tmp_path)
    code, out, err = run_in(tmp_path, *args)
    assert (code, out) == (2, b""), err
    assert f"Error: Invalid value for {option}: {message}" in err, err
    assert tree_hashes(tmp_path) == before
    return err


@pytest.fixture
def cube(tmp_path):
    shutil.copy(CUBE, tmp_path / "a.obj")
    return tmp_path


# ------------------------------------------------------------------------------ the reproducers
def test_lint_report_over_its_input(cube):
    _refused(cube, "lint", "a.obj", "-o", "a.obj", message=OVER_A)


def test_render_picture_over_its_input(cube):
    _refused(cube, "render", "a.obj", "-o", "a.obj", message=OVER_A)


def test_summary_json_over_the_input(cube):
    _refused(cube, "info", "a.obj", "--summary-json", "a.obj", option="'--summary-json'",
             message="a.obj is the input a.obj: it would be overwritten")


def test_summary_json_over_the_mesh_output(cube):
    _refused(cube, "convert", "a.obj", "-o", "b.obj", "--summary-json", "b.obj", option="'--summary-json'",
             message="b.obj is also the output of -o (b.obj)")
    assert not (cube / "b.obj").exists()


def test_every_spelling_of_the_input_is_the_input(cube):
    (cube / "link.obj").symlink_to("a.obj")
    os.link(cube / "a.obj", cube / "hard.obj")
    (cube / "sub").mkdir()
    for spelled in ("./a.obj", "sub/../a.obj", str(cube / "a.obj"), "link.obj", "hard.obj"):
        _refused(cube, "convert", "a.obj", "-o", spelled,
                 message=f"{spelled} is the input a.obj: it would be overwritten")
    # and the other way round: the input through a link, the output by its own name
    _refused(cube, "normals", "link.obj", "-o", "a.obj", message="a.obj is the input link.obj: it would be "
             "overwritten")


def test_an_extension_that_is_not_the_content(cube):
    _refused(cube, "render", "a.obj", "-o", "x.jpg",
             message="x.jpg: a .jpg name for a PNG (or, for .gif, a GIF) picture: give a name ending in "
                     ".png or .gif")
    _refused(cube, "convert", "a.obj", "-o", "x.png", message="x.png: a .png name for a mesh")
    _refused(cube, "convert", "a.obj", "-o", "x.obj", "--to", "ply", message="x.obj: a .obj name for PLY")
    _refused(cube, "lint", "a.obj", "--format", "json", "-o", "r.xml", message="r.xml: a .xml name for JSON")
    _refused(cube, "info", "a.obj", "--summary-json", "s.csv", option="'--summary-json'",
             message="s.csv: a .csv name for JSON")
    # what fits, or says nothing (no extension, or one that means nothing in particular), is written
    for args, name in ((("render", "a.obj", "-o", "x.gif"), "x.gif"), (("convert", "a.obj", "-o", "x"), "x"),
                       (("convert", "a.obj", "-o", "x.ply", "--to", "ply-ascii"), "x.ply"),
                       (("lint", "a.obj", "--format", "sarif", "-o", "r.json"), "r.json"),
                       (("lint", "a.obj", "-o", "r.txt"), "r.txt")):
        code, _, err = run_in(cube, *args)
        assert code in (0, 1) and (cube / name).stat().st_size > 0, err


def test_two_outputs_of_one_command(cube):
    _refused(cube, "render", "a.obj", "-o", "out.png", "--compare", "ref.png", "--diff-image", "./out.png",
             option="'--diff-image'", message="./out.png is also the output of -o (out.png)")
    _refused(cube, "render", "a.obj", "-o", "ref.png", "--compare", "./ref.png",
             message="ref.png is the input ./ref.png: it would be overwritten")
    shutil.copy(CUBE, cube / "b.obj")
    _refused(cube, "diff", "a.obj", "b.obj", "--heatmap", "h.obj", "--summary-json", "h.obj",
             option="'--summary-json'", message="h.obj is also the output of --heatmap (h.obj)")


def _textured(root: Path) -> Path:
    """c2/objs/m.obj -> c2/mats/m.mtl (with a comment) -> c2/tex/t.png, and an MTL and texture
    with names whose extensions say nothing (c2/mats/x.materials, c2/tex/t.texture)."""
    for d in ("objs", "mats", "tex"):
        (root / "c2" / d).mkdir(parents=True)
    (root / "c2/objs/m.obj").write_text("mtllib ../mats/m.mtl\nmtllib ../mats/x.materials\nv 0 0 0\nv 1 0 0\n"
                                        "v 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3\n")
    (root / "c2/mats/m.mtl").write_text("# the source MTL: its comment must survive\nnewmtl red\n"
                                        "Kd 1 0 0\nmap_Kd ../tex/t.png\n")
    (root / "c2/mats/x.materials").write_text("newmtl blue\nKd 0 0 1\nmap_Kd ../tex/t.texture\n")
    shutil.copy(DATA / "mtl" / "checker.png", root / "c2/tex/t.png")
    shutil.copy(DATA / "mtl" / "checker.png", root / "c2/tex/t.texture")
    return root / "c2/objs/m.obj"


def test_package_into_the_mtl_directory(tmp_path):
    _textured(tmp_path)
    # the MTL lies outside the OBJ's directory tree: refused as a reference first (exit 3) ...
    before = tree_hashes(tmp_path)
    code, _, err = run_in(tmp_path, "package", "c2/objs/m.obj", "-o", "c2/mats")
    assert code == 3 and "'../mats/m.mtl' refers to" in err and "--allow-outside" in err
    assert tree_hashes(tmp_path) == before
    # ... and where the user allows it, the output rule refuses writing over it (exit 2)
    _refused(tmp_path, "package", "c2/objs/m.obj", "-o", "c2/mats", "--allow-outside", "c2",
             message="c2/mats/m.mtl is the MTL file of c2/objs/m.obj (mtllib ../mats/m.mtl): it would be "
                     "overwritten")
    assert (tmp_path / "c2/mats/m.mtl").read_text().startswith("# the source MTL")


def test_package_elsewhere_still_works(tmp_path):
    _textured(tmp_path)
    before = tree_hashes(tmp_path / "c2")
    code, _, err = run_in(tmp_path, "package", "c2/objs/m.obj", "-o", "pkg", "--allow-outside", "c2")
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "pkg").rglob("*") if p.is_file()) == \
        ["m.mtl", "m.obj", "t.png", "t.texture", "x.materials"]
    assert tree_hashes(tmp_path / "c2") == before


def test_an_output_may_not_be_a_file_the_input_refers_to(tmp_path):
    _textured(tmp_path)
    # (the MTL and texture lie outside the OBJ's tree: allowed here, to reach the output rule)
    _refused(tmp_path, "convert", "c2/objs/m.obj", "-o", "c2/mats/x.materials", "--allow-outside", "c2",
             message="c2/mats/x.materials is the MTL file of c2/objs/m.obj (mtllib ../mats/x.materials): it "
                     "would be overwritten")
    _refused(tmp_path, "normals", "c2/objs/m.obj", "-o", "c2/tex/t.texture", "--allow-outside", "c2",
             message="c2/tex/t.texture is a texture of c2/objs/m.obj (map_Kd ../tex/t.texture in ../mats/"
                     "x.materials): it would be overwritten")


def test_standard_output_is_named_stdout(cube):
    code, out, err = run_in(cube, "render", "a.obj", "-o", "-", "--size", "8,8")
    assert code == 0 and out[:8] == b"\x89PNG\r\n\x1a\n"
    assert err == "render: <stdout>: 8x8, 1 frame(s)\n"
    code, out, err = run_in(cube, "convert", "a.obj", "--to", "stl", "--fail-on-loss")
    assert (code, out) == (1, b"")
    assert "(--fail-on-loss: nothing written to <stdout>)" in err


# ------------------------------------------------------------------ the class made impossible
OUTPUT_NAMES = {"output", "out_dir", "summary_json", "plot", "heatmap", "histogram", "diff_image", "report",
                "junit", "out"}
PATHLIKE_METAVAR = re.compile(r"FILE|DIR|TEMPLATE|INPUT|\.(png|obj|csv|json|jsonl|xml)\b")


def _commands():
    return [(name, main.get_command(None, name)) for name in COMMANDS]


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_path_parameter_has_a_role(name):
    """Every parameter that names a file (a click.Path, or a path-like metavar) is an input
    parameter or an OutputOption; every output-named one an OutputOption."""
    command = main.get_command(None, name)
    roles = []
    for param in command.params:
        pathlike = isinstance(param.type, click.Path) or PATHLIKE_METAVAR.search(param.metavar or "") \
            or param.name in OUTPUT_NAMES or param.name in ("input", "inputs")
        if not pathlike:
            continue
        if param.name in OUTPUT_NAMES:
            assert isinstance(param, OutputOption), f"{name} {param.opts}: an output not declared"
        assert isinstance(param, (OutputOption, InputArgument, InputOption)), f"{name} {param.name}: no role"
        roles.append(param.role)
    assert "output" in roles   # every command has --summary-json at least


def test_every_command_body_runs_behind_the_check():
    wrapper = checked(lambda: None).__code__
    for name, command in _commands():
        assert command.callback.__code__ is wrapper, f"{name}: its body is not wrapped by outputs.checked"


def test_open_output_refuses_a_path_no_plan_declared(tmp_path):
    (tmp_path / "sub").mkdir()
    plan = OutputPlan()
    plan.add_output("-o", tmp_path / "declared.txt")
    plan.check()
    with guarded(plan):
        write_bytes(b"ok", tmp_path / "declared.txt")
        write_bytes(b"ok", tmp_path / "sub" / ".." / "declared.txt")   # the same file, spelled otherwise
        with pytest.raises(UndeclaredOutput, match="undeclared.txt: written without being declared"):
            write_bytes(b"no", tmp_path / "undeclared.txt")
    write_bytes(b"fine", tmp_path / "undeclared.txt")   # outside a command (the Python API): no plan
    assert sorted(p.name for p in tmp_path.iterdir()) == ["declared.txt", "sub", "undeclared.txt"]
    assert (tmp_path / "undeclared.txt").read_bytes() == b"fine"


def test_plan_messages(tmp_path):
    src = tmp_path / "in.obj"
    src.write_text("v 0 0 0\n")
    plan = OutputPlan()
    plan.add_input(src)
    plan.add_reference(tmp_path / "in.mtl", "the MTL file of in.obj (mtllib in.mtl)")
    plan.add_output("-o", tmp_path / "new.obj", "mesh")
    plan.check()
    plan.add_output("--plot", tmp_path / "in.mtl", "png", strict=True)
    with pytest.raises(OutputConflict) as info:
        plan.check()
    assert (info.value.option, info.value.message) == (
        "--plot", f"{tmp_path / 'in.mtl'} is the MTL file of in.obj (mtllib in.mtl): it would be overwritten")
    assert info.value.exit_code == 2
    assert content_problem("x.jpeg", "png", strict=True) == \
        "x.jpeg: must end in .png (the file written is PNG)"
    assert content_problem("x", "png", strict=True) == "x: must end in .png (the file written is PNG)"
    assert content_problem("x", "png") is None and content_problem("-", "png", strict=True) is None
    assert content_problem("x.OBJ", "mesh") is None and content_problem("x.unknown", "mesh") is None


def test_a_fifo_is_no_conflict(tmp_path):
    """A device, FIFO or socket is written in place, never replaced: two outputs to one FIFO (or
    /dev/null) harm no file, so they are not refused as one file."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    shutil.copy(CUBE, tmp_path / "a.obj")
    import threading

    got = [b""]

    def read_both():   # the command opens the FIFO twice: the mesh, then the summary
        for _ in range(2):
            got[0] += fifo.read_bytes()
            if got[0].endswith(b"}\n"):
                return

    reader = threading.Thread(target=read_both, daemon=True)
    reader.start()
    code, _, err = run_in(tmp_path, "convert", "a.obj", "-o", "pipe", "--summary-json", "pipe")
    reader.join(10)
    assert code == 0, err
    assert got[0].startswith(b"mtllib cube.mtl\nv -1 -1 -1\n") and got[0].endswith(b"\"positions\": 8\n}\n")

