"""meshtool lint reads every format the other commands read (by extension or --from): findings
carry element indices always, line numbers only for OBJ (and MTL) statements."""

import json

import pytest
from conftest import DATA, run_meshtool

# two triangles, the second running edge 1 -> 2 the same way as the first, and an unused vertex
PLY = (b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
       b"element face 2\nproperty list uchar int vertex_indices\nend_header\n"
       b"0 0 0\n1 0 0\n0 1 0\n1 1 0\n5 5 5\n3 0 1 2\n3 1 2 3\n")
# a unit square as an STL triangle soup: six positions, two of them repeated
STL = (b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
       b"endfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\n"
       b"endfacet\nendsolid s\n")


def _findings(out):
    return [(f["code"], f["kind"], f["element"], f["line"], f["message"], f["data"])
            for f in json.loads(out)["files"][0]["findings"]]


def test_ply_findings_have_elements_and_no_lines(tmp_path):
    path = tmp_path / "a.ply"
    path.write_bytes(PLY)
    code, out, err = run_meshtool("lint", path, "--format", "json")
    assert (code, err) == (1, "")
    assert _findings(out) == [
        ("MT303", "face", 0, None, "open boundary of 4 edges (length 4)", {"edges": 4, "length": 4.0}),
        ("MT304", "face", 1, None, "runs edge [1, 2] the same way as face 0",
         {"positions": [1, 2], "other_face": 0}),
        ("MT401", "position", 4, None, "position 4 is not used", {"value": [5.0, 5.0, 5.0]}),
    ]
    code, out, _ = run_meshtool("lint", path)
    assert out.decode().splitlines() == [
        f"{path}:-: MT303 [warning] open boundary of 4 edges (length 4) (face 0)",
        f"{path}:-: MT304 [error] runs edge [1, 2] the same way as face 0 (face 1)",
        f"{path}:-: MT401 [warning] position 4 is not used",
        f"{path}: 1 error, 2 warnings, 0 info: FAIL"]


def test_ply_by_from_whatever_the_name(tmp_path):
    path = tmp_path / "mesh.dat"
    path.write_bytes(PLY)
    code, out, _ = run_meshtool("lint", path, "--from", "ply", "--format", "json", "--select", "MT304")
    assert code == 1 and [f[:3] for f in _findings(out)] == [("MT304", "face", 1)]
    code, _, err = run_meshtool("lint", path)  # by extension: OBJ, which it is not
    assert code == 3 and "does not look like an OBJ file" in err


def test_stl_soup_and_welded(tmp_path):
    path = tmp_path / "a.stl"
    path.write_bytes(STL)
    code, out, err = run_meshtool("lint", path, "--format", "json")
    assert (code, err) == (0, "")
    assert _findings(out) == [
        ("MT303", "face", 0, None, "open boundary of 3 edges (length 3.414)",
         {"edges": 3, "length": pytest.approx(2 + 2 ** 0.5)}),
        ("MT303", "face", 1, None, "open boundary of 3 edges (length 3.414)",
         {"edges": 3, "length": pytest.approx(2 + 2 ** 0.5)}),
        ("MT404", "position", 3, None, "position 3 repeats position 1", {"duplicate_of": 1}),
        ("MT404", "position", 5, None, "position 5 repeats position 2", {"duplicate_of": 2}),
    ]
    code, out, _ = run_meshtool("lint", path, "--weld", "--format", "json")
    assert code == 0 and _findings(out) == [
        ("MT303", "face", 0, None, "open boundary of 4 edges (length 4)", {"edges": 4, "length": 4.0})]


@pytest.mark.parametrize("fmt", ["glb", "off", "ply", "stl"])
def test_every_read_format_finds_the_pinch(tmp_path, fmt):
    path = tmp_path / f"pinch.{fmt}"
    run_meshtool("convert", DATA / "lint" / "mt302_pinch_vertex.obj", "-o", path, check=True)
    code, out, _ = run_meshtool("lint", path, "--format", "json", "--select", "MT302", "--weld")
    assert code == 1
    assert _findings(out) == [("MT302", "position", 0, None, "position 0 is a pinch point (2 faces)",
                               {"faces": 2})]
