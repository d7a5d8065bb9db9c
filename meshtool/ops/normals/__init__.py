"""Normal estimation: Newell face normals, weighted vertex normals, split (per-corner) normals.

    mesh            Mesh with V positions, F faces (any polygons), C corners
    weight          "uniform" | "area" | "angle": how much each incident face counts at a corner
                    (1, the face's area, or the face's interior angle at that corner: the wedge
                    angle, "Keilwinkel"); default "angle"
    crease          degrees in [0, 180]: an edge is sharp when the angle between its two face
                    normals exceeds it (180, the default: never by angle)
    smoothing_groups  honor the OBJ `s` groups: faces in different groups meet at a sharp edge, a
                    face with `s off` is flat. A mesh where every face has group 0 is taken as a
                    file without any `s` statement (OBJ cannot tell "s off everywhere" from "no s
                    at all" once read): it says nothing, all its faces form one group.

    face_normals(mesh)                    float64 (F, 3)  unit Newell normals, (0,0,0) degenerate
    corner_angles(mesh)                   float64 (C,)    interior angle at each corner (radians)
    vertex_normals(mesh, weight)          float64 (V, 3)  one unit normal per position
    corner_fans(mesh, crease, smoothing_groups)  (n_fans, fan (C,)) the smoothing fan of each corner
    corner_normals(mesh, weight, crease, smoothing_groups)  float64 (C, 3) split normals
    normals(mesh, weight, crease, smoothing_groups, mode, keep) -> Mesh  with vn set on every corner

Rules every result follows (the output never holds NaN or a zero-length normal):
- A degenerate face (zero area, or a Newell vector below rounding noise: |N| <= 1e-12 times the
  sum of |p_i - p_0| |p_i+1 - p_0|) contributes nothing and no edge of it is sharp by angle.
- A vertex (or fan) whose weighted sum cancels (|sum| <= 1e-12 x the total weight) or has zero
  total weight takes the normal of its largest incident (non-degenerate) face.
- A corner of a degenerate face takes the normal of the fan it touches across a non-sharp edge
  (the lowest-numbered one if several); if it touches none, its vertex's normal.
- A vertex all of whose faces are degenerate gets FALLBACK_NORMAL, +Z (0, 0, 1): any direction is
  as good as any other there, and a fixed one keeps results deterministic.
- A vertex or fan of exactly one (proper) face takes that face's unit normal exactly, so all
  corners of a flat face (`s off`, or between sharp edges) share one stored normal.
- Positions no face uses get (0, 0, 0) from vertex_normals (no corner ever refers to them).

Implementation: ops/_normals.pyx holds fused native kernels, used whenever the extension is
built. vertex_normals is one pass over the faces (Newell vector, area, corner angles, weighted
scatter into the vertex sums: no per-face array) and one over the vertices. Split normals are
one pass over the faces (geometry, in a worker thread while the corners are counting-sorted by
position) and one over the positions, split between two threads on large meshes: per vertex the
edges are matched in O(k), the fans walked, their sums normalized, and each distinct normal is
stored once through an exact hash of its bits. Everything else below is the same definition in
whole-array numpy (triangle meshes in cache-sized blocks) and, for the fans, scipy's
connected_components: used when the extension is not built, and the tests' reference (they
check that both agree, and that the kernel's result does not depend on its threads).
"""

from __future__ import annotations

import numpy as np

from ..core.geometry import face_vectors, scale_exponent
from ..core.native import load as load_native
from ..errors import warn
from ..mesh import Mesh

WEIGHTS = ("uniform", "area", "angle")
_BLOCK = 1 << 15  # faces per block of the triangle geometry pass (temporaries stay in cache)
MODES = ("corner", "vertex", "face")
FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])
# a face is degenerate when its Newell vector is this small relative to the products of its corner
# distances: below that the cross products are rounding noise and the direction means nothing
DEGENERATE_SINE = 1e-12
# a weighted sum this small relative to the total weight has cancelled: its direction is noise
CANCEL_TOLERANCE = 1e-12

__all__ = ["FALLBACK_NORMAL", "MODES", "WEIGHTS", "angular_deviation", "corner_angles", "corner_fans",
           "corner_normals", "face_normals", "normals", "normals_with_report", "vertex_normals"]


