"""The block writer (meshtool.formats.blocks) the binary writers share: the bytes do not depend on
the block size (rows never split, a face longer than a block, the header in the first block), a
value beyond float32's range found in a late block rewinds and writes again, a sink that cannot
rewind gets the same bytes, and the CLI writes the same file over an old one and to stdout."""

import warnings

import numpy as np
import pytest
from conftest import DATA, run_meshtool

from meshtool.core.native import load
from meshtool.formats import blocks, ply, stl
from meshtool.mesh import Mesh
from meshtool.obj import parse_obj
from meshtool.ops.index import convert
from meshtool.ops.triangulate import triangulate

pytestmark = pytest.mark.skipif(load("meshtool.formats._binary", required=False) is None,
                                reason="meshtool.formats._binary is not compiled")


class _Stream:
    """A sink without rewind (as stdout): records each write's size."""

    def __init__(self):
        self.data, self.sizes = bytearray(), []

    def write(self, data):
        self.data += memoryview(data).cast("B")
        self.sizes.append(memoryview(data).nbytes)


@pytest.fixture
def tiny_blocks(monkeypatch):
    """Blocks of 64 bytes (a fresh thread buffer, dropped afterwards)."""
    monkeypatch.setattr(blocks, "BLOCK", 64)
    monkeypatch.setattr(blocks, "thread_buffers", type(blocks.thread_buffers)())
    yield 64


def _single(name, triangles=False):
    mesh = parse_obj((DATA / name).read_bytes(), source=name)
    mesh = triangulate(mesh) if triangles and not mesh.is_triangle_mesh() else mesh
    return convert(mesh, index="single", compact=True)


def _quiet(fn, *args, **kw):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        out = bytes(fn(*args, **kw))
    return out, [str(w.message) for w in record]


def _big_polygon():
    """A 100-corner polygon (405 bytes of face row: longer than a tiny block) and a triangle."""
    angle = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    positions = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(100)]) * 1.1
    return Mesh.from_polygons(positions, [list(range(100)), [0, 1, 2]])


@pytest.mark.parametrize("name", ["sphere.obj", "mixed.obj", "cube.obj"])
def test_tiny_blocks_give_the_numpy_bytes(name, tiny_blocks):
    for mesh in (_single(name), _single(name, triangles=True), _big_polygon()):
        for double in (False, True):
            expect, said = _quiet(ply.write, mesh, double=double, backend="numpy")
            assert _quiet(ply.write, mesh, double=double, backend="native") == (expect, said)
            sink = _Stream()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ply.write_into(mesh, sink, double=double)
            assert bytes(sink.data) == expect
            # rows never split: a block holds whole rows (or the header, or one long face)
            assert max(sink.sizes) <= 405 and len(sink.sizes) >= len(expect) // 405
        triangles = _single(name, triangles=True)
        assert bytes(stl.write(triangles, backend="native")) == bytes(stl.write(triangles, backend="numpy"))


def test_a_late_overflow_rewinds_and_a_stream_is_checked_first(tiny_blocks):
    mesh = _single("sphere.obj", triangles=True)
    mesh.positions = mesh.positions.copy()
    mesh.texcoords = mesh.texcoords.copy()
    mesh.positions[-1, 2] = 1e300            # in the last block of vertex rows
    mesh.texcoords[-2, 0] = -1e60
    expect, said = _quiet(ply.write, mesh, backend="numpy")
    assert said[-1] == "PLY: positions, texcoords written as float64: values beyond float32's range"
    assert b"property double z\nproperty float nx\n" in expect and b"property double t\n" in expect
    assert _quiet(ply.write, mesh, backend="native") == (expect, said)   # rewound twice: positions, texcoords
    sink = _Stream()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        ply.write_into(mesh, sink)
    assert bytes(sink.data) == expect and [str(w.message) for w in record] == said


def test_cli_writes_the_same_ply_over_an_old_file_and_to_stdout(tmp_path):
    mesh = _single("sphere.obj")
    mesh.positions = mesh.positions.copy()
    mesh.positions[7, 0] = 3e39
    src = tmp_path / "in.ply"
    src.write_bytes(bytes(ply.write(mesh, double=True)))
    expect, said = _quiet(ply.write, ply.read(src.read_bytes(), "in.ply"))
    out = tmp_path / "out.ply"
    out.write_bytes(b"old contents " * 1000)
    code, _, err = run_meshtool("convert", src, "-o", out)
    assert code == 0 and out.read_bytes() == expect
    assert err.splitlines() == [f"meshtool: warning: {m}" for m in said]
    code, stdout, err = run_meshtool("convert", src, "--to", "ply")
    assert code == 0 and stdout == expect
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.ply", "out.ply"]


def test_range_builders_check_their_rows_and_indices():
    kernel = load("meshtool.formats._binary")
    out = np.zeros(64, np.uint8)
    with pytest.raises(ValueError, match="does not fit"):
        kernel.ply_triangles(np.array([0, 1, -1]), out, 0)
    with pytest.raises(ValueError, match="rows 1 .. 3 are not within 0 .. 2"):
        kernel.stl_records(np.zeros((3, 3)), np.zeros(6, np.int64), np.zeros(200, np.uint8), 0, 1, 3)
    with pytest.raises(ValueError, match="too short"):
        kernel.narrow_indices(np.arange(40), out, 0, 2)
    used = np.zeros(4, np.uint8)
    with pytest.raises(ValueError, match="out of range"):
        kernel.mark_used(np.array([0, 1, 2, 9]), used)
    assert not used.any()                      # cleared again: nothing left written
    kernel.narrow_indices(np.arange(70000, 70004), out, 1, 4, 1, 3)   # unaligned: byte by byte
    assert bytes(out[1:9]) == np.array([70001, 70002], "<u4").tobytes()
    assert kernel.span32(np.array([-1, -1], np.int32)) == (-1, -1)
    assert kernel.span32(np.array([4, -1, 7], np.int32)) == (-1, 7)
    assert kernel.degree_range(np.array([0, 3, 7, 10])) == (3, 4)
