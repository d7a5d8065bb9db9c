"""A minimal MTL scan for the material and texture rules (to be replaced by the real MTL reader).

    scan_mtl(data) -> MtlScan      newmtl names with their lines, texture statements with theirs
    MtlFiles(base_dir)             the one place lint touches the file system: finds mtllibs and
                                   textures relative to the OBJ's directory (the caller gives it)

Texture statements: map_* (map_Kd, map_Ks, map_Bump, ...), bump, disp, decal, refl. Their options
(-s u v w, -o u v w, -t u v w, -bm m, -mm base gain, -clamp on, -blendu on, -imfchan r, -texres n,
-type sphere, -cc on, -boost n) are skipped; the rest of the line, blanks included, is the file name.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

_TEXTURE_KEYWORDS = {"bump", "disp", "decal", "refl"}
_OPTION_ARGS = {"-s": 3, "-o": 3, "-t": 3, "-mm": 2, "-bm": 1, "-clamp": 1, "-blendu": 1, "-blendv": 1,
                "-imfchan": 1, "-texres": 1, "-type": 1, "-cc": 1, "-boost": 1}


@dataclass
class MtlScan:
    materials: dict[str, int] = field(default_factory=dict)       # name -> line of its newmtl
    textures: list[tuple[int, str, str]] = field(default_factory=list)  # (line, keyword, file name)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def texture_name(tokens: list[str]) -> str:
    """The file name of a texture statement's arguments, its options skipped."""
    i = 0
    while i < len(tokens) and tokens[i].startswith("-") and tokens[i] in _OPTION_ARGS:
        most = _OPTION_ARGS[tokens[i]]
        i += 1
        if most == 3:  # 1 to 3 numbers
            taken = 0
            while taken < 3 and i < len(tokens) - 1 and _is_number(tokens[i]):
                i += 1
                taken += 1
        else:
            i += most
    return " ".join(tokens[i:])


def scan_mtl(data: bytes) -> MtlScan:
    """newmtl names and texture file names of an MTL file's bytes, with their 1-based lines."""
    out = MtlScan()
    text = data.decode("utf-8", "replace").replace("\r", "")
    pending: list[str] = []
    start = 0
    for number, physical in enumerate(text.split("\n"), 1):
        if not pending:
            start = number
        if physical.endswith("\\"):
            pending.append(physical[:-1])
            continue
        line = " ".join([*pending, physical])
        pending = []
        tokens = line.split("#", 1)[0].split() if not line.lstrip().startswith("#") else []
        if not tokens:
            continue
        keyword = tokens[0]
        if keyword == "newmtl" and len(tokens) > 1:
            out.materials.setdefault(" ".join(tokens[1:]), start)
        elif keyword.lower().startswith("map_") or keyword.lower() in _TEXTURE_KEYWORDS:
            name = texture_name(tokens[1:])
            if name:
                out.textures.append((start, keyword, name))
    return out


class MtlFiles:
    """mtllib and texture look-ups relative to `base_dir` (the OBJ's directory)."""

    def __init__(self, base_dir: str):
        self.base_dir = base_dir

    def path(self, name: str) -> str:
        return os.path.join(self.base_dir, name.replace("\\", os.sep) if os.sep != "\\" else name)

    def read(self, name: str) -> bytes | None:
        try:
            with open(self.path(name), "rb") as fh:
                return fh.read()
        except OSError:
            return None

    def exists(self, name: str) -> bool:
        return os.path.isfile(self.path(name))