# ---------------------------------------------------------------------------------------------
# face geometry
# ---------------------------------------------------------------------------------------------
class _Geometry:
    """Per-face Newell vectors, unit normals and degeneracy, per-corner angles (computed once).

    Components are kept as separate contiguous arrays (structure of arrays): gathers and
    bincounts over 1-D arrays are several times faster than over (n, 3) rows.
    """

    def __init__(self, mesh: Mesh, angles: bool = False, use_native: bool = True):
        mesh = _unit_mesh(mesh)
        self.mesh = mesh
        self.n_faces = mesh.n_faces
        self.use_native = use_native
        self._angles = None
        self._corner_face = None
        self._record = None
        native = _native() if use_native else None
        if native is not None and self.n_faces:
            # one native pass over the faces, the same expressions as the numpy code below
            record, degenerate, self._angles, vectors, self.is_triangles, _ = native.face_geometry(
                mesh.corner_position, mesh.face_start, _positions(mesh), angles, True)
            self._record = record
            self.vx, self.vy, self.vz = vectors[:, 0], vectors[:, 1], vectors[:, 2]
            self.ux, self.uy, self.uz, self.length = (record[:, k] for k in range(4))
            self.degenerate = degenerate.view(bool)
            return
        self.is_triangles = mesh.n_faces > 0 and mesh.is_triangle_mesh()
        if self.n_faces == 0:
            z = np.zeros(0)
            self.vx = self.vy = self.vz = self.length = self.ux = self.uy = self.uz = self._angles = z
            self.degenerate = np.zeros(0, dtype=bool)
            return
        if self.is_triangles:
            self._triangles(angles)
            return
        self._polygons()
        if self.degenerate.any():
            inv = np.zeros(self.n_faces)
            np.divide(1.0, self.length, out=inv, where=~self.degenerate)
        else:
            inv = np.divide(1.0, self.length)
        self.ux, self.uy, self.uz = self.vx * inv, self.vy * inv, self.vz * inv
        if self.degenerate.any():  # a NaN vector times 0 is NaN: degenerate normals are 0 outright
            for u in (self.ux, self.uy, self.uz):
                u[self.degenerate] = 0.0

    def _triangles(self, angles: bool):
        """Newell vectors, lengths, unit normals, degeneracy (and corner angles) of a triangle mesh.

        Faces are processed in blocks of _BLOCK: the dozen temporaries per block stay in cache and
        are reused, instead of a dozen fresh 8 MB arrays per million faces (page faults dominate
        whole-array numpy at this size).
        """
        pos = self.mesh.positions
        self._xyz = x, y, z = [np.ascontiguousarray(pos[:, k]) for k in range(3)]
        cp = self.mesh.corner_position
        tri = cp.reshape(-1, 3)
        nf = self.n_faces
        # degenerate: |N|^2 <= s^2 |e1|^2 |e2|^2. Both edges are at most the bounding box diagonal
        # D long, so only faces with |N|^2 <= s^2 D^4 can be: the exact test runs on just those
        if len(pos) > 3 * len(cp):  # mostly unused positions: the box of the used ones
            d2 = sum(float(np.ptp(comp.take(cp))) ** 2 for comp in (x, y, z))
        else:
            d2 = sum(float(np.ptp(comp)) ** 2 for comp in (x, y, z))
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
            c = tri[lo:hi]
            c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
            e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z = (row[:n] for row in e)
            t0, t1, t2 = (row[:n] for row in t)
            for comp, a, bb, d in ((x, e1x, e2x, e3x), (y, e1y, e2y, e3y), (z, e1z, e2z, e3z)):
                comp.take(c0, out=t0)
                comp.take(c1, out=a)
                comp.take(c2, out=bb)
                if angles:
                    np.subtract(bb, a, out=d)  # p2 - p1 from the positions themselves
                a -= t0
                bb -= t0
            vx, vy, vz = self.vx[lo:hi], self.vy[lo:hi], self.vz[lo:hi]
            # the same expressions as np.cross (geometry.face_vectors): equal bit for bit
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
                self.degenerate[lo + maybe] = \
                    ~(length[maybe] > (DEGENERATE_SINE * DEGENERATE_SINE) * (e11 * e22))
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
            if angles:
                # |cross| of the two edges at any corner of a triangle is |N|: only cosines differ
                out = self._angles[3 * lo:3 * hi].reshape(n, 3)
                d = t2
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
        vec = face_vectors(mesh)
        self.vx, self.vy, self.vz = (np.ascontiguousarray(vec[:, k]) for k in range(3))
        self.length = np.sqrt(self.vx * self.vx + self.vy * self.vy + self.vz * self.vz)
        # rounding bound of the Newell sum: sum of |r_i| |r_i+1| with r relative to the first corner
        p = mesh.positions[mesh.corner_position]
        rel = p - np.repeat(p[mesh.face_start[:-1]], mesh.face_degrees(), axis=0)
        r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        bound = np.add.reduceat(r * r[mesh.corner_next()], mesh.face_start[:-1])
        self.degenerate = ~(self.length > DEGENERATE_SINE * bound)

    @property
    def triangle_columns(self) -> list:
        """[c0, c1, c2] contiguous int64 (F,): the position of each triangle's corners 0, 1, 2."""
        if getattr(self, "_tri", None) is None:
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
                self._angles = _Geometry(self.mesh, angles=True, use_native=self.use_native)._angles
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

    def corner_weights(self, weight: str) -> np.ndarray | None:
        """float64 (C,) weight of each corner's face at that corner (None means all 1)."""
        if weight == "uniform":
            return None
        if weight == "area":
            area = self.area
            return np.repeat(area, 3) if self.is_triangles else area[self.corner_face]
        return self.angles

    def accumulate(self, weight: str, index: np.ndarray, n: int):
        """(sums (n, 3), total (n,), count (n,)) over the corners of non-degenerate faces, by
        index (C,): sum of weight x unit face normal, sum of weights, number of corners."""
        comps = (self.ux, self.uy, self.uz)
        proper = ~self.degenerate
        any_degenerate = not proper.all()
        sums = np.zeros((n, 3))
        if self.is_triangles:
            if index is self.mesh.corner_position:
                idx = self.triangle_columns
            else:
                idx = [np.ascontiguousarray(index[k::3]) for k in range(3)]
            if weight == "angle":
                a = self.angles.reshape(-1, 3)
                w = [a[:, k] for k in range(3)]  # strided views: multiplied into one buffer
            elif weight == "area":
                # area x unit normal is half the Newell vector: sum the vectors themselves, with
                # twice the area (|N|) as the weight (a common factor 2 changes no direction)
                w = [self.length] * 3
            else:
                w = [None] * 3
            buf = np.empty(self.n_faces)
            # a per-face weight (uniform, area) is shared by the face's three corners
            if weight == "area":
                shared = [self.vx, self.vy, self.vz]
                if any_degenerate:  # rounding-noise vectors of degenerate faces count nothing
                    shared = [np.where(proper, v, 0.0) for v in shared]
            elif weight == "uniform":
                shared = list(comps)
            else:
                shared = None
            for j, u in enumerate(comps):
                acc = np.zeros(n)
                for k in range(3):
                    acc += np.bincount(idx[k], shared[j] if shared else np.multiply(u, w[k], out=buf),
                                       minlength=n)
                sums[:, j] = acc
            count = np.zeros(n)
            for k in range(3):
                count += np.bincount(idx[k], proper if any_degenerate else None, minlength=n)
            if weight == "uniform":
                total = count
            else:
                total = np.zeros(n)
                for k in range(3):
                    np.copyto(buf, w[k])
                    if any_degenerate:
                        buf *= proper
                    total += np.bincount(idx[k], buf, minlength=n)
        else:
            cf = self.corner_face
            weights = self.corner_weights(weight)
            for j, u in enumerate(comps):
                sums[:, j] = np.bincount(index, u[cf] if weights is None else u[cf] * weights, minlength=n)
            pc = proper[cf].astype(np.float64)
            count = np.bincount(index, pc, minlength=n)
            total = count if weights is None else np.bincount(index, pc * weights, minlength=n)
        return sums, total, count


