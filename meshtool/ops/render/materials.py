"""What render takes from MTL files, and its colours by name.

    parse_mtl(data) -> dict name -> Material    each newmtl's Kd and map_Kd file name
    Material(kd, texture_file, texture)         kd (3,) float or None; texture: float64 (h, w, 3)
                                                image in [0, 1] (row 0 at the top), set by the caller
    palette_color(name) -> (3,) float64         a stable colour for a name (the same in every file)
    parse_color(text) -> (3,) float64           'white', '#rrggbb', 'r,g,b' (0..1) for --background
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from ...errors import UsageError

# Okabe-Ito and Tableau colours: distinguishable, also for most colour-blind readers
PALETTE = np.array([
    [0.902, 0.624, 0.000], [0.337, 0.706, 0.914], [0.000, 0.620, 0.451], [0.941, 0.894, 0.259],
    [0.000, 0.447, 0.698], [0.835, 0.369, 0.000], [0.800, 0.475, 0.655], [0.580, 0.404, 0.741],
    [0.549, 0.337, 0.294], [0.737, 0.741, 0.133], [0.090, 0.745, 0.812], [0.839, 0.153, 0.157],
])
NO_NAME = np.array([0.72, 0.74, 0.78])   # faces without a material/group/object
NAMED = {"white": (1, 1, 1), "black": (0, 0, 0), "grey": (0.5, 0.5, 0.5), "gray": (0.5, 0.5, 0.5),
         "red": (1, 0, 0), "green": (0, 0.5, 0), "blue": (0, 0, 1), "yellow": (1, 1, 0)}


@dataclass
class Material:
    kd: np.ndarray | None = None
    texture_file: str | None = None
    texture: np.ndarray | None = None


def parse_mtl(data: bytes) -> dict[str, Material]:
    from ..lint.mtl import texture_name  # (ops.lint is big: only when there is an MTL)

    out: dict[str, Material] = {}
    current = None
    for raw in data.decode("utf-8", "replace").replace("\\\r\n", " ").replace("\\\n", " ").splitlines():
        tokens = raw.split("#", 1)[0].split()
        if not tokens:
            continue
        key = tokens[0]
        if key == "newmtl" and len(tokens) > 1:
            current = out.setdefault(" ".join(tokens[1:]), Material())
        elif current is not None and key == "Kd" and len(tokens) >= 2:
            try:
                values = [float(t) for t in tokens[1:4]]
            except ValueError:
                continue
            current.kd = np.clip(np.array((values * 3)[:3] if len(values) == 1 else values[:3]), 0, 1)
        elif current is not None and key.lower() == "map_kd":
            current.texture_file = texture_name(tokens[1:]) or None
    return out


def palette_color(name: str) -> np.ndarray:
    return PALETTE[zlib.crc32(name.encode("utf-8")) % len(PALETTE)]


def parse_color(text: str) -> np.ndarray:
    t = text.strip().lower()
    if t in NAMED:
        return np.array(NAMED[t], np.float64)
    if t.startswith("#") and len(t) == 7:
        try:
            return np.array([int(t[i:i + 2], 16) / 255 for i in (1, 3, 5)])
        except ValueError:
            pass
    parts = [p for p in t.replace(",", " ").split() if p]
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        values = np.zeros(0)
    if len(values) == 3 and ((values >= 0) & (values <= 1)).all():
        return values
    raise UsageError(f"'{text}': a colour is a name ({', '.join(NAMED)}), #rrggbb or r,g,b in 0..1")
