"""The files layer: reading and writing a mesh in every format, for the Python API, the CLI, batch,
bench and tests alike.

    read(source, format=None, weld=False, ...) -> Mesh       (meshtool.read)
    write(mesh, path, format=None, precision=None, ...)      (meshtool.write)

It owns format detection (extension, an explicit format, the magic bytes of unnamed input), the
layout a format needs (triangulated, single-indexed: meshtool.ops), glTF material mapping, texture
path rewriting and the loss list. The formats themselves (meshtool.formats, meshtool.obj) only turn
bytes into a Mesh and back.
"""

from __future__ import annotations

from ..errors import LossError
from .reading import Loaded, UnclaimedInput, check_input_path, load, read, read_bytes
from .writing import Written, prepare, write

__all__ = ["Loaded", "LossError", "UnclaimedInput", "Written", "check_input_path", "load", "prepare",
           "read", "read_bytes", "read_obj", "write", "write_obj"]


def read_obj(source, lines: bool = False):
    """An OBJ from a path, bytes or a binary file object: read(source, "obj", lines=lines)."""
    return read(source, "obj", lines=lines)


def write_obj(mesh, target, precision: int | None = None) -> None:
    """Write `mesh` as OBJ to a path (atomically, meshtool.output) or a binary file object."""
    write(mesh, target, "obj", precision=precision)