def _normalize_sums(geom: _Geometry, sums, total, count, index) -> tuple[np.ndarray, np.ndarray, int]:
    """Unit rows of sums; rows that cancelled take their largest face's normal.

    Returns (normals (n, 3), empty (n,) bool: no non-degenerate face at all -> still zero,
    number of rows that fell back to their largest face).
    """
    length = np.sqrt(np.einsum("ij,ij->i", sums, sums))
    good = (total > 0) & (length > CANCEL_TOLERANCE * total)
    if good.all():
        out = sums / length[:, None]
    else:
        out = np.zeros_like(sums)
        out[good] = sums[good] / length[good, None]
    # a row made of one face's corner alone (a flat `s off` face, a fan between two sharp edges)
    # takes that face's unit normal exactly, not its rounding after weighting and renormalizing:
    # then all corners of a flat face share one stored normal
    one = count == 1
    if one.any():
        cf = geom.corner_face
        proper = ~geom.degenerate[cf]
        corner_of = np.zeros(len(sums), dtype=np.int64)
        sel = np.flatnonzero(proper & one[index])
        corner_of[index[sel]] = sel
        rows = np.flatnonzero(one & good)
        f = cf[corner_of[rows]]
        out[rows, 0], out[rows, 1], out[rows, 2] = geom.ux[f], geom.uy[f], geom.uz[f]
    bad = np.flatnonzero(~good)
    fell_back = 0
    empty = np.zeros(len(sums), dtype=bool)
    if len(bad):
        need = np.zeros(len(sums), dtype=bool)
        need[bad] = True
        cf = geom.corner_face
        corners = np.flatnonzero(need[index] & ~geom.degenerate[cf])
        has_face = np.zeros(len(sums), dtype=bool)
        if len(corners):
            faces = cf[corners]
            bins = index[corners]
            # largest face first within each bin; ties by corner order (lexsort is stable)
            order = np.lexsort((-geom.length[faces], bins))
            bins, faces = bins[order], faces[order]
            first = np.ones(len(bins), dtype=bool)
            first[1:] = bins[1:] != bins[:-1]
            b, f = bins[first], faces[first]
            out[b] = np.stack([geom.ux[f], geom.uy[f], geom.uz[f]], axis=1)
            has_face[b] = True
            fell_back = len(b)
        empty[bad] = ~has_face[bad]
    return out, empty, fell_back


def _check_weight(weight: str) -> None:
    if weight not in WEIGHTS:
        raise ValueError(f"weight must be one of {', '.join(WEIGHTS)}, not {weight!r}")


def _check_crease(crease: float) -> float:
    crease = float(crease)
    if not 0.0 <= crease <= 180.0:
        raise ValueError(f"crease must be an angle in degrees between 0 and 180, not {crease}")
    return crease


# ---------------------------------------------------------------------------------------------
# public arrays
# ---------------------------------------------------------------------------------------------
def face_normals(mesh: Mesh) -> np.ndarray:
    """Unit face normals by Newell's method.

    Inputs:  mesh  Mesh with F faces (any polygons, also concave or slightly non-planar)
    Outputs: N     float64 (F, 3) unit normals (right-hand rule); (0, 0, 0) for degenerate faces
    """
    return _Geometry(mesh).unit


def corner_angles(mesh: Mesh) -> np.ndarray:
    """Interior (wedge) angle of each face at each corner.

    Inputs:  mesh  Mesh with C corners
    Outputs: A     float64 (C,) radians; a reflex corner of a concave polygon gets its angle > pi,
                   so the angles of a planar k-gon sum to (k - 2) pi
    """
    return _Geometry(mesh, angles=True).angles.copy()


def _vertex_normals(geom: _Geometry, weight: str) -> tuple[np.ndarray, np.ndarray, int]:
    """(normals (V, 3), only_degenerate (V,) bool: got FALLBACK_NORMAL, count of cancelled sums)."""
    mesh = geom.mesh
    native = _native() if geom.use_native else None
    if native is not None and mesh.n_faces:
        return _vertex_normals_native(native, mesh, weight)[:3]
    nv = len(mesh.positions)
    sums, total, count = geom.accumulate(weight, mesh.corner_position, nv)
    out, empty, fell_back = _normalize_sums(geom, sums, total, count, mesh.corner_position)
    if empty.any():  # positions with no proper face: unused ones stay (0, 0, 0)
        used = np.zeros(nv, dtype=bool)
        used[mesh.corner_position] = True
        empty &= used
        out[empty] = FALLBACK_NORMAL
    return out, empty, fell_back


