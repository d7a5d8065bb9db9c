"""The one loader of meshtool's compiled (Cython) modules, and the one native/numpy switch.

    BACKENDS                            ("auto", "native", "numpy"): every public function with a
                                        native and a numpy path takes backend= one of these
    backend_module(module, backend)     the compiled module `module` (a dotted name) for `backend`:
                                          "auto"    the module when it is compiled, else None
                                          "native"  the module, or load()'s ImportError
                                          "numpy"   None (the caller runs its numpy path)
                                        anything else: UsageError (a ValueError). The lookup is
                                        cached, so a hot loop may call it; check(module), when
                                        given, runs once, when the module is first loaded (the
                                        Python side asserting the constants the module exports)
    load("meshtool.ops._earcut")        the module, or an ImportError that says how to build it
                                        (for modules without a numpy path)
    load("...", required=False)         None when it is not compiled
    thread_count()                      how many threads the native kernels may use

The package build (`make install`, `make ext`, `make build`) compiles every meshtool/**/*.pyx beside it.
"""

from __future__ import annotations

import importlib
import os

from ..errors import UsageError

BACKENDS = ("auto", "native", "numpy")
_LOADED: dict[str, object] = {}   # dotted name -> the module, or None (not compiled)
_CHECKED: set[str] = set()        # modules whose check has run


def backend_module(module: str, backend: str = "auto", check=None):
    """The compiled module for backend "auto" | "native" | "numpy"; see the module docstring."""
    if backend == "numpy":
        return None
    if backend != "auto" and backend != "native":
        raise UsageError(f"backend must be one of {', '.join(BACKENDS)}, not {backend!r}")
    found = load(module, required=backend == "native")
    if check is not None and found is not None and module not in _CHECKED:
        check(found)
        _CHECKED.add(module)
    return found


def load(module: str, required: bool = True):
    """The compiled module `module` (a dotted name); see the module docstring. Looked up once."""
    try:
        found = _LOADED[module]
    except KeyError:
        found = _LOADED[module] = _import(module)
    if found is None and required:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise ImportError(f"{module} is not compiled: run `make ext` (or make install)") from exc
    return found


def _import(module: str):
    try:
        return importlib.import_module(module)
    except ImportError:
        return None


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
