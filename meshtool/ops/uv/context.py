"""The analysis context of uv-check: what every check shares, computed once per mesh.

    UVContext(mesh, opts, meanwhile=(), backend="auto")
                            corners' UVs, UV faces, their triangulation and per-triangle measures,
                            the UV topology (borders, seams, islands) and per-island areas;
                            backend (meshtool.core.native.BACKENDS) for every native pass
    once(fn)                a computation on a context that several checks need (degenerate
                            classes, overlap pairs, ...): run for the first check asking, then kept

On a large mesh the UV topology (welding, half-edge grouping, islands) runs on a second thread
while the calling thread triangulates and measures the UV faces (and computes the `meanwhile`
functions, such as the overlap candidates); MESHTOOL_THREADS=1 keeps everything on one thread.
The results do not depend on it.
"""

from __future__ import annotations

import functools
import threading

import numpy as np

from ...core.geometry import face_areas
from ...core.native import thread_count
from ...errors import InputError
from ...mesh import Mesh
from .geometry import face_signed_uv_areas, triangle_measures, triangulate_uv
from .topology import UVTopology, uv_edge_topology

# below this many corners the topology runs on the calling thread (a thread costs ~0.1 ms); the
# tests lower it to run the thread on small meshes
THREAD_MIN_CORNERS = 1 << 18

_LARGEST = 1e100  # beyond this a coordinate is garbage, and grid arithmetic would overflow


def once(fn):
    """Decorator: fn(ctx) is computed once per UVContext (kept in ctx.memo under fn's name)."""
    key = fn.__qualname__

    @functools.wraps(fn)
    def cached(ctx):
        if key not in ctx.memo:
            ctx.memo[key] = fn(ctx)
        return ctx.memo[key]

    return cached


