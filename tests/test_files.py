"""The files layer (meshtool.read / meshtool.write) and the format registry: every format round
trips in plain Python with no CLI imported, keeping what its registry entry says it keeps and
listing the rest; the CLI's --from/--to choices, `info`'s format field and the docs' format table
come from the registry."""

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from conftest import ROOT, run_meshtool

import meshtool
from meshtool import formats
from meshtool.errors import InputError, LossError, MeshtoolWarning
from meshtool.formats import registry

# a cube of 6 quads in two groups and two materials, a texcoord and a normal at every corner
# (texcoords split at the seams, normals per face: the corner layout is not single-indexed)
CUBE = b"""o box
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.25
vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 1 0 0\nvn 0 1 0\nvn -1 0 0
g bottom_top
usemtl red
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/5/2
g sides
usemtl blue
f 1/1/3 2/2/3 6/3/3 5/4/3
f 2/1/4 3/2/4 7/3/4 6/4/4
f 3/1/5 4/2/5 8/3/5 7/4/5
f 4/1/6 1/2/6 5/3/6 8/4/6
"""

# every format, and what a round trip through it must give back beyond positions and faces
KEPT = {
    "obj": {"texcoords", "normals", "objects", "groups", "materials", "polygons"},
    "glb": {"texcoords", "normals", "objects", "groups", "materials"},
    "gltf": {"texcoords", "normals", "objects", "groups", "materials"},
    "ply": {"texcoords", "normals", "polygons"},
    "ply-ascii": {"texcoords", "normals", "polygons"},
    "ply-double": {"texcoords", "normals", "polygons"},
    "stl": set(),
    "stl-ascii": set(),
    "off": {"polygons"},
}
EXTENSION = {"obj": "obj", "glb": "glb", "gltf": "gltf", "ply": "ply", "ply-ascii": "ply",
             "ply-double": "ply", "stl": "stl", "stl-ascii": "stl", "off": "off"}


def _cube():
    return meshtool.parse_obj(CUBE, "cube.obj")


def _corners(mesh, texcoords: bool, normals: bool) -> np.ndarray:
    """One row per triangle corner (position, texcoord u v, normal), float32, rows of each
    triangle rotated to start at its smallest row and the triangles sorted: a table that does not
    depend on the order of faces, of corners within a face, or on how polygons were triangulated
    as long as the same triangles come out."""
    tri = mesh if mesh.is_triangle_mesh() else meshtool.triangulate(mesh)
    cols = [tri.positions[tri.corner_position]]
    if texcoords:
        cols.append(tri.texcoords[tri.corner_texcoord, :2])
    if normals:
        cols.append(tri.normals[tri.corner_normal])
    rows = np.concatenate(cols, axis=1).astype(np.float32).reshape(-1, 3, sum(c.shape[1] for c in cols))
    out = []
    for t in rows:
        k = min(range(3), key=lambda i: tuple(t[i]))
        out.append(np.roll(t, -k, axis=0).ravel())
    out = np.array(out)
    return out[np.lexsort(out.T[::-1])]


def _face_names(mesh, kind: str) -> list:
    """Per triangle (after triangulation), the name of its group or material, sorted with the corners."""
    tri = mesh if mesh.is_triangle_mesh() else meshtool.triangulate(mesh)
    names = getattr(tri, f"{kind}_names")
    index = getattr(tri, f"face_{kind}")
    return sorted(names[i] for i in index)


