"""The layout rules as code: the import contract (pyproject [tool.importlinter]) and module sizes."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

import meshtool

PACKAGE = Path(meshtool.__file__).resolve().parent  # the source tree, or the installed wheel
MAX_MODULE_LINES = 500  # a Python module past this has more than one job: split it


def test_import_contracts_hold():
    """cli -> ops | obj | refs -> core | output -> mesh -> errors; refs never import ops or core;
    nothing below the CLI imports click."""
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.exists():
        exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (it is in the dev extra)")
    proc = subprocess.run([str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "Contracts: 3 kept, 0 broken." in proc.stdout


def test_python_modules_stay_small():
    sizes = {str(p.relative_to(PACKAGE.parent)): len(p.read_text().splitlines())
             for p in PACKAGE.rglob("*.py")}
    assert len(sizes) > 50
    big = {name: n for name, n in sizes.items() if n > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"
