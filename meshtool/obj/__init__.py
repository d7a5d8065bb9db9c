"""Wavefront OBJ reading and writing.

    read_obj(path_or_file, lines=False) -> Mesh         a path, a binary file object, or bytes
    parse_obj(data, source=None, lines=False) -> Mesh   from bytes; errors say `source:line: ...`;
                                  lines=True: mesh.source_lines, the line of every v/vt/vn/f/l/p
    write_obj(mesh, path_or_file, precision=None)
    format_obj(mesh, precision=None) -> bytes
"""

from .reader import parse_obj, read_obj
from .writer import format_obj, write_obj

__all__ = ["format_obj", "parse_obj", "read_obj", "write_obj"]
