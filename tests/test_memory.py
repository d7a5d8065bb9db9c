"""Peak memory: commands stay within a small constant of the input, the writer allocates about
what it writes, and implicit refuses grids whose slabs would not fit (issue 11 item 14)."""

from __future__ import annotations

import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from meshtool.errors import UsageError
from meshtool.mesh import Mesh
from meshtool.obj import format_obj, parse_obj
from meshtool.ops.implicit import implicit
from meshtool.ops.info import info

ROOT = Path(__file__).resolve().parent.parent
MESHTOOL = Path(sys.executable).with_name("meshtool")


# the launcher that measures a command's own peak RSS (see bench/common.py for why)
from bench.common import launch_measured  # noqa: E402


def peak_rss(*args) -> int:
    """Peak resident bytes of `meshtool ARGS` (stdout discarded); it must succeed."""
    _, _, peak, code = launch_measured([str(a) for a in args])
    assert code == 0
    return peak


def traced_peak(fn) -> tuple[int, object]:
    """(peak bytes allocated while fn runs, its result), numpy's and Python's allocations."""
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        result = fn()
        return tracemalloc.get_traced_memory()[1] - base, result
    finally:
        tracemalloc.stop()


def triangle_grid(n: int) -> Mesh:
    """An n x n grid of quads split into 2 (n + 1)^2 positions with 17-digit coordinates, v/vt."""
    rng = np.random.default_rng(11)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    xy = np.stack([i.ravel(), j.ravel()], axis=1) / n
    positions = np.column_stack([xy + rng.uniform(-1e-4, 1e-4, xy.shape), rng.uniform(0, 1, len(xy))])
    a = (i[:-1, :-1] * (n + 1) + j[:-1, :-1]).ravel()
    tris = np.concatenate([np.stack([a, a + n + 1, a + n + 2], 1), np.stack([a, a + n + 2, a + 1], 1)])
    return Mesh.from_triangles(positions, tris, texcoords=xy)


def v_only(rows: int) -> Mesh:
    rng = np.random.default_rng(3)
    return Mesh(positions=np.round(rng.uniform(-10, 10, (rows, 3)), 3))


@pytest.fixture(scope="module")
def baseline(tmp_path_factory) -> int:
    """The interpreter with convert's imports: `meshtool convert` of the 8-vertex cube."""
    return peak_rss("convert", ROOT / "data" / "cube.obj", "-o", tmp_path_factory.mktemp("cube") / "c.obj")


@pytest.mark.parametrize("make", [lambda: v_only(1_000_000), lambda: triangle_grid(300)],
                         ids=["v-lines", "triangles"])
def test_convert_peak_is_within_3x_the_file(make, baseline, tmp_path):
    src = tmp_path / "in.obj"
    src.write_bytes(format_obj(make()))
    size = src.stat().st_size
    assert size > 8e6
    peak = peak_rss("convert", src, "-o", tmp_path / "out.obj")
    assert (tmp_path / "out.obj").read_bytes() == src.read_bytes()
    assert peak <= 3 * size + baseline, (peak / size, baseline)


@pytest.mark.parametrize("mesh", [
    v_only(200_000),
    Mesh(positions=np.zeros((300_000, 3))),                       # 'v 0 0 0': 8 bytes a row
    triangle_grid(150),
    Mesh.from_polygons(np.random.default_rng(1).standard_normal((1000, 3)) * 1e300,   # ~24-byte numbers
                       [np.arange(100_000) % 1000]),
], ids=["short-numbers", "zeros", "triangles", "one-100k-corner-face"])
def test_format_allocates_about_what_it_writes(mesh):
    peak, text = traced_peak(lambda: format_obj(mesh))
    assert peak <= 2 * len(text), peak / len(text)
    # streamed, the text is never held whole: chunks of at most 1 MiB (a longer row whole)
    chunks = []
    written = format_obj(mesh, write=chunks.append)
    assert written == len(text) and b"".join(chunks) == text
    assert all(len(c) <= 1 << 20 for c in chunks)


def test_format_streamed_holds_one_chunk():
    mesh = v_only(500_000)
    whole = format_obj(mesh)
    sizes = []
    peak, written = traced_peak(lambda: format_obj(mesh, write=lambda c: sizes.append(len(c))))
    assert written == len(whole) == sum(sizes) and max(sizes) <= 1 << 20
    assert peak < 3 << 20, peak


def test_format_of_a_row_longer_than_a_chunk():
    n = 400_000
    mesh = Mesh.from_polygons(np.zeros((n, 3)), [np.arange(n)])
    chunks = []
    format_obj(mesh, write=chunks.append)
    text = format_obj(mesh)
    assert b"".join(chunks) == text and len(chunks[-1]) == len(text) - text.index(b"f ") > 1 << 20
    assert parse_obj(text).n_corners == n


def test_info_of_many_copies_of_one_face_stays_within_its_arrays():
    text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * 500_000
    mesh = parse_obj(text)
    arrays = sum(getattr(mesh, k).nbytes for k in ("face_start", "corner_position", "corner_texcoord",
                                                    "corner_normal", "face_object", "face_group",
                                                    "face_material", "face_smoothing"))
    assert arrays == 48_000_008
    peak, report = traced_peak(lambda: info(mesh))
    assert report["faces"] == 500_000 and report["face_degrees"] == {"3": 500_000}
    assert report["topology"]["edges"] == 3 and report["topology"]["nonmanifold_edges"] == 3
    assert peak <= arrays, peak / arrays


def test_implicit_refuses_a_grid_whose_slab_does_not_fit(meshtool_cli, tmp_path):
    message = (r"the grid 2 x 11586 x 11586 needs about 12\.0 GiB at once \(2 planes of 11586 x 11586 "
               r"points are marched together, about 48 bytes per point\), more than the 1\.00 GiB that "
               r"max_cells \(--max-cells\) 134,217,728 allows")
    tracemalloc.start()
    try:
        with pytest.raises(UsageError, match=message):
            implicit("x^2 + y^2 + z^2 - 1", (-1, -1, -1, 1, 1, 1), (2, 11586, 11586))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20     # refused before allocating the field
    out = tmp_path / "never.obj"
    code, _, err = meshtool_cli("implicit", "x", "--bounds", "0,0,0,1,1,1", "--resolution", "2,11586,11586",
                                "-o", out)
    assert code == 2 and "needs about 12.0 GiB at once" in err and not out.exists()
    # a small limit still lets small grids through (slabs of the usual million cells always fit)
    assert implicit("x^2 + y^2 + z^2 - 0.5", (-1, -1, -1, 1, 1, 1), 8, max_cells=1000).n_faces == 188
