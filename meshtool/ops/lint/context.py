"""The shared data every lint rule asks for, computed once, lazily (cached_property fields).

    LintContext(mesh, options, data=None, files=None, path=None)
      mesh        the Mesh
      options     thresholds and budgets (config.DEFAULT_OPTIONS updated by the configuration)
      data        the OBJ's bytes (for source lines; the reader does not record them yet)
      files       mtl.MtlFiles finding mtllibs and textures, or None (the material rules skip)

A rule never recomputes topology or geometry: it reads ctx.topo, ctx.face_vectors, ...; whichever
rules run, each is built at most once.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ...core import geometry
from ...core.topology import EdgeTopology
from .lines import LineTable, line_of


class LintContext:
    def __init__(self, mesh, options: dict, data=None, files=None, path: str | None = None):
        self.mesh = mesh
        self.options = options
        self.data = data
        self.files = files
        self.path = path

    # ---------------------------------------------------------------- source lines
    @cached_property
    def line_table(self) -> LineTable | None:
        table = getattr(self.mesh, "source_lines", None)  # parse_obj(..., lines=True)
        if table is not None:
            return LineTable.from_reader(table, self.data)
        return None if self.data is None else LineTable.from_bytes(self.data)

    def line(self, kind: str | None, index: int | None) -> int | None:
        return None if kind is None else line_of(self.mesh, kind, index, self.line_table)

    # ---------------------------------------------------------------- faces
    @cached_property
    def degrees(self) -> np.ndarray:
        return self.mesh.face_degrees()

    @cached_property
    def corner_face(self) -> np.ndarray:
        return self.mesh.corner_face()

    @cached_property
    def corner_next(self) -> np.ndarray:
        return self.mesh.corner_next()

    @cached_property
    def topo(self) -> EdgeTopology:
        return EdgeTopology(self.mesh)

    @cached_property
    def face_vectors(self) -> np.ndarray:
        return geometry.face_vectors(self.mesh)

    @cached_property
    def face_areas(self) -> np.ndarray:
        return geometry.face_areas(self.mesh, self.face_vectors)

    @cached_property
    def face_normals(self) -> np.ndarray:
        return geometry.face_unit_normals(self.mesh, self.face_vectors)

    @cached_property
    def corner_points(self) -> np.ndarray:
        """float64 (C, 3) the position of every corner."""
        return self.mesh.positions[self.mesh.corner_position]

    @cached_property
    def side_lengths(self) -> np.ndarray:
        """float64 (C,) length of each corner's outgoing side (corner -> next corner)."""
        p = self.corner_points
        d = p[self.corner_next] - p
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    @cached_property
    def bbox_diagonal(self) -> float:
        used = self.mesh.positions[self.used_positions] if self.used_positions.any() else self.mesh.positions
        if not len(used):
            return 0.0
        return float(np.linalg.norm(used.max(axis=0) - used.min(axis=0)))

    @cached_property
    def used_positions(self) -> np.ndarray:
        return self.mesh.used_positions()

    @cached_property
    def face_components(self) -> tuple[int, np.ndarray]:
        return self.topo.face_components()

    @cached_property
    def nonmanifold_vertices(self) -> np.ndarray:
        return self.topo.nonmanifold_vertices()

    @cached_property
    def has_texcoords(self) -> np.ndarray:
        """bool (F,) faces whose every corner has a texcoord."""
        return self._face_all(self.mesh.corner_texcoord >= 0)

    @cached_property
    def has_normals(self) -> np.ndarray:
        return self._face_all(self.mesh.corner_normal >= 0)

    def _face_all(self, corner_mask: np.ndarray) -> np.ndarray:
        if corner_mask.all():
            return np.ones(self.mesh.n_faces, bool)
        n = np.bincount(self.corner_face, weights=corner_mask, minlength=self.mesh.n_faces)
        return n == self.degrees

    @cached_property
    def uv(self):
        """uv-check's analysis (meshtool.ops.uv.analyze_uv) with the configured uv options."""
        from ..uv import analyze_uv

        listed = self.options.get("max_issues") or 10**9
        return analyze_uv(self.mesh, path=self.path, max_listed=listed, **self.options["uv"])
