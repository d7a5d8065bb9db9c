"""Mesh invariants, derived views and face selection."""

import numpy as np
import pytest

from meshtool.mesh import Mesh, gather_ranges


def two_faces():
    # a quad and a triangle sharing the edge 1-2
    return Mesh.from_polygons([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]],
                              [[0, 1, 2, 3], [1, 4, 2]])


def test_from_polygons_builds_csr():
    m = two_faces().validate()
    assert m.face_start.tolist() == [0, 4, 7]
    assert m.corner_position.tolist() == [0, 1, 2, 3, 1, 4, 2]
    assert m.corner_texcoord.tolist() == [-1] * 7
    assert m.face_degrees().tolist() == [4, 3]
    assert m.corner_face().tolist() == [0, 0, 0, 0, 1, 1, 1]
    assert m.corner_next().tolist() == [1, 2, 3, 0, 5, 6, 4]
    assert m.corner_prev().tolist() == [3, 0, 1, 2, 6, 4, 5]
    assert not m.is_triangle_mesh()
    with pytest.raises(ValueError, match="triangle mesh"):
        m.triangles()


def test_select_faces_keeps_attributes_in_order():
    m = two_faces()
    m.face_group = np.array([0, 1], dtype=np.int32)
    m.group_names = ["a", "b"]
    m.corner_texcoord = np.arange(7, dtype=np.int64)
    m.texcoords = np.zeros((7, 2))
    s = m.select_faces([1, 0]).validate()
    assert s.face_start.tolist() == [0, 3, 7]
    assert s.corner_position.tolist() == [1, 4, 2, 0, 1, 2, 3]
    assert s.corner_texcoord.tolist() == [4, 5, 6, 0, 1, 2, 3]
    assert s.face_group.tolist() == [1, 0]
    assert m.select_faces(np.array([False, True])).n_faces == 1


def test_gather_ranges_with_empty_runs():
    assert gather_ranges([5, 0, 9], [2, 0, 3]).tolist() == [5, 6, 9, 10, 11]
    assert gather_ranges([], []).tolist() == []


@pytest.mark.parametrize("mutate, message", [
    (lambda m: setattr(m, "positions", m.positions.astype(np.float32)), "positions must have dtype float64"),
    (lambda m: setattr(m, "corner_position", m.corner_position + 10),
     r"corner_position\[0\] = 10 out of range"),
    (lambda m: setattr(m, "face_start", np.array([0, 2, 7])), "face 0 has 2 corners"),
    (lambda m: setattr(m, "face_group", np.array([0, 3], dtype=np.int32)), "face_group"),
    (lambda m: setattr(m, "corner_normal", np.zeros(7, dtype=np.int64)),
     r"corner_normal\[0\] = 0 out of range"),
    (lambda m: m.positions.__setitem__((0, 0), np.nan), "non-finite"),
    (lambda m: setattr(m, "texcoords", np.zeros((3, 4))), "2 or 3 columns"),
    (lambda m: setattr(m, "colors", np.zeros((2, 3))), "colors has length 2"),
])
def test_validate_names_the_first_violation(mutate, message):
    m = two_faces()
    m.validate()
    mutate(m)
    with pytest.raises(ValueError, match=message):
        m.validate()


def test_equals_and_copy_are_deep():
    m = two_faces()
    c = m.copy()
    assert m.equals(c)
    c.positions[0, 0] = 5
    assert m.differences(c) == ["positions"]
    c = m.copy()
    c.group_names.append("x")
    assert m.differences(c) == ["group_names"]
