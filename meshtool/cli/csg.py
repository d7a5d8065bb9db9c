"""meshtool csg union|intersection|difference A B [C ...] [-o OUT] [--fix-orientation] [--weld]
[--crosscheck]"""

from __future__ import annotations

import math

import click

from . import common
from .outputs import InputArgument

OPERATIONS = ("union", "intersection", "difference")


@click.command("csg", epilog="""\b
Examples:
  meshtool transform data/sphere.obj --scale 0.8 --translate 0.9,0.9,0.9 -o ball.obj
  meshtool csg difference data/cube.obj ball.obj -o cut.obj --crosscheck
  meshtool csg union data/cube.obj ball.obj --weld -o merged.obj
""")
@click.argument("operation", type=click.Choice(OPERATIONS))
@click.argument("inputs", nargs=-1, required=True, metavar="A B [C]...",
                type=click.Path(allow_dash=True), cls=InputArgument)
@common.input_options()
@common.output_options()
@click.option("--fix-orientation", is_flag=True,
              help="Flip an inside-out input (negative signed volume) instead of rejecting it.")
@click.option("--weld", is_flag=True,
              help="Merge exactly equal positions, texcoords and normals of the result, so the file "
                   "is compact (default: the input's own entries where the surface is uncut, new "
                   "ones along the cut).")
@click.option("--crosscheck", is_flag=True,
              help="Check the result against references: its volume (trimesh) against manifold3d's own "
                   "boolean, the volume identity vol(A|B) + vol(A&B) = vol(A) + vol(B) (manifold3d), "
                   "closedness (trimesh, manifold3d), its positions on the input surfaces and its "
                   "inside/outside (libigl); exit 1 on a deviation.")
@common.global_options()
def command(operation, inputs, output, precision, fix_orientation, weld, crosscheck):
    """Boolean OPERATION of closed meshes A, B, ...; difference is A minus all the others.

    Every input must be a closed, oriented surface by positions (UV and normal seams are fine,
    also a glTF's split seam vertices); polygons are triangulated first. Texture coordinates and
    normals survive (interpolated on the new faces along the cut), and every output face keeps
    the object, group, material and smoothing group of the input face it came from. The output
    is a closed triangle mesh.
    """
    if len(inputs) < 2:
        raise click.UsageError("csg needs at least two inputs (A B [C]...)")
    if sum(p == "-" for p in inputs) > 1:
        raise click.UsageError("standard input ('-') can be only one of the inputs")
    from ..ops.csg import csg

    meshes = [common.read_mesh(p) for p in inputs]
    names = [common.source_name(p) for p in inputs]
    result = csg(operation, meshes, fix_orientation=fix_orientation, sources=names)
    if weld:
        from ..ops.index import convert

        result = convert(result, index="multi", compact=True)
    common.write_mesh(result, output, precision, source=inputs)
    from ..core.geometry import volume_parts, volume_representable, volume_text

    parts = volume_parts(result)
    # JSON has no inf: a volume beyond float64 is null there, with its decimal text beside it
    volume = math.ldexp(*parts) if volume_representable(*parts) else None
    common.record_summary({"operation": operation, "inputs": len(meshes), "triangles": result.n_faces,
                           "positions": len(result.positions), "texcoords": len(result.texcoords),
                           "normals": len(result.normals), "volume": volume,
                           "volume_text": volume_text(*parts, digits=9)})
    common.report(f"csg {operation} of {len(meshes)} meshes: {result.n_faces} triangles, "
                  f"{len(result.positions)} positions, {len(result.texcoords)} texcoords, "
                  f"{len(result.normals)} normals, volume {volume_text(*parts, digits=9)}")
    if crosscheck:
        import warnings

        from ..errors import MeshtoolWarning
        from ..ops.csg import prepare_input
        from ..refs.csg import crosscheck_csg

        with warnings.catch_warnings():  # the csg run has said all there is about the inputs
            warnings.simplefilter("ignore", MeshtoolWarning)
            # the references get the surfaces csg combined: its triangles, turned outward
            tris = [prepare_input(m, s, fix_orientation) for m, s in zip(meshes, names, strict=True)]
        common.crosscheck_end(crosscheck_csg, operation, tris, result)
