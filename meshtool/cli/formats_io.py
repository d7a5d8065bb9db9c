"""Writing a mesh in another format than OBJ (meshtool.formats), for cli.common.write_mesh:
what the format cannot hold is listed (or, with --fail-on-loss, refused), the mesh is brought into
the format's layout (triangulated, single-indexed), then written block by block through meshtool.output.
"""

from __future__ import annotations

from ..errors import warn
from .common import LossError, output_name, stage
from .state import State


def write_other_format(mesh, output: str, fmt: str, source=None) -> None:
    """Write `mesh` as `fmt` (meshtool.formats): list on stderr what the format cannot hold (or,
    with --fail-on-loss, exit 1 writing nothing), bring the mesh into the format's layout
    (triangulated by ops.triangulate, single-indexed by ops.index), format, write. source: the
    input path(s), whose directory trees the materials' files must stay in (core.containment)."""
    from .. import formats

    spec = formats.FORMATS[fmt]
    materials, unmapped = (material_table(mesh, output, bool(State.of().embed), source)
                           if spec.module == "gltf" else (None, []))
    check_losses(mesh, output, fmt, [*_dropped_positions(mesh, spec), *unmapped])
    with stage(f"writing {output_name(output)}"):
        if spec.triangles and not mesh.is_triangle_mesh():
            from ..ops.triangulate import triangulate

            mesh = triangulate(mesh)
        if spec.layout == "single" and not _single_indexed(mesh):
            from ..ops.index import convert

            mesh = convert(mesh, index="single", compact=True)
        from ..output import open_output

        # atomic as write_bytes; formatted block by block straight into the (temporary) file, which
        # a writer may rewind (PLY: a value beyond float32's range found mid-way changes the header)
        with open_output(output) as fh:
            formats.write_into(fmt, mesh, fh, materials=materials, embed=bool(State.of().embed))


def check_losses(mesh, output: str, fmt: str, more=()) -> None:
    """List on stderr what format `fmt` cannot hold of `mesh` (formats.losses, and `more`); with
    --fail-on-loss, a LossError (exit 1) instead, before anything is written."""
    from ..formats import losses

    lost = [*losses(mesh, fmt), *more]
    if lost:
        message = f"{fmt.split('-')[0].upper()}: dropped {', '.join(lost)}"
        if State.of().fail_on_loss:
            raise LossError(f"{message} (--fail-on-loss: nothing written to {output_name(output)})")
        warn(message)


def _dropped_positions(mesh, spec) -> list[str]:
    """["N unused positions"] when the writing drops them: a triangle format (glTF, STL) writes the
    faces' vertices only, and the single-index layout is made compacted (ops.index); else []."""
    from ..formats.loss import unused_positions

    if not (spec.triangles or spec.layout == "single" and not _single_indexed(mesh)):
        return []
    n = unused_positions(mesh)
    return [f"{n} unused position{'s' if n > 1 else ''}"] if n else []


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


def material_table(mesh, output: str, embed: bool = False, source=None) -> tuple[list, list[str]]:
    """(one entry (or None: the default colour) per mesh.material_names entry for the glTF writer
    (formats.gltf_materials.gltf_entry), from the mesh's own definitions (a glTF read) and the MTL
    files of mesh.mtllibs (relative to the input `source`, the first of several, inside the
    inputs' trees: meshtool.core.containment); what of those materials
    glTF cannot hold, for the loss listing: ["Ks, Ns, bump of 2 materials"] or []). A texture is
    a path relative to the output's directory (absolute with --embed, which reads it), an image
    the input held itself its bytes; one not found is written as its name."""
    import os

    from ..core.containment import asset_root
    from ..formats.gltf_materials import gltf_entry, unmapped
    from ..obj.mtl import load_libraries, texture_source

    sources = [source] if isinstance(source, (str, os.PathLike)) or source is None else list(source)
    defined = {}
    for library in load_libraries(mesh, sources[0], root=tuple(asset_root(s) for s in sources)):
        if library.library is not None:
            for name, material in library.library.materials.items():
                defined.setdefault(name, (material, library))
    out_dir = os.path.dirname(os.path.abspath(output)) if output not in (None, "-") else os.getcwd()

    def texture(library, t):   # looked up as info and package do (a C:\\ path by its name beside the MTL)
        found, data = texture_source(library, t)
        if data is not None:
            return {"path": t.path, "data": data}
        if found is None:
            return {"path": t.path.replace("\\", "/"), "data": None}
        return {"path": os.path.abspath(found) if embed else os.path.relpath(found, out_dir), "data": None}

    table, dropped, n = [], {}, 0
    for name in mesh.material_names:
        if name not in defined:
            table.append(None)
            continue
        material, library = defined[name]
        table.append(gltf_entry(material, lambda t, library=library: texture(library, t)))
        keys = unmapped(material)
        dropped.update(dict.fromkeys(keys))
        n += bool(keys)
    return table, ([f"{', '.join(dropped)} of {n} material{'s' if n > 1 else ''}"] if dropped else [])
