"""The native kernels lint runs on (core/_topology.pyx, core/_geometry.pyx's triangle vectors,
ops/lint/_faces.pyx) give the numpy code's arrays bit for bit, on random meshes full of
non-manifold edges, pinches, flipped faces, repeated corners and mixed degrees."""

from __future__ import annotations

import numpy as np
import pytest

from meshtool.core import geometry
from meshtool.core.topology import EdgeTopology
from meshtool.mesh import Mesh
from meshtool.ops.lint import rules_attributes
from meshtool.ops.lint.config import DEFAULT_OPTIONS
from meshtool.ops.lint.context import LintContext, native
from tests.meshes import box


class NumpyTopology(EdgeTopology):
    def _native_unique(self):
        return None


def random_mesh(seed: int, triangles: bool) -> Mesh:
    rng = np.random.default_rng(seed)
    nv = int(rng.integers(3, 40))
    faces = []
    for _ in range(int(rng.integers(1, 120))):
        d = 3 if triangles else int(rng.integers(3, 7))
        faces.append(rng.integers(0, nv, d).tolist())  # repeats and shared edges on purpose
    positions = rng.standard_normal((nv, 3)) * 10.0 ** rng.integers(-2, 3)
    normals = rng.standard_normal((nv, 3))
    normals[::7] = 0.0  # zero normals: cos 0, never against
    mesh = Mesh.from_polygons(positions, faces, normals=normals)
    mesh.corner_normal[::5] = -1
    return mesh


def test_the_kernels_are_compiled_and_agree_with_numpy():
    assert native() is not None
    assert EdgeTopology(box())._native_unique() is not None


@pytest.mark.parametrize("seed", range(40))
def test_edge_table_and_fans_match_numpy(seed):
    mesh = random_mesh(seed, triangles=seed % 2 == 0)
    a, b = EdgeTopology(mesh), NumpyTopology(mesh)
    assert a._native_unique() is not None
    for name in ("edges", "half_edge_edge", "half_edge_forward", "edge_face_count", "half_edges_by_edge",
                 "corner_fan"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    assert np.array_equal(a.nonmanifold_vertices(), b.nonmanifold_vertices())
    assert all(np.array_equal(x, y) for x, y in zip(a.manifold_sides, b.manifold_sides, strict=True))


def test_fans_of_a_pinch_and_of_a_bowtie_of_triangles():
    # two triangles sharing only position 0 (a pinch), then a closed box (one fan per corner)
    mesh = Mesh.from_triangles(np.eye(5, 3), [[0, 1, 2], [0, 3, 4]])
    topo = EdgeTopology(mesh)
    assert topo.corner_fan.tolist() == [0, 1, 2, 3, 4, 5]
    assert topo.nonmanifold_vertices().tolist() == [0]
    closed = EdgeTopology(box(triangles=True))
    assert closed.edge_face_count.tolist() == [2] * 18
    assert len(np.unique(closed.corner_fan)) == 8 and len(closed.nonmanifold_vertices()) == 0


@pytest.mark.parametrize("seed", range(20))
def test_side_lengths_normals_and_vectors_match_numpy(seed):
    mesh = random_mesh(seed, triangles=seed % 2 == 0)
    ctx = LintContext(mesh, dict(DEFAULT_OPTIONS))
    p = mesh.positions[mesh.corner_position]
    d = p[mesh.corner_next()] - p
    assert ctx.side_lengths.tobytes() == np.sqrt(np.einsum("ij,ij->i", d, d)).tobytes()
    count, low = rules_attributes._normals_against(ctx)
    bad, count2, low2 = rules_attributes._normals_against_numpy(ctx, mesh.corner_normal >= 0)
    assert np.array_equal(np.flatnonzero(count), bad) and np.array_equal(count, count2)
    assert low.tobytes() == low2.tobytes()
    if mesh.is_triangle_mesh():
        t = p.reshape(-1, 3, 3)
        expected = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        assert geometry.face_vectors(mesh).tobytes() == expected.tobytes()
