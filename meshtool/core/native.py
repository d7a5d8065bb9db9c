"""The one loader of meshtool's compiled (Cython) modules.

    load("meshtool.ops._earcut")        the module, or an ImportError that says how to build it
    load("...", required=False)         None when it is not compiled (ops with a numpy fallback)

The package build (`pip install -e .`, `make build`) compiles every meshtool/**/*.pyx beside it.
"""

from __future__ import annotations

import importlib


def load(module: str, required: bool = True):
    """The compiled module `module` (a dotted name); see the module docstring."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if not required:
            return None
        raise ImportError(f"{module} is not compiled: run `make build` (or pip install -e .)") from exc
