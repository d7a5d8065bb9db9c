"""meshtool uv-check IN... : UV checks for asset pipelines and CI (exit 0 pass, 1 fail, 3 bad input)."""

from __future__ import annotations

import os

import click

from ..errors import InputError
from . import common
from .outputs import OutputOption, declare

CHECK_NAMES = ("missing", "out_of_range", "degenerate", "flipped", "overlap", "seams", "islands",
               "stretch", "padding")


def _names(ctx, param, values):
    """--warn/--fail NAME, repeatable and comma-separated."""
    out = []
    for value in values:
        for name in value.replace(" ", "").split(","):
            if not name:
                continue
            name = name.replace("-", "_")
            if name not in CHECK_NAMES:
                raise click.BadParameter(f"unknown check {name!r} (have: {', '.join(CHECK_NAMES)})")
            out.append(name)
    return tuple(out)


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
@click.option("--warn", "warn", multiple=True, callback=_names, metavar="NAME[,NAME]",
              help="Checks that only warn, besides seams and islands (which warn by default).")
@click.option("--fail", "fail", multiple=True, callback=_names, metavar="NAME[,NAME]",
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
def command(inputs, as_json, resolution, padding, udim, max_stretch, warn, fail, degenerate_tolerance,
            seam_tolerance, range_tolerance, min_coverage, max_density_spread, max_listed, plot,
            crosscheck):
    """Check the texture coordinates of each INPUT: missing, out of range, degenerate, flipped and
    overlapping faces, seams, islands, stretch, and (with --resolution) padding between islands.

    Exit status 0 when every check that fails (not only warns) passes, 1 otherwise, 3 when an
    input cannot be read. Faces of any degree; every count is per original face.
    """
    from ..ops.uv import DEFAULT_WARN, analyze_uv

    inputs = inputs or ("-",)
    options = {"resolution": resolution, "padding": padding, "udim": udim, "max_stretch": max_stretch,
               "warn": [*DEFAULT_WARN, *warn], "fail": list(fail),
               "degenerate_tolerance": degenerate_tolerance, "seam_tolerance": seam_tolerance,
               "range_tolerance": range_tolerance, "min_coverage": min_coverage,
               "max_density_spread": max_density_spread, "max_listed": max_listed}
    reports = []
    exit_code = 0
    plot_paths = _plot_paths(plot, inputs)
    for plot_path in plot_paths or ():
        common.check_extra_output(plot_path, "--plot", ".png", inputs)
    for index, path in enumerate(inputs):
        name = common.source_name(path)
        try:
            mesh = common.read_mesh(path)
        except InputError as exc:
            click.echo(f"meshtool: error: {exc}", err=True)
            reports.append({"path": name, "error": str(exc)})
            exit_code = 3
            continue
        analysis = analyze_uv(mesh, path=name, **options)
        report = analysis.report
        if not report["ok"]:
            exit_code = max(exit_code, 1)
        if crosscheck:
            from ..refs.uv import crosscheck_uv

            results = crosscheck_uv(mesh, analysis)
            report["crosscheck"] = results
            if common.print_crosscheck(results):
                exit_code = max(exit_code, 1)
        if plot_paths:
            from ..ops.uv.plot import render_png

            common.write_bytes(render_png(mesh, analysis, title=os.path.basename(name)), plot_paths[index])
        reports.append(report)
    common.record_summary(reports[0] if len(reports) == 1 else reports)
    if as_json:
        common.emit_json(reports[0] if len(reports) == 1 else reports)
    elif not common.quiet():
        text = [format_report(r) for r in reports if "error" not in r]
        if text:
            common.echo("\n\n".join(text))
    if exit_code:
        raise click.exceptions.Exit(exit_code)


def _plot_paths(plot, inputs):
    if plot is None:
        return None
    common.check_extra_output(plot, "--plot", ".png", inputs)
    if len(inputs) == 1:
        return [plot]
    root, ext = os.path.splitext(plot)
    out, seen = [], set()
    for i, path in enumerate(inputs):
        stem = "stdin" if path in (None, "-") else os.path.splitext(os.path.basename(path))[0]
        if stem in seen:
            stem = f"{stem}-{i + 1}"
        seen.add(stem)
        out.append(f"{root}-{stem}{ext}")
        declare(out[-1], "--plot", "png", strict=True)
    return out


def _g(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def format_report(r: dict) -> str:
    c = r["checks"]
    verdict = "ok" if r["ok"] else "FAIL"
    lines = [f"{r['path']}: {_plural(r['faces'], 'face')}, {_plural(c['islands']['count'], 'island')}: "
             f"{verdict}"]

    def row(name, text):
        check = c[name]
        status = "ok" if check["ok"] else ("warn" if check["severity"] == "warning" else "FAIL")
        lines.append(f"  {name:<13} {status:<5} {text}")

    m = c["missing"]
    row("missing", f"{_plural(m['count'], 'face')} without texcoords"
        + (f" ({m['partial']} on some corners only)" if m["partial"] else ""))
    o = c["out_of_range"]
    if o["udim"]:
        tiles = ", ".join(map(str, o["tiles"][:8])) + (", ..." if len(o["tiles"]) > 8 else "")
        row("out_of_range", f"{_plural(o['count'], 'face')} straddling a tile or outside UDIM "
            f"(tiles {tiles or 'none'})")
    else:
        bounds = ""
        if o["bounds"] is not None:
            (u0, v0), (u1, v1) = o["bounds"]
            bounds = f" (u {_g(u0)}..{_g(u1)}, v {_g(v0)}..{_g(v1)})"
        row("out_of_range", f"{_plural(o['count'], 'face')} outside [0, 1]{bounds}")
    d = c["degenerate"]
    row("degenerate", f"{_plural(d['count'], 'face')} with zero UV area"
        + (f" ({d['zero_3d']} with zero 3D area, not counted)" if d["zero_3d"] else ""))
    f = c["flipped"]
    row("flipped", f"{_plural(f['count'], 'face')}; {_plural(f['mirrored_islands'], 'mirrored island')}"
        + (f" ({_plural(f['mirrored_faces'], 'face')})" if f["mirrored_islands"] else ""))
    ov = c["overlap"]
    where = f" ({ov['within_island']} within islands, {ov['between_islands']} between)" if ov["count"] else ""
    row("overlap", f"{_plural(ov['count'], 'face pair')}, area {_g(ov['area'])}{where}")
    s = c["seams"]
    row("seams", f"{_plural(s['count'], 'edge')}, 3D length {_g(s['length_3d'])}, {s['mismatched']} "
        f"with UV lengths differing > {s['tolerance']:.3g}")
    i = c["islands"]
    row("islands", f"{_plural(i['count'], 'island')}, coverage {100 * i['coverage']:.1f}%"
        + (" (mean of tiles)" if "tile_coverage" in i else " of the unit square"))
    st = c["stretch"]
    row("stretch", f"{_plural(st['count'], 'face')} above {st['max_stretch']:g}; max {_g(st['max'])}, "
        f"mean {_g(st['mean'])}, p95 {_g(st['p95'])} (angle p95 {_g(st['angle']['p95'])}, "
        f"area p95 {_g(st['area']['p95'])})")
    if "padding" in c:
        p = c["padding"]
        td = p["texel_density"]
        gap = "n/a (one island)" if p["min_gap_px"] is None else f"{p['min_gap_px']:.3g} px"
        row("padding", f"min gap {gap}, {_plural(p['count'], 'island pair')} closer than "
            f"{p['padding_px']:g} px at {p['resolution']:g} px; texel density {_g(td['min'])}.."
            f"{_g(td['max'])} px/unit (spread {_g(td['spread'])})")
    return "\n".join(lines)