def _vertex_normals_native(native, mesh: Mesh, weight: str):
    """(normals, only_degenerate, cancelled, degenerate faces): one native pass over the faces
    (face geometry and weighted vertex sums fused, no per-face array) and one over the vertices."""
    out, only_degenerate, cancelled, degenerate_faces = native.vertex_normals(
        mesh.corner_position, mesh.face_start, _positions(mesh), _WEIGHT_CODE[weight])
    return out, only_degenerate.view(bool), cancelled, degenerate_faces


def vertex_normals(mesh: Mesh, weight: str = "angle") -> np.ndarray:
    """One normal per position: the normalized weighted sum of its incident face normals.

    Inputs:  mesh    Mesh with V positions
             weight  "uniform" (each face 1), "area" (face area), "angle" (wedge angle at the corner)
    Outputs: N       float64 (V, 3) unit normals; (0, 0, 0) for positions no face uses
    """
    _check_weight(weight)
    native = _native()
    if native is not None and mesh.n_faces:
        return _vertex_normals_native(native, mesh, weight)[0]
    return _vertex_normals(_Geometry(mesh, angles=weight == "angle"), weight)[0]


class _Fans:
    """The corner graph: corners at one position linked across non-sharp edges; its components.

    Each corner has two link slots: slot 0 across its outgoing edge (v, next), slot 1 across its
    incoming edge (prev, v). A crossable manifold edge links, at each of its two ends, the corners
    of its two faces there. Every corner thus has at most two neighbours, the components are the
    fans (paths or cycles around a vertex), found by scipy's connected_components.
    """

    def __init__(self, geom: _Geometry, crease: float, smoothing_groups: bool):
        mesh = geom.mesh
        self.geom = geom
        nc = mesh.n_corners
        nv = len(mesh.positions)
        cp = mesh.corner_position
        nxt = mesh.corner_next()
        cf = geom.corner_face
        end = cp[nxt]

        # ---- pair the half-edges of each undirected edge (sort by edge key)
        repeated = np.flatnonzero(cp == end)  # a face repeating a position: no edge there
        if len(repeated):
            proper = np.flatnonzero(cp != end)
            a, b = cp[proper], end[proper]
        else:
            proper, a, b = np.arange(nc, dtype=np.int64), cp, end
        key = np.minimum(a, b)
        key *= nv
        key += np.maximum(a, b)
        if float(nv) * nv * max(nc, 1) < 2.0 ** 62:
            # edge key and half-edge id packed in one int64: a plain (SIMD) sort, no argsort
            key *= nc
            key += proper
            packed = np.sort(key)
            skey, shalf = np.divmod(packed, nc)
        else:
            order = np.argsort(key, kind="stable")
            skey, shalf = key[order], proper[order]
        n = len(skey)
        start = np.ones(n, dtype=bool)
        np.not_equal(skey[1:], skey[:-1], out=start[1:])
        run_start = np.flatnonzero(start)
        run_len = np.diff(np.append(run_start, n))
        self.boundary_edges = int((run_len == 1).sum())
        self.nonmanifold_edges = int((run_len > 2).sum())
        pair = run_start[run_len == 2]
        h1, h2 = shalf[pair], shalf[pair + 1]
        f1, f2 = cf[h1], cf[h2]

        # ---- which manifold edges may be crossed
        cross = f1 != f2  # a face meeting itself along an edge folds back: sharp
        any_degenerate = bool(geom.degenerate.any())
        deg1, deg2 = (geom.degenerate[f1], geom.degenerate[f2]) if any_degenerate else (None, None)
        sharp = ~cross
        if crease < 180.0:
            dot = geom.ux[f1] * geom.ux[f2] + geom.uy[f1] * geom.uy[f2] + geom.uz[f1] * geom.uz[f2]
            by_angle = dot < np.cos(np.radians(crease))
            if any_degenerate:  # a degenerate face has no direction: never sharp by angle
                by_angle &= ~deg1 & ~deg2
            sharp |= by_angle
        groups = _smoothing_groups(mesh) if smoothing_groups else None
        if groups is not None:
            g1, g2 = groups[f1], groups[f2]
            sharp |= (g1 != g2) | (g1 == 0)  # `s off` (0) is flat: every edge of it is sharp
        self.sharp_edges = int(sharp.sum())
        cross = ~sharp

        # ---- corner links; nbr[2c + slot] is the neighbour of corner c in that slot (c: none)
        nbr = np.empty(2 * nc, dtype=np.int64)
        nbr[0::2] = np.arange(nc)
        nbr[1::2] = nbr[0::2]
        self._mixed = None
        if any_degenerate:
            # a degenerate corner joins others only through degenerate corners; where it touches a
            # proper fan it is recorded for adoption (linking it would join fans through it)
            mixed = cross & (deg1 ^ deg2)
            self._mixed = (h1[mixed], h2[mixed], deg1[mixed])
            cross &= ~(deg1 ^ deg2)
        h1, h2 = h1[cross], h2[cross]
        n1, n2 = nxt[h1], nxt[h2]
        opposite = cp[h1] != cp[h2]  # consistently oriented: h1 = (a, b), h2 = (b, a)
        if opposite.all():
            # at a: h1 (slot 0) and next(h2) (slot 1); at b: next(h1) (slot 1) and h2 (slot 0)
            nbr[2 * h1] = n2
            nbr[2 * n2 + 1] = h1
            nbr[2 * h2] = n1
            nbr[2 * n1 + 1] = h2
        else:
            same = ~opposite
            o1, o2, m1, m2 = h1[opposite], h2[opposite], n1[opposite], n2[opposite]
            nbr[2 * o1], nbr[2 * m2 + 1], nbr[2 * o2], nbr[2 * m1 + 1] = m2, o1, m1, o2
            # same direction (faces disagree on orientation): at a: h1 and h2 (slot 0 both);
            # at b: next(h1) and next(h2) (slot 1 both)
            s1, s2, t1, t2 = h1[same], h2[same], n1[same], n2[same]
            nbr[2 * s1], nbr[2 * s2], nbr[2 * t1 + 1], nbr[2 * t2 + 1] = s2, s1, t2, t1
        # a face repeating a position (v, v): its two corners at v are one wedge
        nbr[2 * repeated] = nxt[repeated]
        nbr[2 * nxt[repeated] + 1] = repeated

        if nc == 0:
            self.n_labels, self.labels = 0, np.zeros(0, dtype=np.int64)
            return
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        # Canonical CSR rows built directly (sorted, no self link, no repeat: two faces sharing
        # both edges at a vertex link the same pair twice), so scipy need not sort or copy.
        # The graph is symmetric by construction, so its strong components are its components
        # (and the strong algorithm needs no transposed copy).
        pairs = nbr.reshape(nc, 2)
        own = np.arange(nc)
        lo_n = np.minimum(pairs[:, 0], pairs[:, 1])
        hi_n = np.maximum(pairs[:, 0], pairs[:, 1])
        keep = np.stack([lo_n != own, (hi_n != own) & (hi_n != lo_n)], axis=1)
        index_dtype = np.int32 if 2 * nc < 2 ** 31 - 1 else np.int64
        indptr = np.zeros(nc + 1, dtype=index_dtype)
        np.cumsum(keep.sum(axis=1), out=indptr[1:])
        indices = np.stack([lo_n, hi_n], axis=1)[keep].astype(index_dtype)
        graph = csr_matrix((np.ones(len(indices)), indices, indptr), shape=(nc, nc))
        graph.has_canonical_format = True
        self.n_labels, labels = connected_components(graph, directed=True, connection="strong")
        self.labels = labels.astype(np.int64)

    def adopt(self) -> tuple[np.ndarray, np.ndarray]:
        """(fan (C,), orphan (n_labels,) bool): degenerate corners take a neighbouring fan's label.

        orphan marks labels of degenerate corners that touch no fan (they get a vertex normal).
        """
        labels = self.labels
        geom = self.geom
        deg_corner = geom.degenerate[geom.corner_face] if geom.n_faces else np.zeros(0, bool)
        orphan = np.zeros(self.n_labels, dtype=bool)
        if not deg_corner.any():
            return labels, orphan
        # at each end of a mixed edge: the degenerate face's corner and the proper face's corner
        h1, h2, first_degenerate = self._mixed
        cp = geom.mesh.corner_position
        nxt = geom.mesh.corner_next()
        at_a1, at_b1 = h1, nxt[h1]
        at_a2 = np.where(cp[h2] == cp[h1], h2, nxt[h2])
        at_b2 = np.where(cp[h2] == cp[h1], nxt[h2], h2)
        c1 = np.concatenate([at_a1, at_b1])
        c2 = np.concatenate([at_a2, at_b2])
        d = np.concatenate([first_degenerate, first_degenerate])
        dcorner, ncorner = np.where(d, c1, c2), np.where(d, c2, c1)
        adopted = np.full(self.n_labels, np.iinfo(np.int64).max)
        np.minimum.at(adopted, labels[dcorner], labels[ncorner])
        deg_label = np.zeros(self.n_labels, dtype=bool)
        deg_label[labels[deg_corner]] = True
        take = deg_label & (adopted != np.iinfo(np.int64).max)
        orphan = deg_label & ~take
        remap = np.arange(self.n_labels)
        remap[take] = adopted[take]
        return remap[labels], orphan


