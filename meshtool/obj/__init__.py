"""Wavefront OBJ reading and writing.

    parse_obj(data, source=None, lines=False) -> Mesh   from bytes; errors say `source:line: ...`;
                                  lines=True: mesh.source_lines, the line of every v/vt/vn/f/l/p
    format_obj(mesh, precision=None) -> bytes (or, with write=, chunks handed over in order)

Files are read and written by the files layer (meshtool.read / meshtool.write, and
meshtool.read_obj / meshtool.write_obj for OBJ alone), which calls these.
"""

from .reader import parse_obj
from .writer import format_obj

__all__ = ["format_obj", "parse_obj"]