@pytest.mark.parametrize("name", list(KEPT))
def test_every_format_round_trips_what_it_keeps_and_lists_the_rest(tmp_path, name):
    mesh = _cube()
    path = tmp_path / f"cube.{EXTENSION[name]}"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        written = meshtool.write(mesh, path, name if "-" in name else None)
    assert written.format.name == name
    back = meshtool.read(path)
    keeps = KEPT[name]
    lost = written.lost
    # what the registry says is kept, and nothing else, is in the loss list (and in one warning)
    assert ("1 object" in lost) == ("objects" not in keeps)
    assert ("2 groups" in lost) == ("groups" not in keeps)
    assert ("2 materials" in lost) == ("materials" not in keeps)
    assert ("5 texcoords" in lost) == ("texcoords" not in keeps)
    assert ("6 normals" in lost) == ("normals" not in keeps)
    assert ("6 polygons triangulated" in lost) == ("polygons" not in keeps)
    messages = [str(w.message) for w in caught if issubclass(w.category, MeshtoolWarning)
                and "dropped" in str(w.message)]
    assert messages == ([f"{formats.get(name).label}: dropped {', '.join(lost)}"] if lost else [])
    # the numbers: every triangle corner's position, texcoord and normal (float32 where the format is)
    t, n = "texcoords" in keeps, "normals" in keeps
    np.testing.assert_array_equal(_corners(back, t, n), _corners(mesh, t, n))
    assert back.n_faces == (6 if "polygons" in keeps else 12)
    for kind, aspect in (("object", "objects"), ("group", "groups"), ("material", "materials")):
        if aspect in keeps:
            assert _face_names(back, kind) == _face_names(mesh, kind)
        else:
            assert not any(getattr(back, f"{kind}_names"))


def test_read_and_write_take_bytes_file_objects_and_a_format(tmp_path):
    import io

    mesh = _cube()
    buffer = io.BytesIO()
    meshtool.write(mesh, buffer, "ply-ascii")
    data = buffer.getvalue()
    assert data.startswith(b"ply\nformat ascii 1.0\n")
    assert meshtool.read(data).n_faces == 6                    # bytes: the magic bytes say PLY
    assert meshtool.read(io.BytesIO(data)).n_faces == 6
    assert meshtool.load(data).format.name == "ply"
    (tmp_path / "scan.dat").write_bytes(data)                   # an unknown extension: OBJ, unless named
    with pytest.raises(InputError):
        meshtool.read(tmp_path / "scan.dat")
    assert meshtool.read(tmp_path / "scan.dat", "ply").n_faces == 6
    with pytest.raises(ValueError, match="read it as ply"):
        meshtool.read(data, "ply-ascii")
    with pytest.raises(KeyError, match="unknown format 'fbx'"):
        meshtool.read(data, "fbx")


def test_fail_on_loss_raises_before_anything_is_written(tmp_path):
    with pytest.raises(LossError) as info:
        meshtool.write(_cube(), tmp_path / "c.stl", fail_on_loss=True)
    assert info.value.exit_code == 1
    assert str(info.value).startswith("STL: dropped 5 texcoords, 6 normals, 1 object, 2 groups, "
                                      "2 materials, 6 polygons")
    assert not list(tmp_path.iterdir())


def test_weld_lines_and_progress(tmp_path):
    stl = tmp_path / "c.stl"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshtoolWarning)
        meshtool.write(_cube(), stl)
    assert len(meshtool.read(stl).positions) == 36                # a triangle soup
    assert len(meshtool.read(stl, weld=True).positions) == 8
    steps = []

    class Step:
        def __init__(self, label):
            steps.append(label)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            steps.append("done")

    obj = tmp_path / "c.obj"
    meshtool.write(_cube(), obj, progress=Step)
    mesh = meshtool.read(obj, lines=True, progress=Step)
    assert steps == [f"writing {obj}", "done", f"reading {obj}", "done"]
    assert mesh.source_lines.faces.tolist() == [23, 24, 27, 28, 29, 30]


def test_a_missing_file_or_a_directory_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        meshtool.read(tmp_path / "nope.obj")
    with pytest.raises(InputError, match="is a directory"):
        meshtool.read(tmp_path)


SCRIPT = """
import json, sys, tempfile, os, warnings
import meshtool
warnings.simplefilter("ignore")
mesh = meshtool.parse_obj(open(sys.argv[1], "rb").read())
out = {}
with tempfile.TemporaryDirectory() as d:
    for name, ext in json.loads(sys.argv[2]).items():
        path = os.path.join(d, "m." + ext)
        meshtool.write(mesh, path, name)
        out[name] = meshtool.read(path).n_faces
print(json.dumps({"faces": out, "cli": sorted(m for m in sys.modules
                                              if m.startswith("meshtool.cli") or m == "click")}))
"""


