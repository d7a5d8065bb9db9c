"""Per-face geometry any op needs: Newell normals, areas, signed volume, and the exact rescaling
that keeps all of it inside float64's range.

    mesh            Mesh with F faces, C corners
    face_vector     float64 (F, 3) Newell vector: sum over corners of (p_i - o) x (p_i+1 - o),
                    o the face's first corner; its length is twice the polygon's area and its
                    direction the polygon's normal, for any (even concave or non-planar) polygon

    scale_exponent(points) -> k        int: max |coordinate| x 2^-k lies in [0.5, 1) (0: no points,
                                       all zero); multiplying by 2^-k is exact (no rounding)
    unit_scaled(points) -> (P, k)      points x 2^-k (the array itself when k == 0)
    scaled_face_areas(mesh) -> (A, k)  face areas in coordinates scaled by 2^-k (true area A x 4^k),
                                       so a 1e308 mesh has finite areas to compare; k = 0 (plain
                                       face_areas) for coordinates within 2^+-400
    scaled_extent(points, k)           bbox diagonal of points x 2^-k, the length to compare A with
    volume_parts(mesh) -> (v, e)       the signed volume is v x 2^e: v computed in coordinates
                                       relative to the bbox centre and scaled by 2^-k (e = 3k),
                                       so it neither overflows (1e300 coordinates) nor underflows
    signed_volume(mesh) -> float       v x 2^e as a float: +-inf beyond 1.8e308, 0 below 5e-324
    volume_text(v, e) -> str           '8e+600' whether or not float64 can hold it
    FaceGeometry(mesh, angles, backend)  per-face Newell vectors, |N|, unit normals, degeneracy and
                                       per-corner interior angles, computed once (one native pass
                                       over the faces when core/_geometry.pyx is built, else
                                       whole-array numpy, triangles in cache-sized blocks)
    corner_angles(mesh, backend) -> (C,)  interior angle at each corner (reflex > pi in a concave
                                       polygon)

A face is degenerate when its Newell vector is at most DEGENERATE_SINE times the rounding bound of
its computation (triangles: |e1| |e2|; polygons: the sum of |p_i - p_0| |p_i+1 - p_0|): its
direction is rounding noise. Such a face gets the unit normal (0, 0, 0).
"""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh
from .native import backend_module

_TINY = float(np.finfo(np.float64).tiny)  # the smallest normal float64, 2.2e-308


def scale_exponent(points: np.ndarray) -> int:
    """k such that max |points| x 2^-k is in [0.5, 1); 0 for no points or all zero."""
    if points.size == 0:
        return 0
    top = float(np.abs(points).max())
    if not (top > 0 and np.isfinite(top)):
        return 0
    return int(np.frexp(top)[1])


def unit_scaled(points: np.ndarray) -> tuple[np.ndarray, int]:
    """(points x 2^-k, k), k = scale_exponent(points): largest magnitude in [0.5, 1), exact."""
    k = scale_exponent(points)
    if k == 0:
        return points, 0
    return np.ldexp(points, -k), k


