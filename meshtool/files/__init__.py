"""The files layer: reading and writing a mesh in every format, for the Python API, the CLI, batch,
bench and tests alike.

    read(source, format=None, weld=False, ...) -> Mesh       (meshtool.read)
    write(mesh, path, format=None, precision=None, ...)      (meshtool.write)

It owns format detection (extension, an explicit format, the magic bytes of unnamed input), the
layout a format needs (triangulated, single-indexed: meshtool.ops), glTF material mapping, texture
path rewriting and the loss list. The formats themselves (meshtool.formats, meshtool.obj) only turn
bytes into a Mesh and back.
"""
