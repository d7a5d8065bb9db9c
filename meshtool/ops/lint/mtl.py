"""The material and texture rules' view of an MTL file, from the MTL reader (meshtool.obj.mtl).

    scan_mtl(data, source=None) -> MtlScan   newmtl names with their lines, texture statements with
                                             theirs; a broken MTL is the reader's InputError
                                             (`a.mtl:12: Kd: number expected, found 'x'`, exit 3)
    MtlFiles(base_dir)             the one place lint touches the file system: finds mtllibs and
                                   textures relative to the OBJ's directory (the caller gives it),
                                   by the look-up rules of meshtool.obj.mtl (backslashes are
                                   separators; an absolute path not there is looked for by its
                                   file name)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

from ...core.mtl import find_file, parse_mtl
from ...errors import MeshtoolWarning


@dataclass
class MtlScan:
    materials: dict[str, int] = field(default_factory=dict)       # name -> line of its newmtl
    textures: list[tuple[int, str, str]] = field(default_factory=list)  # (line, keyword, file name)


def scan_mtl(data: bytes, source: str | None = None) -> MtlScan:
    """newmtl names and texture file names of an MTL file's bytes, with their 1-based lines.

    The reader's warnings (statements not modelled, a material defined twice) are not lint
    findings and are not shown."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshtoolWarning)
        library = parse_mtl(data, source)
    out = MtlScan()
    for name, material in library.materials.items():
        out.materials[name] = material.line
        out.textures.extend((t.line, t.kind, t.path) for t in material.maps)
    out.textures.sort(key=lambda t: t[0])
    return out


class MtlFiles:
    """mtllib and texture look-ups relative to `base_dir` (the OBJ's directory)."""

    def __init__(self, base_dir: str):
        self.base_dir = base_dir

    def path(self, name: str) -> str:
        """Where `name` is (found), else where a relative name would be."""
        return find_file(name, self.base_dir) or f"{self.base_dir}/{name}"

    def read(self, name: str) -> bytes | None:
        found = find_file(name, self.base_dir)
        if found is None:
            return None
        try:
            with open(found, "rb") as fh:
                return fh.read()
        except OSError:
            return None

    def exists(self, name: str) -> bool:
        return find_file(name, self.base_dir) is not None
