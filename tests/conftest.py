"""Shared test fixtures: paths to the data/ meshes and a CLI runner."""

import os
import stat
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


# The machine's devices a test could destroy by renaming a file over them (CI runs as root). The
# tests never write outside their temporary directories; this proves it at the end of every run.
GUARDED_DEVICES = ("/dev/null", "/dev/full", "/dev/zero")


def _char_devices() -> set[str]:
    found = set()
    for path in GUARDED_DEVICES:
        try:
            if stat.S_ISCHR(os.lstat(path).st_mode):
                found.add(path)
        except OSError:
            pass
    return found


def pytest_sessionstart(session):
    session.config._meshtool_devices = _char_devices() | {"/dev/null"}


def pytest_sessionfinish(session, exitstatus):
    """Fail the run if a device that was a character device (/dev/null always) is not one now."""
    before = getattr(session.config, "_meshtool_devices", {"/dev/null"})
    broken = sorted(before - _char_devices())
    if broken:
        pytest.exit(f"the test run replaced {', '.join(broken)} (no longer a character device); "
                    "restore it (e.g. rm -f /dev/null && mknod -m 666 /dev/null c 1 3) and find "
                    "the test that wrote outside tmp_path", returncode=1)
