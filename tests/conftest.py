"""Shared test fixtures: paths to the data/ meshes and a CLI runner."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"


@pytest.fixture
def data():
    return DATA


def run_meshtool(*args, input: bytes | None = None, check=False):
    """Run the installed `meshtool` console script as a user would: (returncode, stdout, stderr)."""
    exe = Path(sys.executable).with_name("meshtool")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]
    proc = subprocess.run(cmd + [str(a) for a in args], input=input if input is not None else b"",
                          capture_output=True, env={**os.environ, "COLUMNS": "100"})
    if check and proc.returncode != 0:
        raise AssertionError(f"meshtool {' '.join(map(str, args))} failed ({proc.returncode}):\n"
                             f"{proc.stderr.decode()}")
    return proc.returncode, proc.stdout, proc.stderr.decode()


@pytest.fixture
def meshtool_cli():
    return run_meshtool