def _smoothing_groups(mesh: Mesh) -> np.ndarray | None:
    """The face smoothing groups, or None when they say nothing (every face has group 0)."""
    groups = mesh.face_smoothing
    if len(groups) == 0 or not groups.any():
        return None
    return groups


def corner_fans(mesh: Mesh, crease: float = 180.0, smoothing_groups: bool = True) -> tuple[int, np.ndarray]:
    """The smoothing fan of each corner: corners at one position not separated by a sharp edge.

    Inputs:  mesh              Mesh with C corners
             crease            degrees: edges whose face normals differ by more are sharp
             smoothing_groups  edges between different `s` groups (or of an `s off` face) are sharp
             (boundary and non-manifold edges are always sharp)
    Outputs: n_fans            number of fan labels
             fan               int64 (C,) fan of each corner, in [0, n_fans); a corner of a
                               degenerate face carries the label of the fan it joins
    """
    crease = _check_crease(crease)
    native = _native()
    if native is not None and mesh.n_corners:
        fan_normals, fan, _ = _fans_native(native, mesh, "uniform", crease, smoothing_groups, False)
        return len(fan_normals), fan
    geom = _Geometry(mesh)
    fan_normals, fan, _ = _corner_normals(geom, "uniform", crease, smoothing_groups)
    return len(fan_normals), fan.astype(np.int64, copy=False)


