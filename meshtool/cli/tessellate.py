"""meshtool tessellate IN [-o OUT] [--tolerance D | --steps N] [--crosscheck]: free-form curves
and surfaces as polylines and triangles."""

from __future__ import annotations

import click

from . import common


@click.command("tessellate", epilog="""\b
Examples:
  meshtool tessellate data/freeform/teapot.obj --tolerance 0.001 -o teapot.obj
  meshtool tessellate data/freeform/nurbs_circle.obj --steps 16 -o circle.obj
  meshtool tessellate data/freeform/trimmed_surface.obj --crosscheck -o trimmed.obj
""")
@common.input_argument()
@common.output_options()
@click.option("--tolerance", type=click.FloatRange(min=0, min_open=True), metavar="D",
              help="Largest distance of the true curve or surface from the polylines and "
                   "triangles (adaptive), for elements without a ctech/stech of their own.")
@click.option("--steps", type=click.IntRange(min=1), metavar="N",
              help="Without --tolerance: N intervals per polynomial span (default 8).")
@click.option("--crosscheck", is_flag=True,
              help="Evaluate every B-spline and Bezier curve and surface with geomdl and "
                   "scipy.interpolate too (points and first derivatives); exit 1 if a relative "
                   "deviation exceeds 1e-12.")
@common.global_options()
def command(input, output, precision, tolerance, steps, crosscheck):
    """Turn the free-form curves (curv) into polylines and the surfaces (surf, and the old bzp,
    bsp, cdp patches) into triangles with texture coordinates and analytic normals.

    The resolution is the element's own ctech/stech when the file gives one, else --tolerance,
    else --steps. Trimming loops (trim, hole) cut the surfaces; neighbouring patches that share a
    side get the same points along it, so a closed patch set welds closed. Polygons, lines,
    points, names and materials pass through unchanged.
    """
    from ..errors import InputError
    from ..ops.tessellate import evaluate, tessellate

    mesh = common.read_mesh(input)
    try:
        with common.stage("tessellating"):
            result, summary = tessellate(mesh, tolerance=tolerance, steps=steps)
    except InputError as exc:   # an element the op located by its line: name the file too
        raise (exc.located(common.source_name(input)) if exc.source is None else exc) from None
    common.write_mesh(result, output, precision, source=input)
    dropped = summary["degenerate_dropped"]
    common.report(f"tessellate: {summary['curves']} curves -> {summary['line_segments']} segments, "
                  f"{summary['surfaces']} surfaces ({summary['trimmed']} trimmed) -> "
                  f"{summary['triangles']} triangles" + (f" ({dropped} zero-area dropped)"
                                                         if dropped else ""),
                  {k: v for k, v in summary.items() if k != "grids"})
    if crosscheck:
        from ..refs.freeform import crosscheck_freeform

        common.crosscheck_end(crosscheck_freeform, mesh,
                              lambda e, u, v=None: evaluate(mesh, e, u, v))
