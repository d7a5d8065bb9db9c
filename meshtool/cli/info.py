"""meshtool info IN... [--json]: what each mesh holds, and its topology."""

from __future__ import annotations

import click

from . import common
from .info_report import format_report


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

    The format (the registry's name: obj, glb, ply, ...) is in --json's "format", and after the
    name in the text when it is not OBJ. Edges are between positions, so a UV or normal seam is
    not a boundary. An INPUT that cannot be read is reported (on stderr; in --json as {"path",
    "error"}) and the others still are; the exit status is then 3. MTL files are looked up
    relative to the OBJ (standard input: the current directory), textures relative to their MTL;
    one that is missing or does not parse is reported and is no error.
    """
    from ..files.mtl import load_libraries, texture_entries
    from ..ops.info import info

    def one(path, name):
        # with source lines, so that a non-manifold vertex is named by its line
        mesh, fmt, _ = common.read_mesh_source(path, lines=True)
        libraries = load_libraries(mesh, path)  # missing or broken MTL: reported, not an error
        textures = texture_entries(libraries)   # one outside the asset's tree: an InputError
        with common.stage("analyzing topology"):
            return {"path": name, "format": fmt, **info(mesh, libraries, textures)}

    reports, code = common.each_input(inputs, one, lambda name, error: {"path": name, "error": error})
    common.emit_reports(reports, as_json, format_report)
    common.finish(code)
