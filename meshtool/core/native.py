"""The one loader of meshtool's compiled (Cython) modules.

    load("meshtool.ops._earcut")        the module, or an ImportError that says how to build it
    load("...", required=False)         None when it is not compiled (ops with a numpy fallback)
    thread_count()                      how many threads the native kernels may use

The package build (`make install`, `make ext`, `make build`) compiles every meshtool/**/*.pyx beside it.
"""

from __future__ import annotations

import importlib
import os


def load(module: str, required: bool = True):
    """The compiled module `module` (a dotted name); see the module docstring."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if not required:
            return None
        raise ImportError(f"{module} is not compiled: run `make ext` (or make install)") from exc


def thread_count() -> int:
    """How many threads the native kernels (the OBJ reader and writer, uv-check, normals) may use:
    MESHTOOL_THREADS when it is a whole number >= 1 (anything else is ignored), else the CPUs this
    process may run on (os.sched_getaffinity)."""
    value = os.environ.get("MESHTOOL_THREADS", "").strip()
    if value.isdigit() and int(value) >= 1:
        return int(value)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1
