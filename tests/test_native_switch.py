"""One native switch (issue 25): meshtool.core.native.backend_module owns backend="auto" | "native" |
"numpy"; no function of meshtool spells it another way (native=, use_native=), and the public
functions that take it refuse an unknown value."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from meshes import box

import meshtool
from meshtool.core.native import BACKENDS, backend_module, load
from meshtool.errors import UsageError

PACKAGE = Path(meshtool.__file__).resolve().parent
MISSING = "meshtool.core._no_such_kernel"


def test_backend_module_gives_the_module_none_or_the_build_hint():
    compiled = load("meshtool.core._geometry")
    assert backend_module("meshtool.core._geometry") is compiled
    assert backend_module("meshtool.core._geometry", "native") is compiled
    assert backend_module("meshtool.core._geometry", "numpy") is None
    assert backend_module(MISSING, "auto") is None and backend_module(MISSING, "numpy") is None
    with pytest.raises(ImportError, match=r"meshtool.core._no_such_kernel is not compiled: run `make ext`"):
        backend_module(MISSING, "native")
    assert load(MISSING, required=False) is None
    with pytest.raises(ImportError, match="is not compiled"):
        load(MISSING)


@pytest.mark.parametrize("backend", ["gpu", "Native", "", None, True])
def test_an_unknown_backend_is_a_usage_error(backend):
    with pytest.raises(UsageError, match="backend must be one of auto, native, numpy, not ") as info:
        backend_module("meshtool.core._geometry", backend)
    assert isinstance(info.value, ValueError) and info.value.exit_code == 2


def test_the_check_of_a_module_runs_once():
    seen = []   # (any importable module stands in for a kernel: no other test checks this one)
    for backend in ("numpy", "auto", "native", "auto"):
        backend_module("meshtool.versions", backend, seen.append)
    assert seen == [load("meshtool.versions")]


def _parameters(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            args = node.args
            for arg in args.posonlyargs + args.args + args.kwonlyargs:
                yield node, arg.arg


def test_no_other_spelling_of_the_switch():
    """No meshtool function takes native= or use_native= (backend= is the one name), and none
    named like the old per-module wrappers (native(), _native(), use_native()) is left."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        where = path.relative_to(PACKAGE.parent)
        found += [f"{where}:{fn.lineno}: {fn.name}({name}=)" for fn, name in _parameters(tree)
                  if name in ("native", "use_native")]
        found += [f"{where}:{node.lineno}: def {node.name}" for node in ast.walk(tree)
                  if isinstance(node, ast.FunctionDef) and node.name in ("native", "_native", "use_native")]
    assert not found, "\n".join(found)
    assert BACKENDS == ("auto", "native", "numpy")


@pytest.mark.parametrize("call", [
    lambda m: meshtool.normals(m, backend="gpu"),
    lambda m: meshtool.info(m, backend="gpu"),
    lambda m: meshtool.lint(m, backend="gpu"),
    lambda m: meshtool.uv_check(m, backend="gpu"),
    lambda m: meshtool.diff(m, m.replace(positions=m.positions * 1.01), backend="gpu"),
], ids=["normals", "info", "lint", "uv_check", "diff"])
def test_public_functions_refuse_an_unknown_backend(call):
    mesh = box(triangles=True)
    mesh = mesh.replace(texcoords=np.zeros((1, 2)), corner_texcoord=np.zeros(mesh.n_corners, np.int64))
    with pytest.raises(UsageError, match="backend must be one of auto, native, numpy, not 'gpu'"):
        call(mesh)
