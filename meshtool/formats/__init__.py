"""Mesh formats: OBJ (meshtool.obj), glTF 2.0 (.glb/.gltf), PLY (ASCII and binary), STL (ASCII and
binary), OFF, each registered once in meshtool.formats.registry.

    formats() -> {name: Format}   the registry (names, extensions, reader and writer, their options,
                                  what each keeps); get(name), for_path(path)
    detect(data) -> name | None   the format the first bytes say (magic bytes: standard input)
    read(name, data, source, path=None, **options) -> Mesh
    write(name, mesh, **options) -> bytes      (mesh already in the layout Format.layout says)
    write_into(name, mesh, sink, **options)    the same bytes to a sink, block by block
                                               (meshtool.formats.blocks)
    losses(mesh, name) -> list[str]   what the format cannot hold ("2930 texcoords", "4 groups")

The readers build the corner-attribute Mesh; every read is bounds-checked and a bad file raises
InputError naming the byte offset (binary) or line (text). The writers take a mesh already in the
layout the format wants (Format.triangles: only triangles; Format.layout: "single" = one vertex per
(v, vt, vn) tuple, "multi" = as read, "any"). Choosing the format of a path, preparing that layout,
the glTF material table and the loss listing are the files layer's (meshtool.files: meshtool.read,
meshtool.write), which is what to call; this package sits below it and imports obj, core, mesh
and errors only.
"""

from __future__ import annotations

import re

from .loss import losses
from .registry import Format, for_path, formats, get, register_format

__all__ = ["Format", "detect", "for_path", "formats", "get", "losses", "read", "register_format", "write",
           "write_into"]


def detect(data) -> str | None:
    """The format `data` is by its first bytes, for input without a name (standard input):
    'glb' (magic `glTF`), 'ply' (`ply` and a line end), 'stl' (binary: 84 + 50 x its facet count
    bytes; ASCII: `solid` with a `facet`), 'off' (an OFF keyword, [ST][C][N][4][n]OFF, first after comments),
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
    if re.fullmatch(rb"(?:ST|C|N|4|n){0,5}OFF", word):
        return "off"
    if word == b"solid" and b"facet" in head:
        return "stl"
    if text.startswith(b"{"):
        return "gltf"
    return None


def read(name: str, data, source: str | None, path=None, **options):
    """Parse `data` as format `name` (ASCII/binary forms are told apart by the content).
    path: the file read (a .gltf's external buffers); options: the reader's (OBJ: lines=True)."""
    from ..errors import InputError

    if name == "glb" and bytes(data[:4]) != b"glTF":
        raise InputError("byte 0: not a GLB file (it does not start with 'glTF'"
                         + (": the file is empty)" if not len(data) else ")"), source)
    return get(name).implementation().read(data, source=source, path=path, **options)


def write(name: str, mesh, **options) -> bytes:
    """The file's bytes (write_into's, collected)."""
    from .blocks import Collect

    sink = Collect()
    write_into(name, mesh, sink, **options)
    return bytes(sink.getvalue())


def write_into(name: str, mesh, sink, **options) -> None:
    """Write `mesh` (in the format's layout) as `name` to `sink`, block by block. options: the
    writer's beyond the format's own (glTF: materials=[...], embed=True; OBJ: precision=N)."""
    entry = get(name)
    entry.implementation().write_into(mesh, sink, **{**entry.options, **options})
