"""The materials `meshtool render` colours a mesh with (the files layer reads them, as it reads every
file a command takes): the MTL files it names, read beside its input by the one look-up
(meshtool.files.mtl), and their textures for --color texture."""

from __future__ import annotations

import os

from ..errors import warn


def render_materials(mesh, input, textures):
    """The MTL files the mesh names, read beside INPUT by the one look-up (meshtool.files.mtl: inside
    the asset's tree), textures loaded for --color texture."""
    from ..ops.render.images import decode
    from ..ops.render.materials import from_library
    from .mtl import load_libraries, obj_directory, texture_source

    materials = {}
    for f in load_libraries(mesh, input):
        if f.library is None:
            if f.error != "not found":
                warn(f"{f.error}: its materials are not used")
            elif textures:
                warn(f"{os.path.join(obj_directory(input), f.name)}: no such MTL file: faces keep their "
                     "palette colours")
            continue
        for name, (material, texture) in from_library(f.library).items():
            materials.setdefault(name, material)
            if not textures or texture is None or material.texture is not None:
                continue
            path, data = texture_source(f, texture)
            if path is not None:
                with open(path, "rb") as fh:
                    data = fh.read()
            if data is None:
                warn(f"{texture.path}: no such texture file: its faces keep their Kd colour")
            else:
                material.texture = decode(data, path or texture.path)[..., :3] / 255.0
    return materials