# Normals are scale-invariant, their computation is not: Newell vectors are products of two
# coordinate differences and the degeneracy test compares their squares (4th powers of the
# coordinates), which overflow from 1e77 on and underflow below 1e-77 (a face of 1e-5 of a mesh at
# 1e-70). A mesh whose largest coordinate is outside [2^-16, 2^16] is computed at a power-of-two
# scale that brings it into [0.5, 1): exact (no rounding changes), so its normals are bit for bit
# those of the same mesh at unit scale. Inside the window every test is relative and the result is
# the same bit for bit as after rescaling, so the copy is spared.
_SCALE_WINDOW = 16


def _positions(mesh: Mesh) -> np.ndarray:
    """float64 (V, 3) contiguous positions, rescaled by a power of two when out of the window."""
    p = np.ascontiguousarray(mesh.positions, dtype=np.float64).reshape(-1, 3)
    k = scale_exponent(p)
    return np.ldexp(p, -k) if abs(k) > _SCALE_WINDOW else p


def _unit_mesh(mesh: Mesh) -> Mesh:
    """The mesh with _positions(mesh) (itself when the positions need no rescaling)."""
    k = scale_exponent(mesh.positions)
    return mesh if abs(k) <= _SCALE_WINDOW else mesh.replace(positions=_positions(mesh))


def _native():
    """The compiled fan kernel (ops/_normals.pyx), or None when the extension is not built."""
    return load_native("meshtool.ops._normals", required=False)


_WEIGHT_CODE = {"uniform": 0, "area": 1, "angle": 2}


def _fans_native(native, mesh: Mesh, weight: str, crease: float, smoothing_groups: bool,
                 dedup: bool, geom: _Geometry | None = None, corner_rows: bool = False,
                 threads: int = 0):
    """(normals (n, 3), row (C,) int64, stats) from the native kernel (ops/_normals.pyx).

    geom None: the kernel computes the face geometry itself, in its first pass. dedup: normals
    holds each distinct normal once (-0 as 0), else one row per fan. corner_rows: normals is
    each corner's normal (C, 3), row is empty. threads: 0 lets the kernel choose (1 or 2).
    """
    groups = _smoothing_groups(mesh) if smoothing_groups else None
    if geom is None:
        record, degenerate, angles = np.zeros((0, 4)), np.zeros(0, np.uint8), np.zeros(0)
    else:
        record, degenerate = geom.record, geom.degenerate.view(np.uint8)
        angles = np.ascontiguousarray(geom.angles) if weight == "angle" else np.zeros(0)
    row, table, (fans, cancelled, fallback, sharp, boundary, nonmanifold, degenerate_faces) = \
        native.corner_fans(
            mesh.corner_position, mesh.face_start, _positions(mesh), record, degenerate, angles,
            np.zeros(0, np.int32) if groups is None else np.ascontiguousarray(groups, np.int32),
            float(np.cos(np.radians(crease))), crease < 180.0, _WEIGHT_CODE[weight], dedup,
            threads, corner_rows)
    stats = {"fans": fans, "cancelled": cancelled, "fallback": fallback, "sharp_edges": sharp,
             "boundary_edges": boundary, "nonmanifold_edges": nonmanifold,
             "degenerate_faces": degenerate_faces}
    return table, row, stats


def _corner_normals_native(native, geom: _Geometry, weight: str, crease: float,
                           smoothing_groups: bool):
    fan_normals, fan, stats = _fans_native(native, geom.mesh, weight, crease, smoothing_groups,
                                           False, geom)
    del stats["degenerate_faces"]
    return fan_normals, fan, stats


def _fill_orphans(geom, weight, fan_normals, orphan, labels, stats):
    """Fans of degenerate corners touching no proper fan take their vertex's normal."""
    vnormals, only_degenerate, _ = _vertex_normals(geom, weight)
    label_vertex = np.zeros(len(fan_normals), dtype=np.int64)
    label_vertex[labels] = geom.mesh.corner_position  # every corner of a fan is at one vertex
    at = label_vertex[orphan]
    fan_normals[orphan] = vnormals[at]
    stats["fallback"] = int(np.unique(at[only_degenerate[at]]).size)


def _corner_normals(geom: _Geometry, weight: str, crease: float, smoothing_groups: bool,
                    use_native: bool = True):
    """(fan normals (n, 3), fan (C,), stats): the native kernel, or the numpy reference."""
    native = _native() if use_native else None
    if native is not None and geom.mesh.n_corners:
        return _corner_normals_native(native, geom, weight, crease, smoothing_groups)
    fans = _Fans(geom, crease, smoothing_groups)
    fan, orphan = fans.adopt()
    sums, total, count = geom.accumulate(weight, fans.labels, fans.n_labels)
    fan_normals, empty, fell_back = _normalize_sums(geom, sums, total, count, fans.labels)
    stats = {"fans": int(fans.n_labels - (empty & ~orphan).sum()), "cancelled": fell_back,
             "fallback": 0, "sharp_edges": fans.sharp_edges, "boundary_edges": fans.boundary_edges,
             "nonmanifold_edges": fans.nonmanifold_edges}
    if orphan.any():
        _fill_orphans(geom, weight, fan_normals, orphan, fans.labels, stats)
    return fan_normals, fan, stats


