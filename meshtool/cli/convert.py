"""meshtool convert IN [-o OUT] [--index multi|single|soup] [--weld ...] [--compact] [--crosscheck]"""

from __future__ import annotations

import click

from . import common


@click.command("convert", epilog="""\b
Examples:
  meshtool convert data/mixed.obj --compact -o compact.obj
  meshtool convert data/cube.obj --index soup -o soup.obj
  meshtool convert soup.obj --weld --crosscheck -o welded.obj
  meshtool convert data/sphere.obj --index single -o gpu.obj
""")
@common.input_argument()
@common.output_options()
@click.option("--index", "layout", type=click.Choice(["multi", "single", "soup"]), default=None,
              help="Layout to convert to: multi (OBJ's own: each attribute deduplicated on its own), "
                   "single (one vertex per distinct position/texcoord/normal tuple, GPU style), "
                   "soup (every corner its own vertex). Default: keep the layout.")
@click.option("--weld", is_flag=True,
              help="Merge positions, texcoords and normals within the tolerances (default: exact "
                   "duplicates only). Gives the multi layout unless --index single.")
@click.option("--tolerance", type=click.FloatRange(min=0), default=0.0, metavar="T", show_default=True,
              help="With --weld: merge positions at distance <= T.")
@click.option("--uv-tolerance", type=click.FloatRange(min=0), default=0.0, metavar="T", show_default=True,
              help="With --weld: merge texcoords at distance <= T.")
@click.option("--normal-tolerance", type=click.FloatRange(min=0, max=180), default=0.0, metavar="DEG",
              show_default=True, help="With --weld: merge normals whose directions differ by <= DEG degrees.")
@click.option("--compact", is_flag=True, help="Drop positions, texcoords and normals that nothing uses.")
@click.option("--crosscheck", is_flag=True,
              help="Compare merged counts with libigl's remove_duplicate_vertices and trimesh's "
                   "merge_vertices on the same input; exit 1 on a mismatch.")
@common.global_options()
def command(input, output, precision, layout, weld, tolerance, uv_tolerance, normal_tolerance, compact,
            crosscheck):
    """Convert INPUT between indexed layouts, weld near-duplicates, drop unused vertices.

    With no options this reads and writes the file unchanged (the I/O path alone).
    Face order, polygons, objects, groups, materials, smoothing groups, lines and points are kept.
    """
    if layout == "soup" and weld:
        raise click.UsageError("--weld merges vertices and --index soup separates them: choose one")
    if not weld and (tolerance or uv_tolerance or normal_tolerance):
        raise click.UsageError("--tolerance, --uv-tolerance and --normal-tolerance need --weld")
    mesh = common.read_mesh(input)
    if layout is None and not weld and not compact and not crosscheck:
        common.write_mesh(mesh, output, precision, source=input)
        common.record_summary({"unchanged": True, "faces": mesh.n_faces, "positions": len(mesh.positions)})
        return
    from ..ops.index import convert_with_report

    result, summary = convert_with_report(mesh, index=layout, weld=weld, tolerance=tolerance,
                                          uv_tolerance=uv_tolerance, normal_tolerance=normal_tolerance,
                                          compact=compact)
    common.write_mesh(result, output, precision, source=input)
    common.record_summary(summary)
    for line in format_summary(summary):
        common.report(line)
    if crosscheck:
        # the written mesh itself is comparable when it is the exact multi layout of the input
        written = result if (layout in (None, "multi") and (weld or layout == "multi")
                             and not tolerance and not compact) else None
        from ..refs.index import crosscheck_convert

        # with a tolerance, the welded positions are compared with the reference's greedy clusters
        welded = result if (weld and tolerance and layout in (None, "multi") and not compact) else None
        common.crosscheck_end(crosscheck_convert, mesh, tolerance if weld else 0.0, written, welded=welded)


def format_summary(summary: dict) -> list[str]:
    """`positions 35947 -> 34834, 1113 merged` lines, one per attribute that changed."""
    lines = []
    for name in ("positions", "texcoords", "normals"):
        s = summary[name]
        if s["before"] == s["after"] and not s["merged"] and not s["unused_dropped"]:
            continue
        parts = [f"{name} {s['before']} -> {s['after']}"]
        if s["merged"]:
            parts.append(f"{s['merged']} merged")
        if s["unused_dropped"]:
            parts.append(f"{s['unused_dropped']} unused dropped")
        if summary["layout"] in ("single", "soup") and s["after"] > s["before"] - s["merged"] \
                - s["unused_dropped"]:
            parts.append(f"{summary['layout']} layout")
        lines.append(", ".join(parts))
    if not lines and not (summary["faces_dropped"] or summary["lines_dropped"]
                          or summary["corners_removed"]):  # those have their warning
        lines.append("convert: nothing changed")
    return lines
