"""meshtool info IN... [--json]: what each mesh holds, and its topology."""

from __future__ import annotations

import click

from . import common


@click.command("info", epilog="""\b
Examples:
  meshtool info data/cube.obj
  meshtool info data/cube.obj data/sphere.obj --json > report.json
  meshtool triangulate data/mixed.obj | meshtool info
""")
@common.input_argument(multiple=True)
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (an array of them for several inputs).")
@common.global_options()
def command(inputs, as_json):
    """Summarize each INPUT: counts, face degrees, bounding box, names and topology.

    Edges are between positions, so a UV or normal seam is not a boundary.
    """
    from ..ops.info import info

    inputs = inputs or ("-",)
    reports = []
    for path in inputs:
        mesh = common.read_mesh(path)
        with common.stage("analyzing topology"):
            report = {"path": common.source_name(path), **info(mesh)}
        reports.append(report)
    if as_json:
        common.emit_json(reports[0] if len(reports) == 1 else reports)
        return
    click.echo("\n\n".join(format_report(r) for r in reports))


def _num(x) -> str:
    return f"{x:.6g}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def format_report(r: dict) -> str:
    lines = [r["path"]]
    lines.append(f"  positions {r['positions']}, texcoords {r['texcoords']}, normals {r['normals']}"
                 + (", with w" if r["position_w"] else "") + (", with colors" if r["vertex_colors"] else ""))
    degrees = ", ".join(f"{k}-gons {v}" if int(k) > 4 else
                        f"{'triangles' if k == '3' else 'quads'} {v}" for k, v in r["face_degrees"].items())
    lines.append(f"  faces {r['faces']}" + (f" ({degrees})" if degrees else "")
                 + f", corners {r['corners']}, lines {r['lines']}, points {r['points']}")
    ca = r["corner_attributes"]
    if r["corners"]:
        lines.append(f"  corners with texcoords {ca['texcoord']}, with normals {ca['normal']}")
    if r["bbox"] is not None:
        lo, hi = r["bbox"]
        size = " x ".join(_num(b - a) for a, b in zip(lo, hi, strict=True))
        lines.append(f"  bbox [{' '.join(map(_num, lo))}] .. [{' '.join(map(_num, hi))}]  (size {size})")
    for key in ("objects", "groups", "materials", "mtllibs"):
        if r[key]:
            lines.append(f"  {key} ({len(r[key])}): " + ", ".join(r[key][:8])
                         + (", ..." if len(r[key]) > 8 else ""))
    used_s = [s for s in r["smoothing_groups"] if s]
    if used_s:
        lines.append(f"  smoothing groups: {', '.join(map(str, used_s[:12]))}"
                     + (", ..." if len(used_s) > 12 else ""))
    t = r["topology"]
    if r["faces"]:
        lines.append(f"  topology: {_plural(t['edges'], 'edge')}, {t['boundary_edges']} boundary, "
                     f"{t['nonmanifold_edges']} non-manifold, {_plural(t['components'], 'component')}, "
                     f"euler {t['euler']}" + (f", genus {t['genus']}" if t["genus"] is not None else ""))
        state = ["watertight" if t["watertight"] else "open"]
        state.append("consistently oriented" if t["consistently_oriented"] else "inconsistently oriented")
        if t["volume"] is not None:
            state.append(f"volume {_num(t['volume'])}")
        lines.append("            " + ", ".join(state))
    return "\n".join(lines)
