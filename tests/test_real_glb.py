"""GLB files as other writers produce them (issue 26): a JSON chunk whose length is not a
multiple of 4, with its padding after it or with none: read, with a warning that says so; the
same triangles and bounding box as trimesh reads."""

import json
import struct
import warnings

import numpy as np
import pytest

import meshtool
from meshtool.errors import MeshtoolWarning


def _glb(pad_json: bool, count_padding: bool) -> bytes:
    """One triangle; the JSON chunk unpadded-length (not a multiple of 4), its bytes then padded
    or not (pad_json), its length counting the padding or not (count_padding)."""
    positions = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 1]], np.float32).tobytes()
    indices = np.array([0, 1, 2, 0], np.uint16).tobytes()
    binary = positions + indices
    doc = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": len(binary)}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": [0, 0, 0], "max": [2, 3, 1]},
                         {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
           "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
    text = json.dumps(doc).encode()
    text += b" " * ((5 - len(text) % 4) % 4 or 1)      # a length that is not a multiple of 4
    assert len(text) % 4
    padding = b" " * (-len(text) % 4)
    body = text + (padding if pad_json else b"")
    size = len(text) + (len(padding) if count_padding else 0)
    chunks = (struct.pack("<II", size, 0x4E4F534A) + body
              + struct.pack("<II", len(binary), 0x004E4942) + binary)
    return b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks


@pytest.mark.parametrize("pad_json", [True, False], ids=["padded", "unpadded"])
def test_a_json_chunk_length_off_the_4_byte_rule_is_read_with_a_warning(tmp_path, pad_json):
    data = _glb(pad_json, count_padding=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = meshtool.read(data, "glb")
    said = [str(w.message) for w in caught if w.category is MeshtoolWarning]
    assert len(said) == 1 and "not a multiple of 4 as the GLB spec asks" in said[0]
    assert ("no padding follows" in said[0]) == (not pad_json)
    np.testing.assert_array_equal(mesh.positions[mesh.corner_position], [[0, 0, 0], [2, 0, 0], [0, 3, 1]])
    path = tmp_path / "m.glb"
    path.write_bytes(data)
    trimesh = pytest.importorskip("trimesh")
    try:
        theirs = trimesh.load(str(path), force="mesh", process=False)
    except Exception:   # trimesh refuses some of these: our read is still checked above
        return
    assert len(theirs.faces) == mesh.n_faces
    np.testing.assert_allclose(theirs.bounds, [mesh.positions.min(0), mesh.positions.max(0)])


def test_a_spec_conforming_glb_gives_no_warning():
    data = _glb(pad_json=True, count_padding=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshtoolWarning)
        assert meshtool.read(data).n_faces == 1
