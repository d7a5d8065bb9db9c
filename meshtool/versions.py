"""What ran: meshtool's version and those of the libraries it computes with or checks against.

    versions() -> dict[str, str | None]    distribution name -> installed version (None: missing)
    version_text() -> str                  the lines `meshtool --version` prints

Read from the installed distributions' metadata (importlib.metadata), so nothing heavy is imported:
`meshtool --version` stays as cheap as `meshtool --help`, and a bug report says what ran.
"""

from __future__ import annotations

import platform
import sys
from importlib import metadata

# the engine and kernels' libraries first, then the references of --crosscheck and the tests
LIBRARIES = ("numpy", "scipy", "manifold3d", "libigl", "vtk", "pyvista", "trimesh", "mapbox_earcut",
             "scikit-image", "matplotlib", "click")


def versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for name in ("meshtool", *LIBRARIES):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def version_text() -> str:
    found = versions()
    lines = [f"meshtool {found.pop('meshtool') or 'unknown'} "
             f"(Python {platform.python_version()}, {sys.executable})"]
    lines += [f"  {name} {version or 'not installed'}" for name, version in found.items()]
    return "\n".join(lines)
