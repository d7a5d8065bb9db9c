"""meshtool normals IN [-o OUT]: weighted normal estimation with split normals at sharp edges."""

from __future__ import annotations

import click

from . import common


@click.command("normals", epilog="""\b
Examples:
  meshtool normals data/cube.obj --crease 30 -o hard.obj
  meshtool normals data/sphere.obj --weight area --mode vertex -o smooth.obj
  meshtool triangulate data/mixed.obj | meshtool normals --crease 40 --crosscheck -o out.obj
""")
@common.input_argument()
@common.output_options()
@click.option("--weight", type=click.Choice(["uniform", "area", "angle"]), default="angle",
              show_default=True,
              help="How much each incident face counts at a corner: 1, its area, or its interior "
                   "(wedge) angle there.")
@click.option("--crease", type=click.FloatRange(0, 180), default=180.0, show_default=True,
              metavar="DEG",
              help="An edge is sharp when its two face normals differ by more than DEG degrees "
                   "(180: never by angle).")
@click.option("--smoothing-groups/--no-smoothing-groups", default=True, show_default=True,
              help="Honor the file's `s` groups: faces of different groups meet at a sharp edge, "
                   "an `s off` face is flat. When no face has a group (no `s` at all, or `s off` "
                   "everywhere: OBJ cannot tell these apart) all faces are one smooth group.")
@click.option("--mode", type=click.Choice(["corner", "vertex", "face"]), default="corner",
              show_default=True,
              help="corner: split normals, one per fan of faces between sharp edges; vertex: one per "
                   "position; face: one per face (flat shading).")
@click.option("--keep", is_flag=True,
              help="Leave corners that already have a normal alone; fill only the missing ones.")
@click.option("--crosscheck", is_flag=True,
              help="Compare with libigl per_vertex_normals (each weighting, triangle meshes) and "
                   "VTK's split normals (pyvista compute_normals); exit 1 on a deviation.")
@common.global_options()
def command(input, output, precision, weight, crease, smoothing_groups, mode, keep, crosscheck):
    """Estimate normals for INPUT and write every corner's normal (vn) to OUTPUT.

    Face normals by Newell's method (any polygon); a vertex normal is the normalized weighted sum
    of its faces' normals. In corner mode the faces around a vertex are split into fans at sharp
    edges (dihedral angle above --crease, boundary, non-manifold, smoothing group change) and each
    fan gets its own normal. Positions, texcoords, faces and everything else are kept exactly.
    """
    from ..ops.normals import WEIGHTS, corner_normals, normals_with_report, vertex_normals

    mesh = common.read_mesh(input)
    result, report = normals_with_report(mesh, weight=weight, crease=crease,
                                         smoothing_groups=smoothing_groups, mode=mode, keep=keep)
    common.write_mesh(result, output, precision, source=input)
    common.report(_summary(report), report)
    if crosscheck:
        from ..refs.normals import crosscheck_normals

        # what the references are compared with: meshtool's own, computed here (refs never call ops)
        ours = {"split": corner_normals(mesh, "uniform", crease, smoothing_groups=False)}
        if mesh.is_triangle_mesh():
            ours["vertex"] = {w: vertex_normals(mesh, w) for w in WEIGHTS}
        common.crosscheck_end(crosscheck_normals, mesh, result, ours, weight, crease, smoothing_groups,
                              mode, keep)


def _summary(r: dict) -> str:
    text = (f"normals: {r['corners_set']} of {r['corners']} corners set, {r['normals']} distinct "
            f"normals (mode {r['mode']}, {r['weight']} weights")
    if r["mode"] == "corner":
        text += f", crease {r['crease']:g} degrees"
        text += ", smoothing groups" if r["smoothing_groups"] else ""
        text += f"): {r['fans']} fans, {r['sharp_edges']} sharp, {r['boundary_edges']} boundary, " \
                f"{r['nonmanifold_edges']} non-manifold edges"
    else:
        text += ")"
    if r["degenerate_faces"]:
        text += f"; {r['degenerate_faces']} degenerate faces contribute nothing"
    if r.get("cancelled"):
        text += f"; {r['cancelled']} cancelled sums took their largest face's normal"
    return text
