"""OBJ writer. TEMPORARY: delegates to the reference writer until the native one lands."""

from __future__ import annotations

import os

from ..mesh import Mesh
from .reference import format_obj_reference


def format_obj(mesh: Mesh, precision: int | None = None) -> bytes:
    return format_obj_reference(mesh)


def write_obj(mesh: Mesh, target, precision: int | None = None) -> None:
    data = format_obj(mesh, precision)
    if isinstance(target, (str, os.PathLike)):
        from ..cli.common import write_bytes

        write_bytes(data, os.fspath(target))
    else:
        target.write(data)
