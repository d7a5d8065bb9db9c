"""Helpers the output-safety tests share (test_outputs.py, test_batch_plan.py): a fingerprint of
every file in a directory, to prove a refused command changed nothing, and a CLI run from a
working directory (relative paths as a user types them).

    tree_hashes(root) -> {path: sha256 | "link:" + target}   every file under root
    run_in(cwd, *args) -> (returncode, stdout, stderr)        conftest.run_meshtool, run from cwd
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from conftest import run_meshtool


def tree_hashes(root) -> dict[str, str]:
    """Every file under root (symlinks as their target text) -> its sha256."""
    out = {}
    for path in sorted(Path(root).rglob("*")):
        if path.is_symlink():
            out[str(path)] = "link:" + os.readlink(path)
        elif path.is_file():
            out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def run_in(cwd, *args):
    """run_meshtool(*args) with cwd as the working directory (restored afterwards)."""
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return run_meshtool(*args)
    finally:
        os.chdir(old)