def test_the_python_api_reads_and_writes_every_format_without_the_cli(tmp_path):
    source = tmp_path / "cube.obj"
    source.write_bytes(CUBE)
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(source), json.dumps(EXTENSION)], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    report = json.loads(proc.stdout)
    assert report["cli"] == []
    assert report["faces"] == {name: 6 if "polygons" in KEPT[name] else 12 for name in KEPT}


# ---------------------------------------------------------------------------------------- registry
def test_the_cli_choices_are_the_registry():
    import click

    from meshtool.cli import main

    reads = registry.read_names()
    writes = registry.write_names()
    assert meshtool.formats.formats() is registry.formats()   # the registry, as the package's attribute
    assert reads == ("obj", "glb", "gltf", "ply", "stl", "off")
    assert set(reads) <= set(writes) and "ply-double" in writes
    seen = 0
    ctx = click.Context(main)
    for name in main.list_commands(ctx):
        for param in main.get_command(ctx, name).params:
            if param.name in ("from_format", "to_format"):
                assert tuple(param.type.choices) == (reads if param.name == "from_format" else writes), name
                seen += 1
    assert seen >= 14
    code, out, _ = run_meshtool("convert", "--help")
    assert code == 0
    text = " ".join(out.decode().split())
    assert "[" + "|".join(writes) + "]" in text
    for entry in registry.formats().values():
        assert " ".join(entry.description.split()) in text


def test_registering_a_name_or_an_extension_twice_is_refused():
    obj = registry.get("obj")
    registry.register_format(obj)     # the same entry again: nothing changes
    fields = obj._asdict()

    def changed(**kw):
        return registry.Format(**{**fields, **kw})

    with pytest.raises(ValueError, match="registered twice"):
        registry.register_format(changed(description="another"))
    with pytest.raises(ValueError, match="both claim"):
        registry.register_format(changed(name="obj2"))
    with pytest.raises(ValueError, match="unknown aspects"):
        registry.register_format(changed(name="x", extensions=(), keeps=frozenset({"bones"})))
    with pytest.raises(ValueError, match="layout 'strips'"):
        registry.register_format(changed(name="y", extensions=(), layout="strips"))
    assert "obj2" not in registry.formats()


def test_the_registry_is_cheap_to_import():
    # importing the registry imports no format module; asking it imports the format modules only,
    # which import no heavy module and none of the readers' and writers' helpers
    probe = ("import sys, meshtool\nalready = set(sys.modules)\nimport meshtool.formats.registry as r\n"
             "before = {m for m in sys.modules if m.startswith('meshtool.formats.')}\n"
             "r.formats()\n"
             "after = sorted(m for m in sys.modules if m.startswith(('meshtool.', 'json', 'scipy', 'vtk', "
             "'trimesh', 'igl')) and m not in already)\n"
             "print(sorted(before)); print(after)")
    proc = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True)
    before, after = (eval(line) for line in proc.stdout.splitlines())   # noqa: S307 (our own output)
    assert before == ["meshtool.formats.loss", "meshtool.formats.registry"]
    assert not any(m.startswith(("meshtool.ops", "meshtool.cli", "meshtool.files", "scipy", "vtk",
                                 "trimesh", "igl", "meshtool.core.mtl", "meshtool.formats.gltf_read",
                                 "meshtool.formats.gltf_materials", "json")) for m in after), after


def test_info_names_the_format(tmp_path):
    glb = tmp_path / "c.glb"
    meshtool.write(meshtool.triangulate(_cube()), glb)
    code, out, _ = run_meshtool("info", str(glb), "--json")
    assert code == 0
    report = json.loads(out)
    assert report["format"] == "glb"
    code, out, _ = run_meshtool("info", str(glb))
    assert out.decode().splitlines()[0] == f"{glb} (GLB)"


def test_the_docs_format_table_is_the_registry():
    proc = subprocess.run([sys.executable, "tools/format_table.py", "--check"], cwd=ROOT)
    assert proc.returncode == 0, "docs/formats.md's table differs: run python tools/format_table.py"
    page = (ROOT / "docs" / "formats.md").read_text()
    for entry in registry.formats().values():
        assert f"| {entry.description} | `{entry.name}`" in page
