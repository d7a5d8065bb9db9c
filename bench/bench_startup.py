"""Start-up: `meshtool info` on a small mesh, as a user runs it (target: under 0.35 s wall),
and which heavy modules importing meshtool pulls in (target: none)."""

import subprocess
import sys
from pathlib import Path

from .common import best_of

ROOT = Path(__file__).resolve().parent.parent


def run(report):
    exe = Path(sys.executable).with_name("meshtool")
    cube = ROOT / "data" / "cube.obj"
    t, _ = best_of(lambda: subprocess.run([str(exe), "info", str(cube)], check=True, capture_output=True), 7)
    report.row("meshtool info data/cube.obj (wall, best of 7)", t, "target < 0.35 s")
    t, _ = best_of(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True), 7)
    report.row("python -c pass (interpreter alone)", t)
    code = ("import sys, meshtool, meshtool.cli.info; print(','.join(m for m in ('vtk', 'pyvista', 'igl', "
            "'trimesh', 'manifold3d', 'skimage', 'matplotlib') if m in sys.modules) or 'none')")
    heavy = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip()
    report.line(f"heavy modules imported by `import meshtool`: {heavy}")
