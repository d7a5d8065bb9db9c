"""meshtool triangulate IN [-o OUT] [--quality] [--crosscheck]: ear-cut every polygon into triangles."""

from __future__ import annotations

import click

from . import common


@click.command("triangulate", epilog="""\b
Examples:
  meshtool triangulate data/mixed.obj -o tri.obj
  meshtool triangulate data/mixed.obj --quality --crosscheck -o tri.obj
  meshtool triangulate data/mixed.obj | meshtool normals | meshtool uv-check --warn missing
""")
@common.input_argument()
@common.output_options()
@click.option("--quality", is_flag=True,
              help="Among the ears, cut the one with the largest minimum angle first (slower); "
                   "convex quads take the diagonal with the larger minimum angle.")
@click.option("--crosscheck", is_flag=True,
              help="Compare the triangle areas and orientation of every simple polygon (an even "
                   "sample of 20,000 in bigger meshes) with its shoelace area and with mapbox_earcut, "
                   "manifold3d and pyvista; exit 1 if a deviation exceeds 1e-9.")
@common.global_options()
def command(input, output, precision, quality, crosscheck):
    """Turn every face with more than 3 corners into triangles (triangles stay as they are).

    Each polygon is projected onto the plane of its Newell normal and ear-cut: n corners give
    n - 2 triangles using only its own corners. The triangles of a face take its place in the face
    order and keep its corners' texcoord/normal indices, its object, group, material and smoothing
    group, and its orientation. Lines, points and vertex arrays are unchanged.
    """
    from ..ops.triangulate import triangulate

    mesh = common.read_mesh(input)
    with common.stage("triangulating"):
        result = triangulate(mesh, quality=quality)
    common.write_mesh(result, output, precision, source=input)
    common.report(f"triangulate: {mesh.n_faces} faces -> {result.n_faces} triangles",
                  {"faces": mesh.n_faces, "triangles": result.n_faces})
    if crosscheck:
        from ..refs.triangulate import crosscheck_triangulation

        common.crosscheck_end(crosscheck_triangulation, mesh, result)
