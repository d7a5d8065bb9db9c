"""Writing a mesh in another format than OBJ (meshtool.formats), for cli.common.write_mesh:
what the format cannot hold is listed (or, with --fail-on-loss, refused), the mesh is brought into
the format's layout (triangulated, single-indexed), then written block by block through meshtool.output.
"""

from __future__ import annotations

from ..errors import warn
from .common import LossError, _meta, source_name, stage


def write_other_format(mesh, output: str, fmt: str) -> None:
    """Write `mesh` as `fmt` (meshtool.formats): list on stderr what the format cannot hold (or,
    with --fail-on-loss, exit 1 writing nothing), bring the mesh into the format's layout
    (triangulated by ops.triangulate, single-indexed by ops.index), format, write."""
    from .. import formats

    spec = formats.FORMATS[fmt]
    lost = formats.losses(mesh, fmt)
    if lost:
        message = f"{fmt.split('-')[0].upper()}: dropped {', '.join(lost)}"
        if _meta("fail_on_loss"):
            raise LossError(f"{message} (--fail-on-loss: nothing written to {source_name(output)})")
        warn(message)
    with stage(f"writing {source_name(output)}"):
        if spec.triangles and not mesh.is_triangle_mesh():
            from ..ops.triangulate import triangulate

            mesh = triangulate(mesh)
        if spec.layout == "single" and not _single_indexed(mesh):
            from ..ops.index import convert

            mesh = convert(mesh, index="single", compact=True)
        materials = material_table(mesh, output, bool(_meta("embed"))) if spec.module == "gltf" else None
        from ..output import open_output

        # atomic as write_bytes; formatted block by block straight into the (temporary) file, which
        # a writer may rewind (PLY: a value beyond float32's range found mid-way changes the header)
        with open_output(output) as fh:
            formats.write_into(fmt, mesh, fh, materials=materials, embed=bool(_meta("embed")))


def _single_indexed(mesh) -> bool:
    """True if every corner's texcoord and normal index is its position index (or -1): the mesh
    is in the single-index layout already (as a glTF or PLY reads), so ops.index has nothing to do."""
    cp = mesh.corner_position
    for index, table in ((mesh.corner_texcoord, mesh.texcoords), (mesh.corner_normal, mesh.normals)):
        if index is cp:
            if len(table) != len(mesh.positions):
                return False
            continue
        if not len(index) or index.max() < 0:
            continue
        if len(table) != len(mesh.positions) or not ((index == cp) | (index < 0)).all():
            return False
    return True


def material_table(mesh, output: str, embed: bool = False) -> list:
    """One dict (or None: the default colour) per mesh.material_names entry for the glTF writer,
    from the MTL files of mesh.mtllibs (already relative to the output's directory):
    {"base_color": (Kd r, g, b, alpha d or 1 - Tr), "texture": map_Kd as a path relative to the
    output's directory (absolute with --embed, which reads it), or None}."""
    import os

    from ..obj.mtl import find_file, load_libraries

    defined = {}
    for library in load_libraries(mesh, output):
        if library.library is not None:
            for name, material in library.library.materials.items():
                defined.setdefault(name, (material, os.path.dirname(library.path)))
    out_dir = os.path.dirname(os.path.abspath(output)) if output not in (None, "-") else os.getcwd()
    table = []
    for name in mesh.material_names:
        if name not in defined:
            table.append(None)
            continue
        material, base = defined[name]
        kd = material.colours.get("Kd")
        alpha = material.scalars.get("d", 1.0 - material.scalars.get("Tr", 0.0))
        texture = next((t.path for t in material.maps if t.kind == "map_Kd"), None)
        if texture is not None:  # looked up as info and package do (a C:\\ path by its name beside the MTL)
            found = find_file(texture, base)
            if found is None:
                texture = texture.replace("\\", "/")
            else:
                texture = os.path.abspath(found) if embed else os.path.relpath(found, out_dir)
        table.append({"base_color": (*(kd if kd is not None else (0.8, 0.8, 0.8)), float(alpha)),
                      "texture": texture})
    return table
