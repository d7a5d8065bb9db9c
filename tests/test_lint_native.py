"""The native kernels lint runs on (core/_topology.pyx, core/_geometry.pyx's triangle vectors,
ops/lint/_faces.pyx) give the numpy code's arrays bit for bit, on random meshes full of
non-manifold edges, pinches, flipped faces, repeated corners and mixed degrees: the public
results of backend="native" and backend="numpy" are compared."""

from __future__ import annotations

import numpy as np
import pytest

from meshtool.core import geometry
from meshtool.core.native import backend_module
from meshtool.core.topology import EdgeTopology
from meshtool.mesh import Mesh
from meshtool.ops.lint import lint
from meshtool.ops.lint.config import DEFAULT_OPTIONS
from meshtool.ops.lint.context import LintContext, faces_kernel
from tests.meshes import box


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


def edge_table(mesh: Mesh):
    """core/_topology.pyx's own edge table (raises ValueError beyond its bounds)."""
    return backend_module("meshtool.core._topology", "native").edge_table(
        mesh.corner_position, mesh.face_start, len(mesh.positions))


def test_the_kernels_are_compiled_and_agree_with_numpy():
    kernel = faces_kernel("native")
    assert kernel is not None and faces_kernel("auto") is kernel   # it gives numpy's bits
    assert faces_kernel("numpy") is None
    assert edge_table(box())[0].tolist() == EdgeTopology(box(), backend="numpy").edges.tolist()


@pytest.mark.parametrize("seed", range(40))
def test_edge_table_and_fans_match_numpy(seed):
    mesh = random_mesh(seed, triangles=seed % 2 == 0)
    a, b = EdgeTopology(mesh, backend="native"), EdgeTopology(mesh, backend="numpy")
    assert np.array_equal(edge_table(mesh)[0], b.edges)   # within the kernel's bounds: it ran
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


def normals_against(mesh: Mesh) -> dict:
    """{face: (corners whose normal points against the face, least cos)}: rule MT407 by hand."""
    faces = geometry.face_unit_normals(mesh)
    out = {}
    for f in range(mesh.n_faces):
        cos = []
        for c in range(mesh.face_start[f], mesh.face_start[f + 1]):
            if mesh.corner_normal[c] >= 0:
                n = mesh.normals[mesh.corner_normal[c]]
                length = np.sqrt(np.einsum("i,i->", n, n))
                cos.append(np.einsum("i,i->", n, faces[f]) / length if length > 0 else 0.0)
        against = [x for x in cos if x < 0]
        if against:
            out[f] = (len(against), float(min(against)))
    return out


@pytest.mark.parametrize("seed", range(20))
def test_side_lengths_normals_and_vectors_match_numpy(seed):
    mesh = random_mesh(seed, triangles=seed % 2 == 0)
    p = mesh.positions[mesh.corner_position]
    d = p[mesh.corner_next()] - p
    expected = {f: (k, pytest.approx(cos, rel=1e-12)) for f, (k, cos) in normals_against(mesh).items()}
    assert expected   # the random normals do point against faces
    found = {}
    for backend in ("native", "numpy"):
        ctx = LintContext(mesh, dict(DEFAULT_OPTIONS), backend=backend)
        assert ctx.side_lengths.tobytes() == np.sqrt(np.einsum("ij,ij->i", d, d)).tobytes()
        findings = lint(mesh, {"select": ["MT407"]}, backend=backend)
        got = {f.element: (f.data["corners"], f.data["min_cos"]) for f in findings}
        assert got == expected
        found[backend] = [f.as_dict() for f in findings]
    assert found["native"] == found["numpy"]   # the same findings, to the last digit
    if mesh.is_triangle_mesh():
        t = p.reshape(-1, 3, 3)
        expected = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        for backend in ("native", "numpy"):
            assert geometry.face_vectors(mesh, backend).tobytes() == expected.tobytes()