def face_vectors(mesh: Mesh, backend: str = "auto") -> np.ndarray:
    """float64 (F, 3) Newell vectors (length = 2 x area, direction = normal by the right-hand rule);
    backend (meshtool.core.native.BACKENDS) picks core/_geometry.pyx's triangle pass or numpy's."""
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros((0, 3))
    if mesh.is_triangle_mesh():
        kernel = geometry_kernel(backend)
        if kernel is not None:  # the triangle formulas of np.cross below, in one pass: same bits
            return kernel.face_geometry(np.ascontiguousarray(mesh.corner_position, dtype=np.int64),
                                        np.ascontiguousarray(mesh.face_start, dtype=np.int64),
                                        np.ascontiguousarray(mesh.positions, dtype=np.float64),
                                        False, True)["vectors"]
        t = mesh.positions[mesh.corner_position].reshape(-1, 3, 3)
        return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    p = mesh.positions[mesh.corner_position]
    origin = np.repeat(p[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
    rel = p - origin
    cross = np.cross(rel, rel[mesh.corner_next()])
    return np.add.reduceat(cross, mesh.face_start[:-1], axis=0)


def geometry_kernel(backend: str = "auto"):
    """core/_geometry.pyx (the face geometry kernels) for `backend`, or None (meshtool.core.native)."""
    return backend_module("meshtool.core._geometry", backend, _same_constants)


def _same_constants(module) -> None:
    assert module.DEGENERATE_SINE == DEGENERATE_SINE, "core/_geometry.pyx built with another threshold"
    assert (module.RECORD_UX, module.RECORD_UY, module.RECORD_UZ, module.RECORD_LENGTH) == (0, 1, 2, 3)


def face_areas(mesh: Mesh, vectors: np.ndarray | None = None) -> np.ndarray:
    """float64 (F,) polygon areas (the vector area's length; exact for planar polygons)."""
    v = face_vectors(mesh) if vectors is None else vectors
    return 0.5 * np.sqrt(np.einsum("ij,ij->i", v, v))


# face areas need no rescaling while the largest coordinate is within 2^+-400: Newell vectors are
# products of two differences, so their squares stay far inside float64's range (2^+-1022)
_PLAIN_RANGE = 400


def scaled_face_areas(mesh: Mesh, vectors: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """(A, k): float64 (F,) face areas of the mesh with its positions scaled by 2^-k, the power of
    two that brings the bounding box's largest coordinate into [0.5, 1) (exact: no rounding). The
    true areas are A x 4^k, which can be beyond float64 (a 1e308 mesh: inf); compare A with
    lengths taken from positions x 2^-k (scaled_extent) instead. k is 0 (A = face_areas, the same
    bits) for coordinates within 2^+-400, where nothing overflows. `vectors`: face_vectors(mesh),
    if the caller has them."""
    k = scale_exponent(mesh.positions)
    if abs(k) <= _PLAIN_RANGE:
        return face_areas(mesh, vectors), 0
    return face_areas(mesh.replace(positions=np.ldexp(mesh.positions, -k))), k


def scaled_extent(points: np.ndarray, k: int) -> float:
    """The bounding box diagonal of `points` x 2^-k (finite where the plain one overflows)."""
    if not len(points):
        return 0.0
    p = np.ldexp(points, -k) if k else points
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def face_unit_normals(mesh: Mesh, vectors: np.ndarray | None = None) -> np.ndarray:
    """float64 (F, 3) unit face normals; a zero-area face gets (0, 0, 0)."""
    v = face_vectors(mesh) if vectors is None else vectors
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    out = np.zeros_like(v)
    np.divide(v, length[:, None], out=out, where=(length > 0)[:, None])  # no masked copies
    return out


def volume_parts(mesh: Mesh) -> tuple[float, int]:
    """(v, e): the signed volume is v x 2^e (see signed_volume), v a finite float.

    Each fan triangle (a, b, c) contributes det(a, b, c) / 6, a product of three coordinates: at
    1e103 it overflows, at 1e-103 it underflows. Computed relative to the bbox centre (a large
    offset costs no precision) and scaled by the power of two that brings the largest relative
    coordinate into [0.5, 1) (exact: it changes no rounding), every term is at most 1 in size.
    """
    if mesh.n_faces == 0:
        return 0.0, 0
    p = mesh.positions[mesh.corner_position]
    first, ci, nxt = fan_triangle_corners(mesh)
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    # lo/2 + hi/2: the centre without overflowing at +-1.8e308; the differences from it are at most
    # (hi - lo) / 2, representable; computed as p/2 - centre/2 then doubled, they cannot overflow
    centre = 0.5 * lo + 0.5 * hi
    rel = 0.5 * p - 0.5 * centre
    k = scale_exponent(rel)
    if k:
        rel = np.ldexp(rel, -k)
    a, b, c = rel[first], rel[ci], rel[nxt]
    # rel is (p - centre) / 2^(k + 1): the volume scales by the cube of that
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0), 3 * (k + 1)


def signed_volume(mesh: Mesh) -> float:
    """Signed enclosed volume by the divergence theorem over a fan of every face.

    Meaningful for a closed surface; positive when the faces are oriented outward. A volume beyond
    float64's range comes back as +-inf (or 0 when it is below 5e-324): volume_parts has it exactly.
    """
    v, e = volume_parts(mesh)
    with np.errstate(over="ignore", under="ignore"):
        return float(np.ldexp(v, e))


def volume_representable(v: float, e: int) -> bool:
    """True when v x 2^e is a normal float64 (or exactly 0): no overflow, no precision lost."""
    if v == 0:
        return True
    with np.errstate(over="ignore", under="ignore"):
        x = abs(float(np.ldexp(v, e)))
    return bool(np.isfinite(x) and x >= _TINY)


def volume_text(v: float, e: int, digits: int = 6) -> str:
    """v x 2^e in decimal ('8e+600'), also where float64 cannot hold it."""
    if volume_representable(v, e):
        return f"{float(np.ldexp(v, e)):.{digits}g}"
    log10 = np.log10(abs(v)) + e * np.log10(2.0)
    exp10 = int(np.floor(log10))
    mantissa = 10.0 ** (log10 - exp10)
    if round(mantissa, digits - 1) >= 10:
        mantissa, exp10 = mantissa / 10, exp10 + 1
    return f"{'-' if v < 0 else ''}{mantissa:.{digits}g}e{exp10:+d}"


def face_signed_volumes(mesh: Mesh, centre: np.ndarray | None = None) -> np.ndarray:
    """float64 (F,) each face's signed volume term (the cone from `centre` over the face, by a fan).

    Summed over a closed, outward-oriented surface they give its enclosed volume (positive);
    summed per closed component they give each component's. centre defaults to the bbox centre.
    """
    nf = mesh.n_faces
    if nf == 0:
        return np.zeros(0)
    if centre is None:
        centre = 0.5 * (mesh.positions.min(axis=0) + mesh.positions.max(axis=0))
    p = mesh.positions[mesh.corner_position] - centre
    first, ci, nxt = fan_triangle_corners(mesh)
    terms = np.einsum("ij,ij->i", p[first], np.cross(p[ci], p[nxt])) / 6.0
    return np.bincount(mesh.corner_face()[ci], weights=terms, minlength=nf)


def fan_triangle_corners(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first, middle, next) int64 (C - 2F,) corners of the fan (c0, c_i, c_i+1) of every face: one
    triangle per corner i that is neither its face's first nor its last (the volume terms' fan)."""
    first = np.repeat(mesh.face_start[:-1], mesh.face_degrees())
    nxt = mesh.corner_next()
    ci = np.arange(mesh.n_corners)
    fan = (ci != first) & (nxt != first)
    return first[fan], ci[fan], nxt[fan]


# ---------------------------------------------------------------------------------------------
# per-face geometry, computed once (normals, and any op that needs areas, normals or angles)
# ---------------------------------------------------------------------------------------------
DEGENERATE_SINE = 1e-12  # see the module docstring; core/_face_geometry.pxd has the same number
_BLOCK = 1 << 15  # faces per block of the triangle pass (its temporaries stay in cache)


class FaceGeometry:
    """Per-face Newell vectors (vx, vy, vz), lengths |N|, unit normals (ux, uy, uz; 0 for a
    degenerate face), degenerate (F,) bool, is_triangles; angles (C,) on first use.

    backend: "auto" uses core/_geometry.pyx when it is compiled, "native" requires it, "numpy" runs
    the numpy code (the same expressions in the same order: the tests check both agree).
    Components are separate contiguous arrays (structure of arrays): gathers and bincounts over
    1-D arrays are several times faster than over (n, 3) rows.
    """

    def __init__(self, mesh: Mesh, angles: bool = False, backend: str = "auto"):
        self.mesh = mesh
        self.n_faces = mesh.n_faces
        self.backend = backend
        self._angles = self._corner_face = self._record = self._tri = None
        kernel = geometry_kernel(backend)
        if kernel is not None and self.n_faces:
            got = kernel.face_geometry(mesh.corner_position, mesh.face_start,
                                       np.ascontiguousarray(mesh.positions, dtype=np.float64), angles, True)
            self._record, self._angles, self.is_triangles = got["record"], got["angles"], got["is_triangles"]
            self.vx, self.vy, self.vz = (got["vectors"][:, k] for k in range(3))
            self.ux, self.uy, self.uz, self.length = (self._record[:, k] for k in range(4))
            self.degenerate = got["degenerate"].view(bool)
            return
        self.is_triangles = mesh.n_faces > 0 and mesh.is_triangle_mesh()
        if self.n_faces == 0:
            z = np.zeros(0)
            self.vx = self.vy = self.vz = self.length = self.ux = self.uy = self.uz = self._angles = z
            self.degenerate = np.zeros(0, dtype=bool)
        elif self.is_triangles:
            self._triangles(angles)
        else:
            self._polygons()

    def _triangles(self, angles: bool):
        """Newell vectors, lengths, unit normals, degeneracy (and corner angles) of a triangle mesh,
        in blocks of _BLOCK faces: the dozen temporaries per block stay in cache and are reused,
        instead of a dozen fresh 8 MB arrays per million faces (page faults dominate)."""
        pos = self.mesh.positions
        x, y, z = (np.ascontiguousarray(pos[:, k]) for k in range(3))
        cp = self.mesh.corner_position
        tri = cp.reshape(-1, 3)
        nf = self.n_faces
        # degenerate: |N|^2 <= s^2 |e1|^2 |e2|^2. Both edges are at most the bounding box diagonal
        # D long, so only faces with |N|^2 <= s^2 D^4 can be: the exact test runs on just those
        comps = [comp.take(cp) for comp in (x, y, z)] if len(pos) > 3 * len(cp) else (x, y, z)
        d2 = sum(float(np.ptp(comp)) ** 2 for comp in comps)
        screen = (DEGENERATE_SINE * DEGENERATE_SINE) * d2 * d2
        self.vx, self.vy, self.vz = np.empty(nf), np.empty(nf), np.empty(nf)
        self.ux, self.uy, self.uz = np.empty(nf), np.empty(nf), np.empty(nf)
        self.length = np.empty(nf)
        self.degenerate = np.zeros(nf, dtype=bool)
        if angles:
            self._angles = np.empty(3 * nf)
        b = min(_BLOCK, nf)
        e = np.empty((9, b))  # e1 x y z, e2 x y z, e3 x y z (e3 = p2 - p1)
        t = np.empty((3, b))
        for lo in range(0, nf, _BLOCK):
            hi = min(lo + _BLOCK, nf)
            n = hi - lo
            edges = [row[:n] for row in e]
            t0, t1, t2 = (row[:n] for row in t)
            c = tri[lo:hi]
            for k, comp in enumerate((x, y, z)):
                a, bb, d = edges[k], edges[3 + k], edges[6 + k]
                comp.take(c[:, 0], out=t0)
                comp.take(c[:, 1], out=a)
                comp.take(c[:, 2], out=bb)
                if angles:
                    np.subtract(bb, a, out=d)  # p2 - p1 from the positions themselves
                a -= t0
                bb -= t0
            self._triangle_block(lo, hi, edges, t0, t1, screen)
            if angles:
                self._triangle_angles(lo, hi, edges, t0, t2)

    def _triangle_block(self, lo, hi, edges, t0, t1, screen):
        e1x, e1y, e1z, e2x, e2y, e2z = edges[:6]
        vx, vy, vz = self.vx[lo:hi], self.vy[lo:hi], self.vz[lo:hi]
        # the same expressions as np.cross (face_vectors): equal bit for bit
        np.multiply(e1y, e2z, out=vx)
        vx -= np.multiply(e1z, e2y, out=t0)
        np.multiply(e1z, e2x, out=vy)
        vy -= np.multiply(e1x, e2z, out=t0)
        np.multiply(e1x, e2y, out=vz)
        vz -= np.multiply(e1y, e2x, out=t0)
        length = self.length[lo:hi]
        np.multiply(vx, vx, out=length)
        length += np.multiply(vy, vy, out=t0)
        length += np.multiply(vz, vz, out=t0)
        maybe = np.flatnonzero(~(length > screen))  # NaN (non-finite positions): degenerate
        if len(maybe):
            e11 = e1x[maybe] ** 2 + e1y[maybe] ** 2 + e1z[maybe] ** 2
            e22 = e2x[maybe] ** 2 + e2y[maybe] ** 2 + e2z[maybe] ** 2
            self.degenerate[lo + maybe] = ~(length[maybe] > (DEGENERATE_SINE * DEGENERATE_SINE) * (e11 * e22))
        np.sqrt(length, out=length)
        inv = np.divide(1.0, length, out=t1, where=length > 0)
        inv[length == 0] = 0.0
        if len(maybe):
            inv[self.degenerate[lo:hi]] = 0.0
        np.multiply(vx, inv, out=self.ux[lo:hi])
        np.multiply(vy, inv, out=self.uy[lo:hi])
        np.multiply(vz, inv, out=self.uz[lo:hi])
        if len(maybe):  # a NaN vector times 0 is NaN: degenerate normals are 0 outright
            for u in (self.ux, self.uy, self.uz):
                u[lo:hi][self.degenerate[lo:hi]] = 0.0

    def _triangle_angles(self, lo, hi, edges, t0, d):
        # |cross| of the two edges at any corner of a triangle is |N|: only the cosines differ
        e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z = edges
        length = self.length[lo:hi]
        out = self._angles[3 * lo:3 * hi].reshape(hi - lo, 3)
        np.multiply(e1x, e2x, out=d)                  # corner 0: (p1-p0).(p2-p0)
        d += np.multiply(e1y, e2y, out=t0)
        d += np.multiply(e1z, e2z, out=t0)
        np.arctan2(length, d, out=out[:, 0])
        np.multiply(e1x, e3x, out=d)                  # corner 1: (p2-p1).(p0-p1)
        d += np.multiply(e1y, e3y, out=t0)
        d += np.multiply(e1z, e3z, out=t0)
        np.negative(d, out=d)
        np.arctan2(length, d, out=out[:, 1])
        np.multiply(e2x, e3x, out=d)                  # corner 2: (p0-p2).(p1-p2)
        d += np.multiply(e2y, e3y, out=t0)
        d += np.multiply(e2z, e3z, out=t0)
        np.arctan2(length, d, out=out[:, 2])

    def _polygons(self):
        mesh = self.mesh
        vec = face_vectors(mesh, self.backend)
        self.vx, self.vy, self.vz = (np.ascontiguousarray(vec[:, k]) for k in range(3))
        self.length = np.sqrt(self.vx * self.vx + self.vy * self.vy + self.vz * self.vz)
        # rounding bound of the Newell sum: sum of |r_i| |r_i+1| with r relative to the first corner
        p = mesh.positions[mesh.corner_position]
        rel = p - np.repeat(p[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
        r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        bound = np.add.reduceat(r * r[mesh.corner_next()], mesh.face_start[:-1])
        self.degenerate = ~(self.length > DEGENERATE_SINE * bound)
        inv = np.zeros(self.n_faces)
        np.divide(1.0, self.length, out=inv, where=~self.degenerate)
        self.ux, self.uy, self.uz = self.vx * inv, self.vy * inv, self.vz * inv
        if self.degenerate.any():  # a NaN vector times 0 is NaN: degenerate normals are 0 outright
            for u in (self.ux, self.uy, self.uz):
                u[self.degenerate] = 0.0

    @property
    def triangle_columns(self) -> list:
        """[c0, c1, c2] contiguous int64 (F,): the position of each triangle's corners 0, 1, 2."""
        if self._tri is None:
            tri = self.mesh.corner_position.reshape(-1, 3)
            self._tri = [np.ascontiguousarray(tri[:, k]) for k in range(3)]
        return self._tri

    @property
    def corner_face(self) -> np.ndarray:
        if self._corner_face is None:
            self._corner_face = self.mesh.corner_face()
        return self._corner_face

    @property
    def record(self) -> np.ndarray:
        """float64 (F, 4) unit normal and |Newell vector| of each face (the native kernels' input)."""
        if self._record is None:
            self._record = np.stack([self.ux, self.uy, self.uz, self.length], axis=1)
        return self._record

    @property
    def vectors(self) -> np.ndarray:
        return np.stack([self.vx, self.vy, self.vz], axis=1)

    @property
    def unit(self) -> np.ndarray:
        return np.stack([self.ux, self.uy, self.uz], axis=1)

    @property
    def area(self) -> np.ndarray:
        return 0.5 * self.length

    @property
    def angles(self) -> np.ndarray:
        """float64 (C,) interior angle at each corner, in [0, 2 pi)."""
        if self._angles is None:
            if self.is_triangles or (self._record is not None and self.n_faces):
                self._angles = FaceGeometry(self.mesh, angles=True, backend=self.backend)._angles
            else:
                self._angles = self._polygon_angles()
        return self._angles

    def _polygon_angles(self):
        mesh = self.mesh
        p = mesh.positions[mesh.corner_position]
        a = p[mesh.corner_next()] - p
        b = p[mesh.corner_prev()] - p
        cr = np.cross(a, b)
        angle = np.arctan2(np.sqrt(np.einsum("ij,ij->i", cr, cr)), np.einsum("ij,ij->i", a, b))
        # a reflex corner of a concave polygon turns against the face normal: its interior angle
        # is the larger one, so that a polygon's angles sum to (k - 2) pi as its triangulation's do
        cf = self.corner_face
        turn = cr[:, 0] * self.vx[cf] + cr[:, 1] * self.vy[cf] + cr[:, 2] * self.vz[cf]
        reflex = turn < 0
        angle[reflex] = 2 * np.pi - angle[reflex]
        return angle


def corner_angles(mesh: Mesh, backend: str = "auto") -> np.ndarray:
    """float64 (C,) interior angle at each corner (radians; a reflex corner of a concave polygon
    gets its angle > pi, so the angles of a planar k-gon sum to (k - 2) pi)."""
    return FaceGeometry(mesh, angles=True, backend=backend).angles.copy()