def corner_normals(mesh: Mesh, weight: str = "angle", crease: float = 180.0,
                   smoothing_groups: bool = True) -> np.ndarray:
    """Split normals: one per corner, averaged over the corner's fan only.

    Inputs:  mesh, weight, crease, smoothing_groups  as in corner_fans / vertex_normals
    Outputs: N  float64 (C, 3) unit normal of each corner
    """
    _check_weight(weight)
    crease = _check_crease(crease)
    native = _native()
    if native is not None and mesh.n_corners:
        # the kernel writes each corner's row itself, in its (threaded) vertex pass
        return _fans_native(native, mesh, weight, crease, smoothing_groups, False,
                            corner_rows=True)[0]
    geom = _Geometry(mesh, angles=weight == "angle")
    fan_normals, fan, _ = _corner_normals(geom, weight, crease, smoothing_groups)
    return fan_normals[fan]


def angular_deviation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """float64 (n,) angle in degrees between the rows of a and b (n, 3) (robust for tiny angles)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    cr = np.cross(a, b)
    return np.degrees(np.arctan2(np.sqrt(np.einsum("ij,ij->i", cr, cr)), np.einsum("ij,ij->i", a, b)))


# ---------------------------------------------------------------------------------------------
# the mesh operation
# ---------------------------------------------------------------------------------------------
def _row_hash32(bits: np.ndarray) -> np.ndarray:
    """int64 (n,) a 32-bit hash in [0, 2^32) of each row of bits (n, 3) uint64."""
    h = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
    h ^= bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
    h ^= bits[:, 2] * np.uint64(0x165667B19E3779F9)
    h ^= h >> np.uint64(29)
    return (h >> np.uint64(32)).astype(np.int64)


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unique rows in order of first appearance, inverse (n,)), rows compared bit for bit
    (-0.0 as +0.0): the native hash table of ops/_normals when built, else the numpy sort below."""
    native = _native()
    if native is None:  # pragma: no cover - a source checkout without `make build`
        return _unique_rows_numpy(rows)
    return native.unique_rows(np.ascontiguousarray(rows, dtype=np.float64).reshape(-1, 3))


