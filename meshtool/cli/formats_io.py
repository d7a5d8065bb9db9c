"""Writing a mesh in another format than OBJ (meshtool.formats), for cli.common.write_mesh:
what the format cannot hold is listed (or, with --fail-on-loss, refused), the mesh is brought into
the format's layout (triangulated, single-indexed), then written in parts through meshtool.output.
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
        materials = material_table(mesh, output) if spec.module == "gltf" else None
        parts = formats.write_parts(fmt, mesh, materials=materials, embed=bool(_meta("embed")))
        from ..output import open_output

        with open_output(output) as fh:   # atomic as write_bytes; the parts are not joined first
            for part in parts:
                fh.write(part)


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


def material_table(mesh, output: str) -> list:
    """FILL FROM THE MTL: one dict per mesh.material_names entry for the glTF writer,
    {"base_color": (r, g, b, a), "texture": image path or None}. Until meshtool.obj.mtl.read_mtl
    lands, every material gets the default base colour; then: Kd -> base_color (alpha from d),
    map_Kd -> texture (a path relative to `output`'s directory, or absolute with --embed)."""
    return [None for _ in mesh.material_names]
