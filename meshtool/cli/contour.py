"""meshtool contour VOLUME --iso C: marching cubes of a 3D array, marching squares of a 2D one."""

from __future__ import annotations

import click

from ..errors import InputError, UsageError
from . import common
from .outputs import InputArgument


def read_volume(path: str):
    """(array, spacing or None, origin or None) from a .npy file ('-': standard input) or an image
    pyvista reads (.vti, .vtk)."""
    import io

    import numpy as np

    name = path.lower()
    if path != "-":
        common.check_input_path(path)   # missing or a directory: exit 3, whatever the extension
    if path == "-" or name.endswith(".npy"):
        where = common.source_name(path)
        try:
            if path == "-":
                data = common.read_input_bytes("-")
                head, source = data[:6], io.BytesIO(data)
            else:
                with open(path, "rb") as fh:
                    head = fh.read(6)
                source = path
            if head != b"\x93NUMPY":
                raise InputError("not a .npy file (it does not start with the NUMPY magic bytes)", where)
            array = np.load(source, allow_pickle=False)
        except FileNotFoundError:
            raise InputError("no such file", where) from None
        except IsADirectoryError:
            raise InputError("is a directory", where) from None
        except (ValueError, OSError, EOFError) as exc:
            raise InputError(f"not a readable .npy array: {exc}", where) from None
        return array, None, None
    if name.endswith((".vti", ".vtk")):
        import pyvista as pv
        from vtkmodules.vtkCommonCore import vtkObject

        # VTK reports a bad file on stderr by itself; meshtool says it once, below
        vtkObject.GlobalWarningDisplayOff()
        try:
            with pv.vtk_verbosity("off"):
                data = pv.read(path)
        except Exception as exc:  # VTK's readers raise many kinds of errors for a bad file
            raise InputError(f"pyvista cannot read it: {exc}", path) from None
        if not isinstance(data, pv.ImageData):
            raise InputError(f"not an image (regular grid) but a {type(data).__name__}", path)
        if min(data.dimensions) < 1 or data.n_points == 0:
            raise InputError("not a readable image (no points)", path)
        scalars = data.active_scalars
        if scalars is None:
            names = list(data.point_data.keys())
            if not names:
                raise InputError("the image has no point data", path)
            scalars = data.point_data[names[0]]
        if scalars.ndim != 1:
            raise InputError(f"the image's point data has {scalars.shape[1]} components, 1 needed", path)
        dims = tuple(int(d) for d in data.dimensions)
        array = np.asarray(scalars).reshape(dims, order="F")   # VTK: x fastest
        spacing, origin = list(data.spacing), list(data.origin)
        keep = [d for d in range(3) if dims[d] > 1]
        if len(keep) == 2:   # a 2D image in some plane
            array = array.reshape([dims[d] for d in keep])
            spacing = [spacing[d] for d in keep]
            origin = [origin[d] for d in keep]
        return array, spacing, origin
    raise InputError("unknown volume format (expected .npy, .vti or .vtk)", path)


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
    import numpy as np

    from ..ops.marching import marching_cubes, marching_squares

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
            closed = int(np.count_nonzero(
                mesh.line_position[mesh.line_start[1:] - 1] == mesh.line_position[mesh.line_start[:-1]]))
            summary = f"contour: {array.shape[0]}x{array.shape[1]} image, {mesh.n_lines} lines " \
                      f"({closed} closed), {len(mesh.positions)} vertices"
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
        from ..refs import marching as refs

        values = np.asarray(array, dtype=np.float64)
        check = refs.crosscheck_marching if ndim == 3 else refs.crosscheck_squares
        with common.stage("crosschecking"):
            results = check(values, iso, spacing, origin, mesh)
        click.get_current_context().exit(common.print_crosscheck(results))
