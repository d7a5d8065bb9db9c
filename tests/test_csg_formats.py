"""csg on meshes read from glTF: their positions are split along UV seams (one vertex per
(position, texcoord, normal)), and csg merges exactly equal positions when that is what keeps a
closed input from being closed; an open one is still refused, its holes counted."""

from __future__ import annotations

import re

import pytest
from conftest import DATA, run_meshtool


def _volume(stderr: str) -> float:
    return float(re.search(r"volume ([0-9.]+)", stderr).group(1))


def test_csg_of_glb_inputs_equals_csg_of_their_objs(tmp_path):
    run_meshtool("transform", DATA / "sphere.obj", "--translate", "0.5,0,0", "-o", tmp_path / "b.obj",
                 check=True)
    for name, src in (("a", DATA / "sphere.obj"), ("b", tmp_path / "b.obj")):
        run_meshtool("convert", src, "-o", tmp_path / f"{name}.glb", "-q", check=True)
    code, _, from_objs = run_meshtool("csg", "union", DATA / "sphere.obj", tmp_path / "b.obj",
                                      "-o", tmp_path / "u1.obj")
    assert code == 0, from_objs
    code, _, from_glbs = run_meshtool("csg", "union", tmp_path / "a.glb", tmp_path / "b.glb",
                                      "-o", tmp_path / "u2.glb")
    assert code == 0, from_glbs
    assert "warning" not in from_glbs
    # the same surface: float32 positions in the GLBs move the volume in the 7th digit only
    assert _volume(from_glbs) == pytest.approx(_volume(from_objs), rel=1e-6)
    assert "1568 triangles, 786 positions" in from_glbs and "1568 triangles, 786 positions" in from_objs


def test_open_glb_input_is_refused_with_its_own_count(tmp_path):
    run_meshtool("convert", DATA / "mixed.obj", "-o", tmp_path / "mixed.glb", "-q", check=True)
    run_meshtool("convert", DATA / "sphere.obj", "-o", tmp_path / "s.glb", "-q", check=True)
    code, _, stderr = run_meshtool("csg", "union", tmp_path / "mixed.glb", tmp_path / "s.glb",
                                   "-o", tmp_path / "x.obj")
    assert code == 3
    # the holes of the surface (16, as in data/mixed.obj), not its seams as well (26 with them)
    assert stderr == (f"meshtool: error: {tmp_path / 'mixed.glb'}: 16 boundary edges; a closed surface "
                      "is required\n")
    assert not (tmp_path / "x.obj").exists()