class UVContext:
    """The shared arrays of one uv-check run (F faces, C corners, K UV triangles, I islands).

    n_has (F,) corners with a texcoord per face; face_uv (F,) all corners have one
    uv_all (T, 2) texcoords' UVs; corner_uv (C, 2) each corner's UV (0 where it has none)
    corner_face, corner_next (C,); corner_uv_face (C,) bool the corner's face is a UV face (made
    on first use)
    tri_corner (K, 3), tri_face (K,), not_simple (S,) the UV triangulation (geometry.triangulate_uv;
    tri_corner made on first use when it is every face's corners in order)
    tri_uv (K, 3, 2); tri_signed, tri_dbl, tri_s1, tri_s2 (K,) (geometry.triangle_measures)
    area_uv (F,) signed UV area; area_3d (F,) 3D area; w_abs (F,) |area_uv|
    topo UVTopology; n_islands; face_island (F,); lab (U,) island of each UV face
    island_uv, island_3d, island_signed, island_ratio, island_scale (I,); island_sign (I,) +1 / -1
    """

    def __init__(self, mesh: Mesh, opts: dict, meanwhile: tuple = (), backend: str = "auto"):
        """meanwhile: once-functions of the context that need no islands (overlap candidates...),
        run while the UV topology is computed on a second thread (on large meshes); backend: the
        native passes or numpy's (the same report)."""
        check_finite(mesh)
        self.mesh, self.opts, self.memo, self.backend = mesh, opts, {}, backend
        self.listed = int(opts["max_listed"])
        self.nf = mesh.n_faces
        self._corners()
        threaded = mesh.n_corners >= THREAD_MIN_CORNERS and thread_count() > 1
        topology = _in_background(self._topology, threaded)
        self._triangles()
        for fn in meanwhile:
            fn(self)
        self._islands(topology())

    def _topology(self):
        return uv_edge_topology(self.mesh, self.uv_all, self.face_uv, self.backend)

    # per-corner index arrays, made when a check needs them (a triangle mesh's common path does not)
    @functools.cached_property
    def corner_face(self) -> np.ndarray:
        return self.mesh.corner_face()

    @functools.cached_property
    def corner_next(self) -> np.ndarray:
        return self.mesh.corner_next()

    @functools.cached_property
    def corner_uv_face(self) -> np.ndarray:
        return self.face_uv[self.corner_face] if self.nf else np.zeros(0, bool)

    def _corners(self) -> None:
        mesh, nf = self.mesh, self.nf
        deg = mesh.face_degrees()
        ct = mesh.corner_texcoord
        all_have = not len(ct) or int(ct.min()) >= 0  # (no (C,) mask in the usual case)
        has = None if all_have else ct >= 0
        if all_have:
            self.n_has = deg
        else:
            self.n_has = np.bincount(self.corner_face, weights=has, minlength=nf).astype(np.int64)
        self.face_uv = self.n_has == deg
        self.uv_all = uv_all = np.ascontiguousarray(mesh.texcoords[:, :2])
        if all_have:
            self.corner_uv = np.take(uv_all, ct, axis=0)  # (take is several times faster than uv_all[ct])
        else:
            self.corner_uv = np.zeros((mesh.n_corners, 2))
            self.corner_uv[has] = uv_all[ct[has]]
        self.triangle_mesh = mesh.is_triangle_mesh()

    def _triangles(self) -> None:
        mesh, nf, corner_uv, face_uv = self.mesh, self.nf, self.corner_uv, self.face_uv
        if self.triangle_mesh and face_uv.all():  # triangle k is corners 3k..3k+2 (made on first use)
            tri_face = np.arange(nf, dtype=np.int64)
            tri_corner, not_simple = None, tri_face[:0]
        elif self.triangle_mesh:  # the shoelace of a triangle is its one triangle's signed area (below)
            tri_corner, tri_face, not_simple = triangulate_uv(mesh, corner_uv, face_uv, None)
        else:
            area_uv = face_signed_uv_areas(mesh, corner_uv, self.corner_next)
            area_uv[~face_uv] = 0.0
            tri_corner, tri_face, not_simple = triangulate_uv(mesh, corner_uv, face_uv, area_uv)
        whole = self.triangle_mesh and len(tri_face) == nf  # every face a UV triangle: views, no copies
        tri_uv = corner_uv.reshape(-1, 3, 2) if whole else corner_uv[tri_corner]
        tri_signed, tri_dbl, s1, s2 = triangle_measures(mesh, corner_uv, tri_uv,
                                                      None if whole else tri_corner, self.backend)
        if whole:
            area_uv, area_3d = tri_signed.copy(), 0.5 * tri_dbl
        elif self.triangle_mesh:
            area_uv = np.zeros(nf)
            area_uv[tri_face] = tri_signed
            area_3d = np.zeros(nf)
            area_3d[tri_face] = 0.5 * tri_dbl
        else:
            area_3d = face_areas(mesh)
        self._tri_corner, self.tri_face, self.not_simple = tri_corner, tri_face, not_simple
        self.tri_uv = tri_uv
        self.tri_signed, self.tri_dbl, self.tri_s1, self.tri_s2 = tri_signed, tri_dbl, s1, s2
        self.area_uv, self.area_3d = area_uv, area_3d

    @property
    def tri_corner(self) -> np.ndarray:
        if self._tri_corner is None:  # every face a UV triangle (geometry.triangulate_uv's arange)
            self._tri_corner = np.arange(3 * self.nf, dtype=np.int64).reshape(self.nf, 3)
        return self._tri_corner

    def _islands(self, topo: UVTopology) -> None:
        self.topo = topo
        n, face_uv = topo.n_islands, self.face_uv
        self.n_islands, self.face_island = n, topo.face_island
        self.w_abs = np.abs(self.area_uv)
        if face_uv.all():  # the same sums without the masked copies
            self.lab = lab = self.face_island
            w_abs, area_3d, area_uv = self.w_abs, self.area_3d, self.area_uv
        else:
            self.lab = lab = self.face_island[face_uv]
            w_abs, area_3d, area_uv = self.w_abs[face_uv], self.area_3d[face_uv], self.area_uv[face_uv]
        self.island_uv = np.bincount(lab, weights=w_abs, minlength=n)
        self.island_3d = np.bincount(lab, weights=area_3d, minlength=n)
        self.island_signed = np.bincount(lab, weights=area_uv, minlength=n)
        self.island_sign = np.where(self.island_signed >= 0, 1, -1).astype(np.int64)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.island_ratio = np.where(self.island_3d > 0, self.island_uv / self.island_3d, 0.0)
        self.island_scale = np.sqrt(self.island_ratio)

    def first(self, mask: np.ndarray) -> list[int]:
        """The first max_listed indices where mask is true."""
        return np.flatnonzero(mask)[:self.listed].tolist()


def _in_background(fn, enabled: bool):
    """A callable that returns fn()'s result (or raises its exception): with `enabled`, fn starts
    now on a second thread (its kernels release the GIL) and the call waits for it; without, the
    call runs it."""
    if not enabled:
        return fn
    box: dict = {}

    def work():
        try:
            box["result"] = fn()
        except BaseException as exc:  # re-raised in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=work, name="meshtool-uv-topology", daemon=True)
    thread.start()

    def join():
        thread.join()
        if "error" in box:
            raise box["error"]
        return box["result"]

    return join


def check_finite(mesh: Mesh) -> None:
    """InputError naming the first texcoord / position that is not finite or absurdly large."""
    for name in ("texcoords", "positions"):
        values = getattr(mesh, name)
        if not values.size or (values.min() >= -_LARGEST and values.max() <= _LARGEST):
            continue  # (two reductions, no temporaries; a nan fails both tests)
        bad = ~np.isfinite(values) | (np.abs(values) > _LARGEST)
        if bad.any():
            row = int(np.argmax(bad.any(axis=1)))
            raise InputError(f"{name}[{row}] = {values[row].tolist()} is not a usable coordinate")
