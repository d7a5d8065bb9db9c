"""The shared data every lint rule asks for, computed once, lazily (cached_property fields).

    LintContext(mesh, options, data=None, materials=None, path=None, backend="auto")
      mesh        the Mesh
      options     thresholds and budgets (config.DEFAULT_OPTIONS updated by the configuration)
      data        the OBJ's bytes (for source lines; the reader does not record them yet)
      materials   [mtl.MtlLibrary] the mtllibs and textures the files layer found, or None (the
                  material rules skip)
      backend     meshtool.core.native.BACKENDS: the native kernels (edge table, face vectors,
                  ops/lint/_faces.pyx) or the numpy code; the findings are the same
    faces_kernel(backend)   ops/lint/_faces.pyx for backend, or None

A rule never recomputes topology or geometry: it reads ctx.topo, ctx.face_vectors, ...; whichever
rules run, each is built at most once.
"""

from __future__ import annotations

from functools import cache, cached_property

import numpy as np

from ...core import geometry
from ...core.native import backend_module
from ...core.topology import EdgeTopology
from .lines import LineTable, line_of


def faces_kernel(backend: str = "auto"):
    """ops/lint/_faces.pyx (the per-corner passes) for backend "native", or for "auto" when it is
    compiled and gives numpy's bits on sample rows (its sums follow np.einsum's order, which numpy
    could change); else None (the numpy code)."""
    kernel = backend_module("meshtool.ops.lint._faces", backend)
    return kernel if kernel is None or backend == "native" or _agrees(kernel) else None


@cache
def _agrees(kernel) -> bool:
    rng = np.random.default_rng(15)
    p = rng.standard_normal((96, 3)) * 10.0 ** rng.integers(-3, 4, (96, 1))
    start = np.arange(0, 97, 3, dtype=np.int64)
    corners = np.arange(96, dtype=np.int64)
    d = p[np.roll(corners.reshape(-1, 3), -1, axis=1).ravel()] - p
    ok = kernel.side_lengths(corners, start, p).tobytes() == np.sqrt(np.einsum("ij,ij->i", d, d)).tobytes()
    faces = rng.standard_normal((32, 3))
    dot = np.einsum("ij,ij->i", p, np.repeat(faces, 3, axis=0)) / np.sqrt(np.einsum("ij,ij->i", p, p))
    low = np.where(dot < 0, dot, 1.0).reshape(-1, 3).min(axis=1)
    count, got = kernel.normals_against(corners, start, p, faces)
    same = np.array_equal(count, (dot < 0).reshape(-1, 3).sum(axis=1)) and got.tobytes() == low.tobytes()
    return ok and same


def _i64(a):
    return np.ascontiguousarray(a, dtype=np.int64)


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


class LintContext:
    def __init__(self, mesh, options: dict, data=None, materials=None, path: str | None = None,
                 backend: str = "auto"):
        self.mesh = mesh
        self.backend = backend
        self.options = options
        self.data = data
        self.materials = materials
        self.path = path

    # ---------------------------------------------------------------- source lines
    @cached_property
    def line_table(self) -> LineTable | None:
        table = getattr(self.mesh, "source_lines", None)  # parse_obj(..., lines=True)
        if table is not None:
            # the usemtl/mtllib statements (a scan of the bytes) place only material and mtllib
            # findings: a mesh with neither cannot have one
            named = bool(self.mesh.material_names) or bool(self.mesh.mtllibs)
            return LineTable.from_reader(table, self.data if named else None)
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
        return EdgeTopology(self.mesh, self.backend)

    @cached_property
    def face_vectors(self) -> np.ndarray:
        return geometry.face_vectors(self.mesh, self.backend)

    @cached_property
    def face_areas(self) -> np.ndarray:
        return geometry.face_areas(self.mesh, self.face_vectors)

    @cached_property
    def scaled_areas(self) -> tuple[np.ndarray, int]:
        """(A, k): face areas in coordinates scaled by 2^-k (core.geometry.scaled_face_areas)."""
        return geometry.scaled_face_areas(self.mesh, self.face_vectors)

    @cached_property
    def scaled_bbox_diagonal(self) -> float:
        """bbox_diagonal in the coordinates of scaled_areas (finite at 1e308)."""
        return geometry.scaled_extent(self._bbox_points, self.scaled_areas[1])

    def zero_area_faces(self) -> np.ndarray:
        """(F,) bool: area <= zero-area x bbox diagonal², compared in scaled coordinates (MT201)."""
        areas, _ = self.scaled_areas
        return areas <= self.options["zero_area"] * self.scaled_bbox_diagonal ** 2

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
        kernel = faces_kernel(self.backend)
        if kernel is not None:
            m = self.mesh
            try:
                return kernel.side_lengths(_i64(m.corner_position), _i64(m.face_start), _f64(m.positions))
            except ValueError:  # beyond the kernel's bounds: the numpy code says what it says
                pass
        p = self.corner_points
        d = p[self.corner_next] - p
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    @cached_property
    def bbox_diagonal(self) -> float:
        used = self._bbox_points
        if not len(used):
            return 0.0
        return float(np.linalg.norm(used.max(axis=0) - used.min(axis=0)))

    @cached_property
    def _bbox_points(self) -> np.ndarray:
        """The positions the bounding box is of: the used ones (all, when none or all are used)."""
        some = self.used_positions.any() and not self.used_positions.all()
        return self.mesh.positions[self.used_positions] if some else self.mesh.positions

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
        return analyze_uv(self.mesh, self.backend, path=self.path, max_listed=listed, **self.options["uv"])
