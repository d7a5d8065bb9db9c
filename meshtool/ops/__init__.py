"""The algorithms, one module per job. Ops take arrays or a Mesh and return a Mesh or a dict;
they never parse options, read files or print (warnings go through meshtool.errors.warn)."""

import importlib


def native(name: str, required: bool = True):
    """The compiled module meshtool.ops.<name> (a .pyx beside the op that uses it).

    The package build compiles every .pyx; a source checkout that has not been built yet gets an
    ImportError saying how to build (or None, with required=False, for ops with a numpy fallback).
    """
    try:
        return importlib.import_module(f"{__name__}.{name}")
    except ImportError as exc:
        if not required:
            return None
        raise ImportError(f"{__name__}.{name} is not compiled: run `make build` "
                          "(or pip install -e .)") from exc
