"""OBJ reader. TEMPORARY: delegates to the reference reader until the native one lands."""

from __future__ import annotations

import os

from ..mesh import Mesh
from .reference import parse_obj_reference


def parse_obj(data, source: str | None = None) -> Mesh:
    return parse_obj_reference(bytes(data), source)


def read_obj(source) -> Mesh:
    if isinstance(source, (str, os.PathLike)):
        with open(source, "rb") as fh:
            return parse_obj(fh.read(), os.fspath(source))
    if isinstance(source, (bytes, bytearray, memoryview)):
        return parse_obj(source)
    return parse_obj(source.read(), getattr(source, "name", None))
