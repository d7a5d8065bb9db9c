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

import os
import warnings
from dataclasses import dataclass, field

from ...core.mtl import find_file, find_reference, parse_mtl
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
    """mtllib and texture look-ups relative to `base_dir` (the OBJ's directory), inside the
    asset's tree (meshtool.core.containment: base_dir and the allowed paths); a name outside is
    the InputError of find_reference (exit 3), naming it and `referrer` (the OBJ, or the MTL)."""

    def __init__(self, base_dir: str, source: str | None = None):
        from ...core.containment import asset_root

        self.base_dir, self.source = base_dir, source
        self.root = asset_root(os.path.join(base_dir, "x"))

    def path(self, name: str) -> str:
        """Where `name` is (found), else where a relative name would be."""
        return find_file(name, self.base_dir) or f"{self.base_dir}/{name}"

    def _find(self, name: str, referrer=None, line=None) -> str | None:
        return find_reference(name, self.base_dir, self.root, referrer or self.source, line)

    def read(self, name: str) -> bytes | None:
        found = self._find(name)
        if found is None:
            return None
        try:
            with open(found, "rb") as fh:
                return fh.read()
        except OSError:
            return None

    def exists(self, name: str, referrer: str | None = None, line: int | None = None) -> bool:
        return self._find(name, referrer, line) is not None
