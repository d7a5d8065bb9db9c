"""OBJ files as other tools write them (issue 26): a UTF-8 byte-order mark (which made the first
statement an unknown one, silently dropping a vertex), UTF-16 text with its byte-order mark;
both readers (native and the reference) alike."""

import warnings

import numpy as np
import pytest

import meshtool
from meshtool.errors import MeshtoolWarning
from meshtool.obj.reference import parse_obj_reference

TEXT = "v 0 0 0\nv 2 0 0\nv 0 3 1\nvt 0 0\nf 1/1 2/1 3/1\n"


def _read(data: bytes):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = meshtool.parse_obj(data, "t.obj")
        reference = parse_obj_reference(data, "t.obj")
    assert not mesh.differences(reference)
    said = sorted({str(w.message) for w in caught if w.category is MeshtoolWarning})
    return mesh, said


@pytest.mark.parametrize("encoding, warned", [("utf-8-sig", False), ("utf-16", True), ("utf-16-be", True)])
def test_a_byte_order_mark_is_read(tmp_path, encoding, warned):
    data = TEXT.encode(encoding)
    if encoding == "utf-16-be":
        data = b"\xfe\xff" + data
    mesh, said = _read(data)
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [2, 0, 0], [0, 3, 1]])
    assert mesh.n_faces == 1
    assert said == (["t.obj: UTF-16 text (byte-order mark): read as its UTF-8 encoding"] if warned else [])
    path = tmp_path / "m.obj"
    path.write_bytes(data)
    assert meshtool.read(path).n_faces == 1
    # (trimesh 4 does not read these: the mark hides the first 'v' from it too, and it then fails
    # with an IndexError; the expected numbers are the file's, above)


def test_utf16_that_does_not_decode_is_refused():
    with pytest.raises(meshtool.InputError, match="UTF-16 text .* that does not decode"):
        meshtool.parse_obj(b"\xff\xfev\x00 \x00\x00\xd8", "t.obj")


@pytest.mark.parametrize("corners, texcoords", [("1/1/ 2/2/ 3/3/", True), ("1// 2// 3//", False),
                                                ("1/1/ 2// 3/3/1", None)])
def test_an_empty_index_in_a_corner_means_absent(tmp_path, corners, texcoords):
    data = f"v 0 0 0\nv 2 0 0\nv 0 3 1\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf {corners}\n".encode()
    mesh, said = _read(data)
    assert said == []
    assert mesh.corner_position.tolist() == [0, 1, 2]
    if texcoords is None:   # mixed: each corner as written
        assert mesh.corner_texcoord.tolist() == [0, -1, 2] and mesh.corner_normal.tolist() == [-1, -1, 0]
        return
    assert mesh.corner_texcoord.tolist() == ([0, 1, 2] if texcoords else [-1, -1, -1])
    assert mesh.corner_normal.tolist() == [-1, -1, -1]
    path = tmp_path / "m.obj"
    path.write_bytes(data)
    trimesh = pytest.importorskip("trimesh")
    theirs = trimesh.load(str(path), process=False, force="mesh")
    assert len(theirs.faces) == 1
    np.testing.assert_allclose(theirs.bounds, [[0, 0, 0], [2, 3, 1]])


def test_a_closed_mesh_whose_faces_disagree_has_no_volume():
    # a tetrahedron with one face turned: watertight, not consistently oriented: volume null
    # (before: 0.0, a number that meant nothing)
    good = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"
    bad = good.replace(b"f 1 4 3", b"f 1 3 4")
    ours = meshtool.info(meshtool.parse_obj(good))["topology"]
    assert ours["consistently_oriented"] and ours["volume"] == pytest.approx(1 / 6)
    theirs = meshtool.info(meshtool.parse_obj(bad))["topology"]
    assert theirs["watertight"] and not theirs["consistently_oriented"]
    assert theirs["volume"] is None


def test_components_are_counted_both_ways_and_said_which_is_which(tmp_path):
    # two triangles touching at one position: 1 component through positions (meshtool's), 2
    # through edges (MeshLab's and trimesh's)
    data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n"
    topology = meshtool.info(meshtool.parse_obj(data))["topology"]
    assert (topology["components"], topology["edge_components"]) == (1, 2)
    path = tmp_path / "bow.obj"
    path.write_bytes(data)
    trimesh = pytest.importorskip("trimesh")
    assert len(trimesh.load(str(path), process=False).split(only_watertight=False)) == 2
    from conftest import run_meshtool

    code, out, _ = run_meshtool("info", str(path))
    assert code == 0 and "1 component (2 edge-connected)," in out.decode()


def test_edge_components_equal_a_plain_union_of_faces_sharing_an_edge():
    # random triangle soups (non-manifold edges, pinches, repeats): every run size gives the count
    # a union-find over "faces sharing an edge" gives
    from meshtool.core.topology import EdgeTopology

    def union_count(faces):
        parent = list(range(len(faces)))

        def find(x):
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        first = {}
        for i, face in enumerate(faces):
            for k in range(3):
                key = tuple(sorted((face[k], face[(k + 1) % 3])))
                if key in first:
                    parent[find(i)] = find(first[key])
                else:
                    first[key] = i
        return len({find(i) for i in range(len(faces))})

    rng = np.random.default_rng(3)
    for _ in range(60):
        n = int(rng.integers(5, 40))
        f = rng.integers(0, n, size=(int(rng.integers(3, 60)), 3))
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        if not len(f):
            continue
        topo = EdgeTopology(meshtool.Mesh.from_polygons(rng.random((n, 3)), f.tolist()))
        assert {topo.edge_components(step=s) for s in (1, 2, 7, 1 << 18)} == {union_count(f.tolist())}