def _unique_rows_numpy(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unique rows in order of first appearance, inverse (n,)), rows compared bit for bit.

    -0.0 is folded into +0.0 first. Rows are hashed to 32 bits and sorted with their index packed
    into one int64 (a plain sort, much faster than lexsort); rows whose hashes collide are then
    told apart exactly.
    """
    rows = np.ascontiguousarray(rows, dtype=np.float64) + 0.0
    n = len(rows)
    if n == 0:
        return rows.reshape(0, 3), np.zeros(0, dtype=np.int64)
    bits = rows.view(np.uint64)
    h32 = _row_hash32(bits)
    order = np.sort((h32 << 32) | np.arange(n, dtype=np.int64)) & 0xFFFFFFFF
    hs = h32[order]
    same_hash = np.zeros(n, dtype=bool)
    np.equal(hs[1:], hs[:-1], out=same_hash[1:])
    # rows can only be equal where their hashes are: compare just those neighbours
    same_row = np.zeros(n, dtype=bool)
    at = np.flatnonzero(same_hash)
    same_row[at] = (bits[order[at]] == bits[order[at - 1]]).all(axis=1)
    if (same_hash & ~same_row).any():
        # a collision (or rows interleaved within a hash run): sort the affected runs exactly
        run = np.cumsum(~same_hash) - 1
        bad_run = np.zeros(run[-1] + 1, dtype=bool)
        bad_run[run[same_hash & ~same_row]] = True
        sel = np.flatnonzero(bad_run[run])
        sub = order[sel]
        sb = bits[sub]
        # primary key: the hash as the packed sort saw it (signed), so the runs stay where they are
        sub = sub[np.lexsort((sub, sb[:, 2], sb[:, 1], sb[:, 0], h32[sub] << 32))]
        order[sel] = sub  # the runs are contiguous in `order`, so they can be rewritten in place
        same_row[at] = (bits[order[at]] == bits[order[at - 1]]).all(axis=1)
    new = ~same_row
    new[0] = True
    group_sorted = np.cumsum(new) - 1
    first = order[new]  # smallest index of each group: within a group, order is by index
    # rank groups by first appearance without another sort: mark first indices, count them
    is_first = np.zeros(n, dtype=bool)
    is_first[first] = True
    rank_at = np.cumsum(is_first) - 1
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = rank_at[first][group_sorted]
    return rows[is_first], inverse


def _assign(mesh: Mesh, candidates: np.ndarray, corner_row: np.ndarray, keep: bool,
            all_used: bool = False) -> Mesh:
    """The mesh with corner normals candidates[corner_row], each distinct normal stored once.

    keep: corners that already have a normal keep it (and the normal table keeps its entries and
    their order); new normals equal to an existing entry reuse it, others are appended.
    """
    if all_used and not keep:  # every candidate is some corner's (fans): no compaction needed
        table, inverse = _unique_rows(candidates)
        return mesh.replace(normals=table, corner_normal=inverse[corner_row])
    fill = np.flatnonzero(mesh.corner_normal < 0) if keep else None
    rows = corner_row if fill is None else corner_row[fill]
    # only the candidate rows some corner uses go into the table (a scatter, not a sort)
    used = np.zeros(len(candidates), dtype=bool)
    used[rows] = True
    if not keep and used.all():  # the usual case (every fan is some corner's): no compaction
        table, inverse = _unique_rows(candidates)
        return mesh.replace(normals=table, corner_normal=inverse[corner_row])
    used_rows = np.flatnonzero(used)
    compact = np.cumsum(used) - 1
    if not keep:
        table, inverse = _unique_rows(candidates[used_rows])
        return mesh.replace(normals=table, corner_normal=inverse[compact[corner_row]])
    old = mesh.normals
    n_old = len(old)
    table, inverse = _unique_rows(np.concatenate([old, candidates[used_rows]]))
    # a value's first occurrence is an old entry whenever one exists (old rows come first)
    first = np.empty(len(table), dtype=np.int64)
    first[inverse[::-1]] = np.arange(len(inverse) - 1, -1, -1)
    is_new = first >= n_old
    new_index = np.where(is_new, n_old + np.cumsum(is_new) - 1, first)
    corner_normal = mesh.corner_normal.copy()
    corner_normal[fill] = new_index[inverse[n_old:]][compact[rows]]
    appended = table[is_new]
    return mesh.replace(normals=np.concatenate([old, appended]), corner_normal=corner_normal)


def normals_with_report(mesh: Mesh, weight: str = "angle", crease: float = 180.0,
                        smoothing_groups: bool = True, mode: str = "corner",
                        keep: bool = False) -> tuple[Mesh, dict]:
    """normals() and a report dict (counts: faces, degenerate_faces, fans, distinct normals, ...)."""
    _check_weight(weight)
    crease = _check_crease(crease)
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    report = {"mode": mode, "weight": weight, "crease": crease,
              "smoothing_groups": bool(smoothing_groups and _smoothing_groups(mesh) is not None),
              "faces": mesh.n_faces, "corners": mesh.n_corners, "degenerate_faces": 0}
    if mesh.n_faces == 0:
        out = mesh if keep else mesh.replace(normals=np.zeros((0, 3)))
        report.update(normals=len(out.normals), corners_set=0, fans=0, sharp_edges=0,
                      boundary_edges=0, nonmanifold_edges=0)
        return out, report
    native = _native()
    if native is not None and mode != "face":
        # the native kernels compute the face geometry in their own first pass
        if mode == "corner":
            # without --keep the kernel stores each distinct normal once itself
            candidates, corner_row, cstats = _fans_native(native, mesh, weight, crease,
                                                          smoothing_groups, not keep)
            report["degenerate_faces"] = cstats.pop("degenerate_faces")
            report.update(cstats)
        else:
            candidates, only_degenerate, cancelled, report["degenerate_faces"] = \
                _vertex_normals_native(native, mesh, weight)
            corner_row = mesh.corner_position
            report.update(cancelled=cancelled, fallback=int(only_degenerate.sum()))
        if mode == "corner" and not keep:
            out = mesh.replace(normals=candidates, corner_normal=corner_row)
        else:
            out = _assign(mesh, candidates, corner_row, keep, all_used=mode == "corner")
        return _finish(mesh, out, report, keep)
    geom = _Geometry(mesh, angles=weight == "angle")
    report["degenerate_faces"] = int(geom.degenerate.sum())
    if mode == "face":
        candidates = geom.unit
        corner_row = geom.corner_face.copy()
        deg_corner = np.flatnonzero(geom.degenerate[corner_row])
        if len(deg_corner):
            # a degenerate face has no direction of its own: its corners take their vertex normals
            vnormals, only_degenerate, cancelled = _vertex_normals(geom, weight)
            corner_row[deg_corner] = len(candidates) + mesh.corner_position[deg_corner]
            candidates = np.concatenate([candidates, vnormals])
            report.update(cancelled=cancelled, fallback=int(only_degenerate.sum()))
    elif mode == "vertex":
        candidates, only_degenerate, cancelled = _vertex_normals(geom, weight)
        corner_row = mesh.corner_position
        report.update(cancelled=cancelled, fallback=int(only_degenerate.sum()))
    else:
        candidates, corner_row, cstats = _corner_normals(geom, weight, crease, smoothing_groups)
        report.update(cstats)
    # fans from the native kernel are all used; the numpy path leaves adopted labels unused
    all_used = mode == "corner" and len(candidates) == report["fans"]
    out = _assign(mesh, candidates, corner_row, keep, all_used=all_used)
    return _finish(mesh, out, report, keep)


def _finish(mesh: Mesh, out: Mesh, report: dict, keep: bool) -> tuple[Mesh, dict]:
    report["normals"] = len(out.normals)
    report["corners_set"] = int((mesh.corner_normal < 0).sum()) if keep else mesh.n_corners
    if report.get("fallback"):
        n = report["fallback"]
        warn(f"{n} {'vertex has' if n == 1 else 'vertices have'} only degenerate faces: given the "
             "fallback normal (0, 0, 1)")
    return out, report


def normals(mesh: Mesh, weight: str = "angle", crease: float = 180.0, smoothing_groups: bool = True,
            mode: str = "corner", keep: bool = False) -> Mesh:
    """The mesh with a normal on every corner (positions, texcoords, faces, all else unchanged).

    Inputs:  mesh              Mesh (any polygons)
             weight            "uniform" | "area" | "angle" (default): face weight at a corner
             crease            degrees in [0, 180]; default 180 (no edge is sharp by angle)
             smoothing_groups  honor `s` groups (default True; see the module docstring)
             mode              "corner": split normals, one per fan (default);
                               "vertex": one per position; "face": one per face (flat shading)
             keep              leave corners that already have a normal alone, fill only the rest
    Outputs: Mesh whose `normals` holds each distinct normal once and whose corner_normal is set on
             every corner; no NaN and no zero-length normal
    """
    return normals_with_report(mesh, weight, crease, smoothing_groups, mode, keep)[0]
