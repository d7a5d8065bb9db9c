"""Reading the volume `meshtool contour` takes (meshtool.files: the one door to the file system): a
.npy array (also on standard input) or an image pyvista reads (.vti, .vtk). Bad files are
InputErrors (exit 3) naming the file."""

from __future__ import annotations

import sys

from ..errors import InputError
from .reading import check_input_path


def read_volume(path: str):
    """(array, spacing or None, origin or None) from a .npy file ('-': standard input) or an image
    pyvista reads (.vti, .vtk)."""
    import io

    import numpy as np

    name = path.lower()
    if path != "-":
        check_input_path(path)   # missing or a directory: exit 3, whatever the extension
    if path == "-" or name.endswith(".npy"):
        where = "<stdin>" if path == "-" else path
        try:
            if path == "-":
                data = sys.stdin.buffer.read()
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
