"""Mesh formats beside OBJ: glTF 2.0 (.glb/.gltf), PLY (ASCII and binary), STL (ASCII and binary), OFF.

    FORMATS                 name -> Format (extensions, reader, writer, what the writer needs)
    format_for_path(path)   the format a file name asks for ('obj' when no other extension matches)
    detect(data) -> name | None   the format the first bytes say (magic bytes: standard input)
    read(name, data, source, path=None) -> Mesh
    write(name, mesh, materials=None, embed=False) -> bytes   (mesh prepared as Format.layout says)
    write_into(name, mesh, sink, ...)   the same bytes to a sink, block by block (what the CLI
                                        writes; meshtool.formats.blocks)
    losses(mesh, name) -> list[str]   what the format cannot hold ("2930 texcoords", "4 groups")

The readers build the corner-attribute Mesh; every read is bounds-checked and a bad file raises
InputError naming the byte offset (binary) or line (text). The writers take a mesh already in the
layout the format wants (Format.triangles: only triangles; Format.layout: "single" = one vertex per
(v, vt, vn) tuple, "multi" = as read, "any"), which the CLI makes with meshtool.ops (index,
triangulate): this package sits beside meshtool.obj and imports only core, mesh and errors.

OBJ itself is read and written by meshtool.obj; it is listed here (reader None) so that the
choice of format by name or extension has one owner.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from .loss import losses

__all__ = ["FORMATS", "Format", "detect", "format_for_path", "losses", "read", "write", "write_into"]


@dataclass(frozen=True)
class Format:
    name: str
    extensions: tuple[str, ...]
    module: str | None      # meshtool.formats.<module> has read(data, source, ...) / write(mesh, ...)
    triangles: bool         # the writer takes only triangles (polygons are triangulated first)
    layout: str             # "single" | "multi" | "any": the vertex layout the writer takes
    description: str


FORMATS: dict[str, Format] = {f.name: f for f in (
    Format("obj", (".obj",), None, False, "any", "Wavefront OBJ (the default, and on pipes)"),
    Format("glb", (".glb",), "gltf", True, "single", "glTF 2.0 binary"),
    Format("gltf", (".gltf",), "gltf", True, "single", "glTF 2.0 JSON, buffers embedded as data: URIs"),
    Format("ply", (".ply",), "ply", False, "single", "PLY, binary little-endian (reads ASCII too)"),
    Format("ply-ascii", (), "ply", False, "single", "PLY, ASCII"),
    Format("ply-double", (), "ply", False, "single", "PLY, binary little-endian, float64 properties"),
    Format("stl", (".stl",), "stl", True, "any", "STL, binary (reads ASCII too)"),
    Format("stl-ascii", (), "stl", True, "any", "STL, ASCII"),
    Format("off", (".off",), "off", False, "multi", "Object File Format (ASCII)"),
)}


def format_for_path(path: str | None) -> str:
    """The format named by `path`'s extension (case-insensitive); 'obj' for '-' and anything else."""
    if path in (None, "-"):
        return "obj"
    ext = os.path.splitext(str(path))[1].lower()
    for f in FORMATS.values():
        if ext in f.extensions:
            return f.name
    return "obj"


def detect(data) -> str | None:
    """The format `data` is by its first bytes, for input without a name (standard input):
    'glb' (magic `glTF`), 'ply' (`ply` and a line end), 'stl' (binary: 84 + 50 x its facet count
    bytes; ASCII: `solid` with a `facet`), 'off' (the keyword OFF or COFF first, after comments),
    'gltf' (a JSON object: `{` first), else None (OBJ, or nothing known: `--from FORMAT`)."""
    head = bytes(data[:4096])
    if head.startswith(b"glTF"):
        return "glb"
    if head.startswith(b"ply") and head[3:4] in (b"\n", b"\r"):
        return "ply"
    if len(data) >= 84 and 84 + 50 * int.from_bytes(head[80:84], "little") == len(data):
        return "stl"
    text = head.lstrip()
    while text.startswith(b"#"):   # OFF allows comments before its keyword
        text = text.partition(b"\n")[2].lstrip()
    word = text.split(None, 1)[0] if text.split() else b""
    if word in (b"OFF", b"COFF"):
        return "off"
    if word == b"solid" and b"facet" in head:
        return "stl"
    if text.startswith(b"{"):
        return "gltf"
    return None


def _module(name: str):
    import importlib

    fmt = FORMATS[name]
    if fmt.module is None:
        raise ValueError(f"{name} is read and written by meshtool.obj")
    return importlib.import_module(f"{__name__}.{fmt.module}")


def read(name: str, data: bytes, source: str, path: str | None = None):
    """Parse `data` as format `name` (ASCII/binary variants are told apart by the content).
    path: the file read (for a .gltf's external buffers)."""
    from ..errors import InputError

    if name == "glb" and bytes(data[:4]) != b"glTF":
        raise InputError("byte 0: not a GLB file (it does not start with 'glTF'"
                         + (": the file is empty)" if not len(data) else ")"), source)
    return _module(name).read(data, source=source, path=path)


def write(name: str, mesh, materials=None, embed: bool = False) -> bytes:
    """The file's bytes. materials: for glTF, one dict per mesh.material_names entry
    ({"base_color": (r, g, b, a), "texture": path | None}); embed: images into the GLB."""
    from .blocks import Collect

    sink = Collect()
    write_into(name, mesh, sink, materials, embed)
    return bytes(sink.getvalue())


def write_into(name: str, mesh, sink, materials=None, embed: bool = False) -> None:
    """write()'s bytes to `sink` (meshtool.formats.blocks: what the CLI writes, block by block,
    never the whole file in memory)."""
    mod = _module(name)
    if mod.__name__.endswith("gltf"):
        return mod.write_into(mesh, sink, binary=(name == "glb"), materials=materials, embed=embed)
    if name.endswith("-ascii"):
        return mod.write_into(mesh, sink, binary=False)
    if name == "ply-double":
        return mod.write_into(mesh, sink, binary=True, double=True)
    return mod.write_into(mesh, sink, binary=(name != "off"))
