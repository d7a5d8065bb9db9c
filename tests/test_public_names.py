"""Tests use only public names (issue 25): no test imports a private name or module, from meshtool or
from another test module, or reaches a private attribute of a meshtool module it imported; the
benchmarks (bench/*.py) are held to the same rule.

A name is private when it starts with one underscore (dunders such as __version__ and __future__
are not). What a test shares with other tests lives in a named helper module under tests/
(helpers_*.py, meshes.py, conftest.py) with public names; a seam a test must patch has a public,
documented name in its module.

A compiled kernel that a test checks directly (bounds safety, exported constants) is reached
through its public loader, meshtool.core.native.load / backend_module, by its module name.

The scan is an AST walk of every tests/*.py and bench/*.py:
  import a._b / from a._b import c / from a import _c      meshtool or a test module: refused
  m._name                                                   m bound by an import from meshtool
  monkeypatch.setattr(m, "_name", ...)  (setattr, getattr)  the same, spelled as a string
  monkeypatch.setattr("meshtool.x._y", ...)                 a dotted string target
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
BENCH = TESTS.parent / "bench"
SCANNED = sorted(TESTS.glob("*.py")) + sorted(BENCH.glob("*.py"))
LOCAL_MODULES = {p.stem for p in SCANNED} | {"bench", "fuzz"}
_ATTR_CALLS = {"setattr", "getattr", "delattr", "hasattr"}


def private(name: str) -> bool:
    """One leading underscore, not a dunder (__future__, __version__, __init__)."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _ours(module: str) -> bool:
    """A module of meshtool or of the test suite."""
    root = module.split(".")[0]
    return root == "meshtool" or root in LOCAL_MODULES or root == "tests"


def _private_part(dotted: str) -> str | None:
    return next((part for part in dotted.split(".") if private(part)), None)


def violations(source: str, filename: str = "<test>") -> list[str]:
    """Each use of a private meshtool or test-module name in source, as 'file:line: what'."""
    tree = ast.parse(source, filename)
    found: list[str] = []
    modules: set[str] = set()   # local names bound by an import from meshtool

    def report(node: ast.AST, what: str) -> None:
        found.append(f"{filename}:{node.lineno}: {what}")

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if not _ours(alias.name):
                    continue
                if _private_part(alias.name):
                    report(node, f"import {alias.name}")
                if alias.name.split(".")[0] == "meshtool":
                    modules.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level == 0 and not _ours(module):
                continue
            if _private_part(module):
                report(node, f"from {module} import ...")
            for alias in node.names:
                if private(alias.name):
                    report(node, f"from {module} import {alias.name}")
                elif module.split(".")[0] == "meshtool":
                    modules.add(alias.asname or alias.name)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and private(node.attr):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in modules:
                report(node, f"{ast.unparse(node)}")
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if name not in _ATTR_CALLS:
                continue
            target, key = node.args[0], node.args[1] if len(node.args) > 1 else None
            if isinstance(target, ast.Constant) and isinstance(target.value, str):
                if _ours(target.value) and _private_part(target.value):
                    report(node, f"{name}({target.value!r})")
            elif (isinstance(target, ast.Name) and target.id in modules and isinstance(key, ast.Constant)
                  and isinstance(key.value, str) and private(key.value)):
                report(node, f"{name}({target.id}, {key.value!r})")
    return sorted(found, key=lambda s: int(s.split(":")[1]))


def test_no_test_or_benchmark_uses_a_private_name():
    assert len(SCANNED) > 60
    found = [v for path in SCANNED for v in violations(path.read_text(), f"{path.parent.name}/{path.name}")]
    assert not found, "private names used by tests or benchmarks:\n" + "\n".join(found)


@pytest.mark.parametrize("source, what", [
    ("from meshtool.obj import _native", "from meshtool.obj import _native"),
    ("from meshtool.ops._earcut import split_quads", "from meshtool.ops._earcut import ..."),
    ("import meshtool.obj._native as kernel", "import meshtool.obj._native"),
    ("from test_batch import _batch, records", "from test_batch import _batch"),
    ("from meshtool.ops.lint import rules_attributes\nrules_attributes._normals_against(1)",
     "rules_attributes._normals_against"),
    ("import meshtool.output as output\nx = output._libc", "output._libc"),
    ("import meshtool\nmeshtool.output._swap_in()", "meshtool.output._swap_in"),
    ("from meshtool import output\ndef t(monkeypatch):\n    monkeypatch.setattr(output, '_libc', 1)",
     "setattr(output, '_libc')"),
    ("def t(monkeypatch):\n    monkeypatch.setattr('meshtool.output._libc', 1)",
     "setattr('meshtool.output._libc')"),
    ("from .common import _write_obj_fast", "from common import _write_obj_fast"),
])
def test_the_scan_finds(source, what):
    found = violations(source)
    assert len(found) == 1 and found[0].endswith(what), found


@pytest.mark.parametrize("source", [
    "from __future__ import annotations",
    "import meshtool\nprint(meshtool.__version__, meshtool.read)",
    "from meshtool.obj import read_obj\nfrom _pytest.monkeypatch import MonkeyPatch",
    "from helpers_batch import records",
    "import numpy as np\nx = np._NoValue",          # not ours
    "class A:\n    _x = 1\nA._x",                     # a test's own private
    "from meshtool.output import write_bytes\ndef t(mp):\n    mp.setattr(write_bytes, '__doc__', '')",
])
def test_the_scan_passes(source):
    assert violations(source) == []
