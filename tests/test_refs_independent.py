"""refs/ are independent oracles: they import no meshtool.ops or meshtool.core, and their own
re-implementations agree with meshtool's on the definitions they check."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import meshtool

REFS = Path(meshtool.__file__).parent / "refs"
# refs/normals.py is being made independent elsewhere (issue 12)
PENDING = {"normals.py"}


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield ("." * node.level) + (node.module or "")
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


@pytest.mark.parametrize("path", sorted(p for p in REFS.glob("*.py") if p.name not in PENDING),
                         ids=lambda p: p.name)
def test_refs_import_neither_ops_nor_core(path):
    bad = [m for m in _imports(path) if m.startswith(("..ops", "..core", "meshtool.ops", "meshtool.core"))]
    assert bad == []


@pytest.mark.parametrize("tolerance", [0.0, 0.05, 0.2])
def test_greedy_clusters_match_core_welding(tolerance):
    pytest.importorskip("scipy")
    from meshtool.core.rows import weld_rows
    from meshtool.refs.index import distinct_rows, greedy_clusters

    rng = np.random.default_rng(7)
    X = np.round(rng.uniform(0, 1, (3000, 3)), 2)   # many exact repeats and near neighbours
    X[::50] = -0.0
    X[1::50] = 0.0
    inverse, first = greedy_clusters(X, tolerance) if tolerance else (None, None)
    ours_inverse, ours_first = weld_rows(X, tolerance)
    if tolerance:
        assert np.array_equal(first, ours_first) and np.array_equal(inverse, ours_inverse)
    assert distinct_rows(X)[1] == len(weld_rows(X, 0.0)[1])
    assert len(ours_first) < len(X)


def test_reference_closedness():
    from meshtool.refs.topology import closed, closed_triangles, edge_use_counts

    tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert closed_triangles(tet) and not closed_triangles(tet[:3]) and not closed_triangles(tet[:0])
    quads = meshtool.read_obj(Path(__file__).parent.parent / "data" / "cube.obj")
    assert closed(quads.face_start, quads.corner_position)
    assert sorted(edge_use_counts(np.array([0, 3]), np.array([0, 1, 2])).tolist()) == [1, 1, 1]
