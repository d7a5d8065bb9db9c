"""Fuzz targets for the readers of the other formats and of MTL (registered into fuzz/harness.py).

    gltf   meshtool.formats.read("glb" or "gltf"): a valid Mesh, written as GLB and read back with
           the same positions (float32 already) and triangles; losses() lists without raising
    ply    PLY (ASCII, binary both endians): a valid Mesh, written as ply-double (exact) and read
           back with the same positions and faces
    stl    STL (ASCII, binary): a valid Mesh, written as binary STL and read back with the same
           float32 positions
    off    OFF: a valid Mesh, written and read back with the same positions and faces
    mtl    meshtool.core.mtl.parse_mtl: format_mtl of what it reads parses back to the same materials

The readers get no file path: a glTF's external buffers are refused by name (the containment rule
decides by name, meshtool.core.containment) and nothing outside the input is opened.
"""

from __future__ import annotations

import numpy as np


def _finding(message: str):
    from fuzz.harness import Finding

    return Finding(message)


def _read(name: str, data: bytes):
    from meshtool import InputError, formats

    try:
        return formats.read(name, data, f"fuzz.{name}")
    except InputError:
        return None


def _valid(mesh, what: str) -> None:
    try:
        mesh.validate()
    except ValueError as exc:
        raise _finding(f"{what}: result is not a valid Mesh: {exc}") from None
    if not np.isfinite(mesh.positions).all():
        raise _finding(f"{what}: non-finite positions accepted (should be an InputError)")


def _again(name: str, write_name: str, mesh, what: str):
    """The mesh written as `write_name` and read back as `name` (an InputError here is a finding)."""
    from meshtool import InputError, formats

    data = formats.write(write_name, mesh)
    try:
        return formats.read(name, data, f"written.{name}")
    except InputError as exc:
        raise _finding(f"{what}: the written file does not read back: {exc}") from None


def _same(a: np.ndarray, b: np.ndarray, field: str, what: str) -> None:
    if a.shape != b.shape or not np.array_equal(a, b):
        raise _finding(f"{what}: round trip changes {field} ({a.shape} -> {b.shape})")


def gltf(data: bytes) -> None:
    from meshtool import formats

    mesh = _read("glb" if data[:4] == b"glTF" else "gltf", data)
    if mesh is None:
        return
    _valid(mesh, "gltf")
    formats.losses(mesh, "glb")
    if not mesh.n_faces or len(mesh.texcoords) not in (0, len(mesh.positions)) \
            or len(mesh.normals) not in (0, len(mesh.positions)) \
            or (mesh.colors is not None and len(mesh.colors) != len(mesh.positions)):
        return   # a layout the CLI would single-index first (ops.index): not this target's business
    again = _again("glb", "glb", mesh, "gltf")
    _same(mesh.positions.astype(np.float32), again.positions.astype(np.float32), "positions", "gltf")
    _same(mesh.corner_position, again.corner_position, "triangles", "gltf")


def ply(data: bytes) -> None:
    mesh = _read("ply", data)
    if mesh is None:
        return
    _valid(mesh, "ply")
    again = _again("ply", "ply-double", mesh, "ply")
    _same(mesh.positions, again.positions, "positions", "ply")
    _same(mesh.face_start, again.face_start, "faces", "ply")
    _same(mesh.corner_position, again.corner_position, "corners", "ply")


def stl(data: bytes) -> None:
    mesh = _read("stl", data)
    if mesh is None:
        return
    _valid(mesh, "stl")
    if np.abs(mesh.positions).max(initial=0) > np.finfo(np.float32).max:
        return   # an ASCII value beyond float32: the binary writer's own warning
    again = _again("stl", "stl", mesh, "stl")
    _same(mesh.positions.astype(np.float32), again.positions.astype(np.float32), "positions", "stl")


def off(data: bytes) -> None:
    mesh = _read("off", data)
    if mesh is None:
        return
    _valid(mesh, "off")
    again = _again("off", "off", mesh, "off")
    _same(mesh.positions, again.positions, "positions", "off")
    _same(mesh.face_start, again.face_start, "faces", "off")
    _same(mesh.corner_position, again.corner_position, "corners", "off")


def mtl(data: bytes) -> None:
    from meshtool import InputError
    from meshtool.core.mtl import format_mtl, parse_mtl

    try:
        library = parse_mtl(data, "fuzz.mtl")
    except InputError:
        return
    text = format_mtl(library)
    try:
        again = parse_mtl(text, "written.mtl")
    except InputError as exc:
        raise _finding(f"mtl: format_mtl's text does not parse: {exc}") from None
    first = {n: _material(m) for n, m in library.materials.items()}
    second = {n: _material(m) for n, m in again.materials.items()}
    if first != second:
        changed = sorted(n for n in first.keys() | second.keys() if first.get(n) != second.get(n))
        raise _finding(f"mtl: format_mtl then parse_mtl changes materials {changed[:3]}")


def _material(m):
    """What format_mtl promises to keep of a material (not its line numbers)."""
    return (m.colours, m.scalars, m.colour_spaces, m.spectral, m.halo, m.extra,
            [(t.kind, t.path, t.options) for t in m.maps])


TARGETS = {"gltf": gltf, "ply": ply, "stl": stl, "off": off, "mtl": mtl}
MODULES = {"gltf": ["meshtool.formats.gltf_read", "meshtool.formats.gltf_materials", "meshtool.formats.gltf",
                    "meshtool.core.containment"],
           "ply": ["meshtool.formats.ply", "meshtool.formats.rows"],
           "stl": ["meshtool.formats.stl", "meshtool.formats.rows"],
           "off": ["meshtool.formats.off", "meshtool.formats.rows"],
           "mtl": ["meshtool.core.mtl"]}


def seeds(target: str) -> dict[str, bytes]:
    """Seeds from data/: the OBJ meshes written in the target's format (binary and text forms),
    and the MTL files of data/ for mtl."""
    from pathlib import Path

    data_dir = Path(__file__).resolve().parent.parent / "data"
    if target == "mtl":
        return {p.stem.replace(" ", "_"): p.read_bytes() for p in sorted(data_dir.rglob("*.mtl"))
                if p.stat().st_size <= 8192}
    import warnings

    from meshtool import MeshtoolWarning, formats, parse_obj
    from meshtool.ops.index import convert
    from meshtool.ops.primitives import uv_sphere
    from meshtool.ops.triangulate import triangulate

    writers = {"gltf": ("glb", "gltf"), "ply": ("ply", "ply-ascii", "ply-double"),
               "stl": ("stl", "stl-ascii"), "off": ("off",)}[target]
    meshes = {p.stem: parse_obj(p.read_bytes(), p.name) for p in sorted(data_dir.glob("*.obj"))
              if p.stat().st_size <= 8192}
    meshes["small_sphere"] = uv_sphere(4, 6)
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshtoolWarning)
        for stem, mesh in meshes.items():
            spec = formats.FORMATS[writers[0]]
            if spec.triangles:
                mesh = triangulate(mesh)
            if spec.layout == "single":
                mesh = convert(mesh, index="single", compact=True)
            for name in writers:
                out[f"{stem}-{name}"] = bytes(formats.write(name, mesh))
    return out
