"""meshtool contour VOLUME --iso C: marching cubes of a 3D array, marching squares of a 2D one."""

from __future__ import annotations

import click

from ..errors import InputError, UsageError
from . import common
from .outputs import InputArgument


@click.command("contour", epilog="""\b
Examples:
  python3 -c "import numpy as n; g = n.mgrid[-1:1:41j, -1:1:41j, -1:1:41j]; n.save('ball.npy', (g**2).sum(0))"
  meshtool contour ball.npy --iso 0.5 --spacing 0.05,0.05,0.05 --origin -1,-1,-1 -o ball.obj
  meshtool contour height.npy --iso 100 -o lines.obj
""")
@click.argument("volume", type=click.Path(allow_dash=True), cls=InputArgument)
@click.option("--iso", type=common.FLOAT, default=0.0, show_default=True,
              help="The iso value; a sample is inside when it is < ISO.")
@click.option("--spacing", metavar="SX,SY[,SZ]",
              callback=common.numbers_callback((2, 3), "expected SX,SY,SZ (or SX,SY)"),
              help="Grid step per axis (default: the file's, or 1).")
@click.option("--origin", metavar="OX,OY[,OZ]",
              callback=common.numbers_callback((2, 3), "expected OX,OY,OZ (or OX,OY)"),
              help="Position of the first sample (default: the file's, or 0).")
@common.output_options()
@click.option("--crosscheck", is_flag=True,
              help="Compare with libigl, scikit-image and VTK flying edges (3D) or scikit-image's "
                   "find_contours (2D); exit 1 on a deviation.")
@common.global_options()
def command(volume, iso, spacing, origin, output, precision, crosscheck):
    """Iso-surface of a 3D array (marching cubes, triangles) or iso-lines of a 2D array (marching
    squares, OBJ 'l' polylines).

    VOLUME is a .npy array ('-': read one from standard input), or a .vti/.vtk image (read with
    pyvista). Sample [i, j, k] sits at ORIGIN + (i, j, k) * SPACING. Triangles face toward values
    >= ISO; lines have the inside (values < ISO) on their left, and closed loops end at their
    first vertex. (For a mask or density, where large values are inside, the faces point inward:
    negate the array to turn them around.)
    """
    from ..files.volume import read_volume
    from ..ops.marching import closed_lines, marching_cubes, marching_squares

    if volume == "-":
        common.require_stdin()
    with common.stage(f"reading {common.source_name(volume)}"):
        array, file_spacing, file_origin = read_volume(volume)
    ndim = array.ndim
    if ndim not in (2, 3):
        raise InputError(f"the array has {ndim} dimension(s); 2 (marching squares) or 3 (marching cubes) "
                         "are needed", volume)
    spacing = spacing or file_spacing or [1.0] * ndim
    origin = origin or file_origin or [0.0] * ndim
    if ndim == 3 and (len(spacing) != 3 or len(origin) != 3):
        raise click.UsageError("a 3D volume needs --spacing and --origin with 3 numbers")
    try:
        if ndim == 3:
            with common.stage("marching cubes"):
                mesh = marching_cubes(array, iso, spacing, origin)
            summary = f"contour: {array.shape[0]}x{array.shape[1]}x{array.shape[2]} volume, " \
                      f"{len(mesh.positions)} vertices, {mesh.n_faces} triangles"
        else:
            mesh = marching_squares(array, iso, spacing, origin)
            summary = f"contour: {array.shape[0]}x{array.shape[1]} image, {mesh.n_lines} lines " \
                      f"({closed_lines(mesh)} closed), {len(mesh.positions)} vertices"
    except InputError as exc:
        raise exc.located(common.source_name(volume)) from None
    except UsageError as exc:
        from_file = {"spacing": spacing is file_spacing, "origin": origin is file_origin}
        if from_file.get(str(exc).split()[0], False):   # the file's own grid is bad input, not an option
            raise InputError(str(exc), common.source_name(volume)) from None
        raise
    common.write_mesh(mesh, output, precision)
    common.report(summary, {"shape": list(array.shape), "vertices": len(mesh.positions),
                            "faces": mesh.n_faces, "lines": mesh.n_lines})
    if crosscheck:
        import numpy as np

        from ..refs import marching as refs

        check = refs.crosscheck_marching if ndim == 3 else refs.crosscheck_squares
        common.crosscheck_end(check, np.asarray(array, dtype=np.float64), iso, spacing, origin, mesh)
