"""meshtool uv-check IN... : UV checks for asset pipelines and CI (exit 0 pass, 1 fail, 3 bad input)."""

from __future__ import annotations

import os

import click

from . import common
from .outputs import OutputOption, per_input_outputs
from .params import names_callback
from .uv_report import format_report

CHECK_NAMES = ("missing", "out_of_range", "degenerate", "flipped", "overlap", "seams", "islands",
               "stretch", "padding")
_checks = names_callback(CHECK_NAMES)   # --warn/--fail NAME, repeatable and comma-separated


@click.command("uv-check", epilog="""\b
Examples:
  meshtool uv-check data/sphere.obj
  meshtool uv-check data/mixed.obj --json --max-listed 5  # exit 1: 3 faces without texcoords
  meshtool uv-check model.obj --resolution 2048 --warn overlap --plot uv.png
""")
@common.input_argument(multiple=True)
@click.option("--json", "as_json", is_flag=True,
              help="Print the report as JSON (one object, or an array for several inputs).")
@click.option("--resolution", type=click.IntRange(min=1), default=None, metavar="PX",
              help="Texture size in pixels: enables the padding check and texel densities.")
@click.option("--padding", type=click.FloatRange(min=0), default=4.0, show_default=True, metavar="PX",
              help="Smallest allowed gap between islands, in pixels (with --resolution).")
@click.option("--udim", is_flag=True,
              help="UVs span UDIM tiles: check that no face straddles a tile instead of [0, 1].")
@click.option("--max-stretch", type=click.FloatRange(min=1), default=4.0, show_default=True, metavar="S",
              help="Fail faces whose UV map stretches or squashes some direction by more than S "
                   "(relative to their island's texel density; 1 = none).")
@click.option("--warn", "warn", multiple=True, callback=_checks, metavar="NAME[,NAME]",
              help="Checks that only warn, besides seams and islands (which warn by default).")
@click.option("--fail", "fail", multiple=True, callback=_checks, metavar="NAME[,NAME]",
              help="Checks that fail, even if they would only warn (e.g. --fail seams).")
@click.option("--degenerate-tolerance", type=click.FloatRange(min=0), default=1e-6, show_default=True,
              help="UV/3D area ratio, relative to the face's island, at or below which a face is "
                   "degenerate.")
@click.option("--seam-tolerance", type=click.FloatRange(min=0), default=0.01, show_default=True,
              help="Relative UV length difference across a seam edge that counts as a mismatch.")
@click.option("--range-tolerance", type=click.FloatRange(min=0), default=1e-6, show_default=True,
              help="How far outside [0, 1] (or its UDIM tile) a texcoord may be.")
@click.option("--min-coverage", type=click.FloatRange(0, 1), default=0.0, show_default=True,
              help="Fail the islands check below this fraction of the unit square covered by the "
                   "union of the UV faces (with --udim: the mean over the tiles used).")
@click.option("--max-density-spread", type=click.FloatRange(min=1), default=None,
              help="Fail padding when max/min texel density over islands exceeds this.")
@click.option("--max-listed", type=click.IntRange(min=0), default=100, show_default=True,
              help="How many faces / pairs each check lists in --json.")
@click.option("--plot", "plot", type=click.Path(), default=None, metavar="OUT.png", cls=OutputOption,
              content="png", strict=True,
              help="Draw the UV layout with the problems coloured (several inputs: OUT-NAME.png).")
@click.option("--crosscheck", is_flag=True,
              help="Compare flipped/degenerate counts with libigl's doublearea, the overlap area "
                   "with brute-force polygon clipping and the coverage with shapely's union; exit 1 "
                   "on a deviation.")
@common.global_options()
def command(inputs, as_json, warn, fail, plot, crosscheck, **options):
    """Check the texture coordinates of each INPUT: missing, out of range, degenerate, flipped and
    overlapping faces, seams, islands, stretch, and (with --resolution) padding between islands.

    Exit status 0 when every check that fails (not only warns) passes, 1 otherwise, 3 when an
    input cannot be read. Faces of any degree; every count is per original face.
    """
    from ..ops.uv import DEFAULT_WARN, analyze_uv

    inputs = inputs or ("-",)
    plots = iter(per_input_outputs(plot, inputs, "--plot", ".png") or ())
    crosschecks = []

    def one(path, name):
        plot_path = next(plots, None)
        mesh = common.read_mesh(path)
        analysis = analyze_uv(mesh, path=name, warn=[*DEFAULT_WARN, *warn], fail=list(fail), **options)
        if crosscheck:
            from ..refs.uv import crosscheck_uv

            analysis.report["crosscheck"] = crosscheck_uv(mesh, analysis)
            crosschecks.append(common.print_crosscheck(analysis.report["crosscheck"]))
        if plot_path is not None:
            from ..ops.uv.plot import render_png

            common.write_bytes(render_png(mesh, analysis, title=os.path.basename(name)), plot_path)
        return analysis.report

    reports, code = common.each_input(inputs, one, lambda name, error: {"path": name, "error": error})
    if any(not r.get("ok", True) for r in reports) or any(crosschecks):
        code = max(code, 1)
    common.emit_reports(reports, as_json, format_report)
    common.finish(code)
