"""Boolean operations (union, intersection, difference) of closed meshes, keeping what the OBJ said.

manifold3d does the geometry; this module does everything around it that other tools lose: per-corner
texture coordinates and normals, and per-face objects, groups, materials and smoothing groups.

    csg(op, meshes, fix_orientation=False, sources=None, timings=None) -> Mesh
      op          "union" | "intersection" | "difference" (difference: the first minus all the rest)
      meshes      sequence of >= 1 Mesh, each a closed, consistently oriented 2-manifold by positions
                  (a UV or normal seam is not a hole); polygons are triangulated first
      sources     names for error messages (file names), default "input 1", "input 2", ...
      timings     optional dict that receives seconds per phase: prepare, manifold_in, boolean,
                  manifold_out, assemble
      returns     a closed triangle Mesh

How attributes travel. Every input corner is a (position, texcoord, normal) tuple; each unique tuple
becomes one manifold3d vertex whose properties are

    x y z | u v [w] | nx ny nz | r g b | tuple id
    (texcoord, normal and colour channels only when some input has them)

and manifold3d's merge vectors map the attribute-split copies of one position back to one vertex, so
the manifold is closed by positions while seams stay seams. manifold3d interpolates the properties on
the vertices it creates along the cut from the triangle they lie on (barycentrically, per side of
the cut: each side keeps its own normals, so the crease is sharp). The tuple id channel recognises
the vertices that came through unchanged (id integral and every other channel bit-identical to that
input tuple): their corners get the input's own texcoord and normal entries back, so the uncut part
keeps its exact values and its index structure. Each input gets its own original id (reserve_ids),
and each input triangle its face id, so every output triangle names the input face it came from and
takes that face's object, group, material and smoothing group.

Normals of faces from a subtracted mesh are flipped (they now face into the cavity). Normals created
along the cut are the interpolated normals of the face they came from, renormalised: unlike normals
recomputed from the cut faces' geometry, they continue the input's own smooth shading, and they are
split across the cut curve (one per side), so the crease is sharp. Faces from an input without
normals, in a result where other faces have them, get split normals computed over just those faces
(meshtool.ops.normals.corner_normals, crease FILL_CREASE_DEGREES), so the crease stays sharp there
too and every face of the result has normals.

How inputs are checked. A polygon input is checked as written, then triangulated and checked again
(half_edges_paired: every edge used exactly twice, once each way). A triangle input is checked by
manifold3d's own half-edge build, which runs anyway: it reports an open or inconsistently oriented
surface, and it repairs the rest (non-manifold edges, faces glued back to back) by changing the
counts, so no error and as many triangles, positions and 3F/2 edges as the input has means the
input passes (_manifold_kept). Whenever anything differs, the exact test runs and says what is
wrong (or that nothing is: two sheets touching at one position are accepted, as before).

Scale. manifold3d computes in float64 but its predicates multiply coordinates (and it
interpolates the properties barycentrically): with cubes at 1e77 or 1e-100 it returns wrong
triangles, at 1e150 NaN volumes, at 1e300 NaN texcoords. Inputs whose largest coordinate
magnitude lies outside [2^-32, 2^32] are therefore handed to it scaled by the power of two that
brings that magnitude into [0.5, 1), and the result is scaled back by the inverse power: both
exact (multiplying by 2^k rounds nothing), so a boolean at 1e300 is exactly the boolean at unit
scale, scaled. What scaling cannot fix is refused (InputError, exit 3): an input whose extent is
below MIN_RELATIVE_EXTENT (1e-9) of the largest coordinate magnitude of all inputs, where
manifold3d's precision (1e-12 of that magnitude: it merges and collapses below it) leaves it fewer
than three digits (a 1e-13 cube beside a unit one collapses).

Cost. Every pass over corners or property vertices is numpy or one of the loops in
meshtool.ops._csg (the base tuples, the half-edge test, the property rows, the pass-through test,
the stable face order and the corner labels); the arrays handed to manifold3d are of exactly the
dtypes its binding takes, and what it hands back as Python lists is packed with array.array.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.native import load as load_native
from ..core.topology import EdgeTopology
from ..errors import InputError, warn
from ..mesh import Mesh

OPS = ("union", "intersection", "difference")
# edges sharper than this get split normals where csg fills in normals for faces without them
FILL_CREASE_DEGREES = 60.0

_I64 = np.int64
_I32 = np.int32
# coordinates of largest magnitude inside [2^-SCALE_WINDOW, 2^SCALE_WINDOW] go to manifold3d as
# they are (it is exact there: measured up to 1e50 and down to 1e-50); others are rescaled
SCALE_WINDOW = 32
# an input smaller than this relative to the largest coordinate magnitude is refused
MIN_RELATIVE_EXTENT = 1e-9


# ---------------------------------------------------------------------------------------- helpers
def _native():
    return load_native("meshtool.ops._csg")


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def flip_faces(mesh: Mesh) -> Mesh:
    """The same triangle mesh with every face's corner order reversed (normals unchanged)."""
    changes = {}
    for name in ("corner_position", "corner_texcoord", "corner_normal"):
        changes[name] = getattr(mesh, name).reshape(-1, 3)[:, ::-1].ravel().copy()
    return mesh.replace(**changes)


def check_closed(mesh: Mesh, source: str) -> EdgeTopology:
    """Raise InputError unless the faces form a closed, consistently oriented 2-manifold.

    mesh    Mesh (any polygons), checked by positions (texcoord/normal seams are not boundaries)
    source  name for the message, e.g. the file name
    """
    if mesh.n_faces == 0:
        raise InputError("no faces; a closed surface is required", source)
    topo = EdgeTopology(mesh)
    boundary = len(topo.boundary_edges())
    nonmanifold = len(topo.nonmanifold_edges())
    if boundary or nonmanifold:
        parts = []
        if boundary:
            parts.append(_plural(boundary, "boundary edge"))
        if nonmanifold:
            parts.append(_plural(nonmanifold, "non-manifold edge"))
        raise InputError(", ".join(parts) + "; a closed surface is required", source)
    if not topo.consistently_oriented():
        fwd = np.bincount(topo.half_edge_edge, weights=topo.half_edge_forward, minlength=len(topo.edges))
        bad = int((fwd != 1).sum())
        raise InputError(f"{_plural(bad, 'edge')} used twice in the same direction; the faces are not "
                         "consistently oriented (a closed, oriented surface is required)", source)
    return topo


def _merge_names(meshes: list[Mesh], attr: str) -> tuple[list[str], list[np.ndarray]]:
    """The union of the name tables `attr` (in order of appearance) and each mesh's index remap."""
    names: list[str] = []
    index: dict[str, int] = {}
    remaps = []
    for m in meshes:
        table = getattr(m, attr)
        remap = np.empty(len(table) + 1, dtype=_I32)  # slot -1 (last) maps "none" to -1
        remap[-1] = -1
        for i, name in enumerate(table):
            if name not in index:
                index[name] = len(names)
                names.append(name)
            remap[i] = index[name]
        remaps.append(remap)
    return names, remaps


# ---------------------------------------------------------------------------------------- layout
@dataclass
class _Layout:
    """Column layout of the manifold3d vertex properties shared by all inputs."""

    tex_dim: int        # 0 (no texcoords), 2 or 3
    has_normals: bool
    has_colors: bool

    @property
    def tex(self) -> slice:
        return slice(3, 3 + self.tex_dim)

    @property
    def normal(self) -> slice:
        s = 3 + self.tex_dim
        return slice(s, s + 3 if self.has_normals else s)

    @property
    def color(self) -> slice:
        s = self.normal.stop
        return slice(s, s + 3 if self.has_colors else s)

    @property
    def tuple_id(self) -> int:
        return self.color.stop

    @property
    def n_prop(self) -> int:
        return self.tuple_id + 1


@dataclass
class _Input:
    """One input, triangulated and checked, as manifold3d vertex tuples."""

    mesh: Mesh              # triangle mesh
    tuple_position: np.ndarray   # int64 (U,) per manifold vertex: position index
    tuple_texcoord: np.ndarray   # int64 (U,) texcoord index or -1
    tuple_normal: np.ndarray     # int64 (U,) normal index or -1
    tri_verts: np.ndarray        # int64 (F, 3) manifold vertex of each corner
    merge_from: np.ndarray       # int64 (M,)
    merge_to: np.ndarray         # int64 (M,)
    face_has_texcoord: np.ndarray  # bool (F,)
    face_has_normal: np.ndarray    # bool (F,)


def _drop_repeated(tri: Mesh, source: str) -> Mesh:
    """The triangles that name one position twice dropped (no area; an edge used both ways)."""
    t = tri.corner_position.reshape(-1, 3)
    repeated = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2])
    if not repeated.any():
        return tri
    warn(f"{source}: {_plural(int(repeated.sum()), 'degenerate triangle')} (a position repeated) dropped")
    return tri.select_faces(~repeated)


def _triangles(mesh: Mesh, source: str) -> Mesh:
    """The input as the triangle mesh handed to manifold3d: triangulated, triangles that repeat a
    position dropped, checked closed and consistently oriented (InputError saying what is wrong).

    A polygon mesh is checked as the user wrote it first (the message counts its own edges). If it
    is closed, triangulate keeps it closed where a choice of diagonals allows (two quads folded
    against each other take their other diagonals: triangulate.untangle_diagonals).
    """
    if mesh.n_lines or mesh.n_points:
        warn(f"{source}: {_plural(mesh.n_lines, 'line')} and {_plural(mesh.n_points, 'point')} "
             "dropped (csg works on faces)")
    if mesh.is_triangle_mesh():
        # a triangle naming a position twice fails the test (its half-edge a -> a): a closed input
        # needs no pass of its own looking for them
        if closed_oriented(mesh.corner_position.reshape(-1, 3), len(mesh.positions)):
            return mesh
        tri = _drop_repeated(mesh, source)
        if not closed_oriented(tri.corner_position.reshape(-1, 3), len(tri.positions)):
            check_closed(tri, source)  # raises, saying what is wrong
            raise InputError("not a closed, oriented surface", source)
        return tri
    cp = mesh.corner_position
    nxt = cp[mesh.corner_next()]
    keep = cp != nxt  # a repeated consecutive corner is no edge
    if mesh.n_faces == 0 or not half_edges_paired(cp[keep], nxt[keep], len(mesh.positions)):
        check_closed(mesh, source)
        raise InputError("not a closed, oriented surface", source)
    from .triangulate import triangulate

    # triangulate keeps a closed polygon mesh closed (a quad diagonal that is also an edge or
    # diagonal elsewhere, as in two quads folded onto each other, is replaced by another cut)
    checked = _drop_repeated(triangulate(mesh), source)
    if closed_oriented(checked.corner_position.reshape(-1, 3), len(checked.positions)):
        return checked
    try:
        check_closed(checked, source)
    except InputError as exc:
        raise InputError(f"{exc.message} after triangulating its polygons", source) from None
    raise InputError("not a closed, oriented surface after triangulating its polygons", source)


def _triangles_for_manifold(mesh: Mesh, source: str) -> tuple[Mesh, bool]:
    """(_triangles(mesh, source), checked True): every input is checked closed and oriented before
    manifold3d sees it. Handing a triangle input on unchecked (and asking _manifold_kept afterwards)
    crashed the interpreter: manifold3d 3.5.4 dies of SIGSEGV in Manifold(Mesh64) on some inputs
    it should reject, such as a closed tetrahedron plus one triangle hanging at one of its vertices
    (fuzz/regressions/csg_dangling_triangle_segfault.obj)."""
    return _triangles(mesh, source), True


def _manifold_kept(man, inp: _Input) -> bool:
    """True when manifold3d took the triangles as they are: no error, and as many triangles, vertices
    (positions) and edges (3 F / 2) as the input has. Then every edge is used exactly twice, once
    each way: manifold3d reports an open or inconsistently oriented surface as NotManifold, and
    what it repairs instead changes a count (an edge used by four faces: its vertices are split;
    a face used both ways: the pair is removed; a position where two sheets touch: split)."""
    n_tri = len(inp.tri_verts)
    n_positions = len(inp.tuple_position) - len(inp.merge_from)
    return (man.status().name == "NoError" and man.num_tri() == n_tri and man.num_vert() == n_positions
            and 2 * man.num_edge() == 3 * n_tri)


def prepare_input(mesh: Mesh, source: str = "input", fix_orientation: bool = False) -> Mesh:
    """The triangle mesh csg hands to manifold3d: triangulated, degenerate triangles dropped, checked
    closed and oriented, flipped if inside out and fix_orientation (for references and tests)."""
    from ..core.geometry import signed_volume

    tri = _triangles(mesh, source)
    volume = signed_volume(tri)
    if volume < 0:
        if not fix_orientation:
            raise InputError(f"inside out (signed volume {volume:.6g}); use --fix-orientation to "
                             "flip it", source)
        tri = flip_faces(tri)
    return tri


def closed_oriented(triangles: np.ndarray, n_positions: int) -> bool:
    """True when every edge of the triangles is used exactly twice, once in each direction.

    triangles    int64 (F, 3) position indices, no triangle naming a position twice
    n_positions  V
    """
    if len(triangles) == 0:
        return False
    # each corner's half-edge ends at the next corner of its triangle: the kernel reads that off
    return _native().half_edges_paired(np.ascontiguousarray(triangles, dtype=_I64).ravel(), None,
                                       int(n_positions))


def half_edges_paired(a: np.ndarray, b: np.ndarray, n_positions: int) -> bool:
    """True when the half-edges a[i] -> b[i] (int64 (H,), a != b) pair up: every undirected edge
    used exactly twice, once in each direction (closed, edge-manifold, consistently oriented).

    Native (meshtool.ops._csg): each position's out-going half-edges sorted by destination, then no
    directed edge twice and every half-edge's reverse present. The quick test of what check_closed
    explains in detail when it fails.
    """
    return _native().half_edges_paired(np.ascontiguousarray(a, dtype=_I64),
                                       np.ascontiguousarray(b, dtype=_I64), int(n_positions))


def _faces_with_all(corner_index: np.ndarray, wanted: bool) -> np.ndarray:
    """bool (F,) triangles whose three corners all have the attribute (corner_index >= 0)."""
    if not wanted:
        return np.zeros(len(corner_index) // 3, dtype=bool)
    if len(corner_index) == 0 or corner_index.min() >= 0:  # no boolean temporary for the usual case
        return np.ones(len(corner_index) // 3, dtype=bool)
    has = corner_index >= 0
    return has[0::3] & has[1::3] & has[2::3]


def _tuples(tri: Mesh, layout: _Layout) -> _Input:
    cp = tri.corner_position
    nv = len(tri.positions)
    face_has_t = _faces_with_all(tri.corner_texcoord, bool(layout.tex_dim))
    face_has_n = _faces_with_all(tri.corner_normal, layout.has_normals)
    # a corner of a face without a full set of texcoords (normals) gets none: fewer tuples
    ct, cn = tri.corner_texcoord, tri.corner_normal
    if not face_has_t.all():
        ct = np.where(np.repeat(face_has_t, 3), ct, -1)
    if not face_has_n.all():
        cn = np.where(np.repeat(face_has_n, 3), cn, -1)
    # The base tuple of a position is the (position, texcoord, normal) of its first corner; only
    # corners that differ from it (seams) search for their own tuple. No sort over all corners.
    ct, cn = np.ascontiguousarray(ct, dtype=_I64), np.ascontiguousarray(cn, dtype=_I64)
    first, base_position, tuple_of_corner, split = _native().base_tuples(
        np.ascontiguousarray(cp, dtype=_I64), ct, cn, nv)
    sp, st, sn = cp[split], ct[split], cn[split]
    t1, n1 = len(tri.texcoords) + 1, len(tri.normals) + 1
    if nv * t1 * n1 < 2 ** 62:
        uniq, inverse = np.unique((sp * t1 + (st + 1)) * n1 + (sn + 1), return_inverse=True)
        xp, xt, xn = uniq // (t1 * n1), (uniq // n1) % t1 - 1, uniq % n1 - 1
    else:
        rows, inverse = np.unique(np.stack([sp, st, sn], axis=1), axis=0, return_inverse=True)
        xp, xt, xn = rows[:, 0], rows[:, 1], rows[:, 2]
    nb = len(base_position)
    tuple_of_corner[split] = nb + inverse.reshape(-1)
    fb = first[base_position]
    merge_from = nb + np.arange(len(xp), dtype=_I64)
    return _Input(tri, np.concatenate([base_position, xp]), np.concatenate([ct[fb], xt]),
                  np.concatenate([cn[fb], xn]), tuple_of_corner.reshape(-1, 3), merge_from,
                  np.searchsorted(base_position, xp), face_has_t, face_has_n)


def _properties(inp: _Input, layout: _Layout, first_tuple_id: int, props: np.ndarray) -> np.ndarray:
    """Fill props, float64 (U, n_prop) C-contiguous, with the manifold3d vertex properties of the
    tuples (see the module docstring) and return it."""
    native = _native()
    m = inp.mesh
    native.gather_rows(props, 0, np.ascontiguousarray(m.positions, dtype=np.float64), inp.tuple_position)
    for columns, index, table in ((layout.tex, inp.tuple_texcoord, m.texcoords),
                                  (layout.normal, inp.tuple_normal, m.normals)):
        if columns.stop == columns.start:
            continue
        if len(table) == 0:
            props[:, columns] = 0.0
            continue
        table = np.ascontiguousarray(table[:, :columns.stop - columns.start], dtype=np.float64)
        native.gather_rows(props, columns.start, table, index)
        if table.shape[1] < columns.stop - columns.start:  # 2-column texcoords in a 3-column layout
            props[:, columns.start + table.shape[1]:columns.stop] = 0.0
    if layout.has_colors:
        native.gather_rows(props, layout.color.start, np.ascontiguousarray(m.colors, dtype=np.float64),
                           inp.tuple_position)
    # float64 holds these integers exactly (< 2**53)
    props[:, layout.tuple_id] = np.arange(first_tuple_id, first_tuple_id + len(props), dtype=np.float64)
    return props


def _mesh64_arrays(inp: _Input, props: np.ndarray, original_id: int) -> dict:
    """The Mesh64 constructor's arguments, each contiguous and of exactly the dtype it takes (its
    binding then copies nothing of ours a second time; int64 indices pass as uint64 views)."""
    nt = len(inp.tri_verts)
    return dict(
        vert_properties=props,
        tri_verts=np.ascontiguousarray(inp.tri_verts).view(np.uint64),
        merge_from_vert=np.ascontiguousarray(inp.merge_from).view(np.uint64),
        merge_to_vert=np.ascontiguousarray(inp.merge_to).view(np.uint64),
        run_index=np.array([0, 3 * nt], dtype=np.uint64),
        run_original_id=np.array([original_id], dtype=np.uint32),
        # each triangle its own face id: every output triangle names the input triangle it is from
        face_id=np.arange(nt, dtype=np.uint64))


def _to_manifold(manifold3d, arrays: dict, source: str):
    man = manifold3d.Manifold(manifold3d.Mesh64(**arrays))
    status = man.status()
    if status != manifold3d.Error.NoError:
        raise InputError(f"manifold3d rejects the surface ({status.name})", source)
    return man


def coordinate_exponent(tris: list[Mesh], sources: list[str]) -> int:
    """k: the inputs go to manifold3d scaled by 2^-k (0: as they are); see "Scale" above.

    Raises InputError for an input too small for manifold3d's precision at these coordinates.
    """
    from ..core.geometry import scale_exponent

    boxes = [(m.positions.min(axis=0), m.positions.max(axis=0)) for m in tris if len(m.positions)]
    if not boxes:
        return 0
    top = max(float(max(np.abs(lo).max(), np.abs(hi).max())) for lo, hi in boxes)
    for m, source in zip(tris, sources, strict=True):
        if not len(m.positions):
            continue
        lo, hi = m.positions.min(axis=0), m.positions.max(axis=0)
        half = float((0.5 * hi - 0.5 * lo).max())  # half the extent, without overflowing
        if half == 0:
            raise InputError("has zero extent (all its positions are one point)", source)
        if top > 0 and half < 0.5 * MIN_RELATIVE_EXTENT * top:
            raise InputError(f"spans {2 * half:.3g} at coordinates of magnitude {top:.3g}: below "
                             f"{MIN_RELATIVE_EXTENT:g} of them, where manifold3d's precision (1e-12 "
                             "of the largest coordinate) leaves it too few digits; move the inputs "
                             "nearer the origin or scale them up", source)
    k = scale_exponent(np.array([top]))
    return k if abs(k) > SCALE_WINDOW else 0


def _scale_xyz(props: np.ndarray, k: int) -> np.ndarray:
    """props with its x y z columns multiplied by 2^-k in place (exact), returned."""
    if k:
        np.ldexp(props[:, :3], -k, out=props[:, :3])
    return props


def _uint_list(values: list) -> np.ndarray:
    """int64 (n,) of a list of non-negative Python ints (manifold3d returns some arrays as lists):
    array.array packs them about 3x faster than np.array."""
    import array

    return np.frombuffer(array.array("Q", values), dtype=np.uint64).view(_I64)


def csg(op: str, meshes, fix_orientation: bool = False, sources=None, timings: dict | None = None) -> Mesh:
    """Union, intersection or difference of closed meshes, keeping corner attributes and face names.

    op               "union" | "intersection" | "difference" (the first mesh minus all the others)
    meshes           sequence of Mesh (>= 1), each closed and oriented by positions
    fix_orientation  flip an inside-out input (negative signed volume) instead of rejecting it
    sources          names for messages, one per mesh (default "input 1", ...)
    timings          dict, if given, receives the seconds of each phase
    returns          closed triangle Mesh: positions shared per position (one per manifold vertex),
                     input texcoords/normals reused where a corner came through unchanged, new ones
                     for the corners created along the cut
    """
    import manifold3d

    if op not in OPS:
        raise ValueError(f"unknown csg operation {op!r} (one of {', '.join(OPS)})")
    meshes = list(meshes)
    if not meshes:
        raise ValueError("csg needs at least one mesh")
    if sources is None:
        sources = [f"input {i + 1}" for i in range(len(meshes))]
    clock = time.perf_counter
    t0 = clock()

    prepared = [_triangles_for_manifold(m, s) for m, s in zip(meshes, sources, strict=True)]
    tris, checked = [t for t, _ in prepared], [c for _, c in prepared]
    # (max() >= 0: some corner has one; no boolean temporary)
    tex_dims = [m.texcoords.shape[1] for m in tris if m.n_faces and m.corner_texcoord.max() >= 0]
    with_colors = [m.colors is not None for m in tris]
    if any(with_colors) and not all(with_colors):
        warn("vertex colours dropped: only some inputs have them")
    if any(m.position_w is not None and (m.position_w != 1).any() for m in tris):
        warn("'v' w components dropped")
    layout = _Layout(max(tex_dims, default=0), any(m.n_faces and m.corner_normal.max() >= 0 for m in tris),
                     all(with_colors))
    inputs = [_tuples(m, layout) for m in tris]
    offsets = np.zeros(len(inputs) + 1, dtype=_I64)
    np.cumsum([len(i.tuple_position) for i in inputs], out=offsets[1:])
    # one table of every input's property rows: each input's rows are a contiguous slice of it
    # (what Mesh64 takes), and the result's rows are checked against it without a concatenation
    stacked = np.empty((int(offsets[-1]), layout.n_prop), dtype=np.float64)
    all_props = [_properties(inp, layout, int(offsets[k]), stacked[offsets[k]:offsets[k + 1]])
                 for k, inp in enumerate(inputs)]
    exponent = coordinate_exponent(tris, sources)
    _scale_xyz(stacked, exponent)
    first_id = manifold3d.Manifold.reserve_ids(len(inputs))
    arrays = [_mesh64_arrays(inputs[k], all_props[k], first_id + k) for k in range(len(inputs))]
    t1 = clock()

    manifolds = []
    for k in range(len(inputs)):
        man = manifold3d.Manifold(manifold3d.Mesh64(**arrays[k]))
        if not checked[k] and not _manifold_kept(man, inputs[k]):
            # manifold3d refused the triangles or changed them: the exact test says what is wrong
            # (or that nothing is, e.g. a position where two sheets touch, which manifold3d splits)
            tri = tris[k]
            if not closed_oriented(tri.corner_position.reshape(-1, 3), len(tri.positions)):
                check_closed(tri, sources[k])  # raises, saying what is wrong
                raise InputError("not a closed, oriented surface", sources[k])
        status = man.status()
        if status != manifold3d.Error.NoError:
            raise InputError(f"manifold3d rejects the surface ({status.name})", sources[k])
        manifolds.append(man)
    for k in range(len(inputs)):
        # manifold3d's signed volume is the orientation test: no pass of our own over the triangles
        volume = manifolds[k].volume()
        if volume < 0:
            from ..core.geometry import volume_text

            shown = volume_text(volume, 3 * exponent)  # manifold3d's volume is in scaled units
            if not fix_orientation:
                raise InputError(f"inside out (signed volume {shown}); use --fix-orientation to "
                                 "flip it", sources[k])
            warn(f"{sources[k]}: inside out (signed volume {shown}), flipped")
            tris[k] = flip_faces(tris[k])
            inputs[k] = _tuples(tris[k], layout)  # the same tuples, maybe in another order
            # the same set of tuples (flipping reorders corners), so the same rows of stacked
            all_props[k] = _scale_xyz(_properties(inputs[k], layout, int(offsets[k]), all_props[k]),
                                      exponent)
            manifolds[k] = _to_manifold(manifold3d, _mesh64_arrays(inputs[k], all_props[k], first_id + k),
                                        sources[k])
    del arrays
    t2 = clock()

    optype = {"union": manifold3d.OpType.Add, "intersection": manifold3d.OpType.Intersect,
              "difference": manifold3d.OpType.Subtract}[op]
    result = manifold3d.Manifold.batch_boolean(manifolds, optype) if len(manifolds) > 1 else manifolds[0]
    result.num_tri()  # booleans are lazy: force the evaluation here so it is timed as the boolean
    status = result.status()
    if status != manifold3d.Error.NoError:
        raise InputError(f"manifold3d failed ({status.name})")
    t3 = clock()

    # manifold3d's export: its arrays (vert_properties, tri_verts) and lists (the binding builds a
    # Python list of ints on each attribute read)
    out = result.to_mesh64()
    out_props, out_tri, out_face = out.vert_properties, out.tri_verts, out.face_id
    out_merge_from, out_merge_to = out.merge_from_vert, out.merge_to_vert
    out_run_index, out_run_id = out.run_index, out.run_original_id
    run_backside = np.array([out.backside(r) for r in range(len(out_run_id))], dtype=bool)
    t4 = clock()

    # meshtool's conversion out: views where manifold3d's arrays already are what we need
    vert_props = np.asarray(out_props, dtype=np.float64).reshape(-1, layout.n_prop)
    tri_verts = np.ascontiguousarray(out_tri, dtype=np.uint64).view(_I64).reshape(-1, 3)
    merge_from, merge_to = _uint_list(out_merge_from), _uint_list(out_merge_to)
    run_index, run_original_id = _uint_list(out_run_index), _uint_list(out_run_id)
    face_id = _uint_list(out_face)
    mesh = _assemble(tris, inputs, stacked, offsets, layout, vert_props, tri_verts, merge_from,
                     merge_to, run_index, run_original_id - first_id, face_id, run_backside, exponent)
    mesh = _fill_missing_normals(mesh)
    if mesh.n_faces == 0:
        warn(f"the {op} is empty")
    if not len(mesh.positions):  # as an empty file reads back (OBJ cannot say zero rows had colours)
        mesh = mesh.replace(colors=None, position_w=None, texcoords=np.zeros((0, 2)))
    t5 = clock()
    if timings is not None:
        timings.update(prepare=t1 - t0, manifold_in=t2 - t1, boolean=t3 - t2, manifold_out=t4 - t3,
                       assemble=t5 - t4)
    return mesh


def _fill_missing_normals(mesh: Mesh) -> Mesh:
    """When some faces of the result have normals and others none (they come from an input without
    `vn`), the others get split normals of their own (meshtool.ops.normals.corner_normals over
    just those faces, sharp beyond FILL_CREASE_DEGREES and between smoothing groups), so every face
    of the result has normals and the crease along the cut stays sharp."""
    missing = mesh.corner_normal[0::3] < 0
    if not missing.any() or missing.all():
        return mesh
    from ..core.rows import unique_rows
    from .normals import corner_normals

    normals = corner_normals(mesh.select_faces(missing), weight="angle", crease=FILL_CREASE_DEGREES)
    inverse, first = unique_rows(normals)  # the corners of one fan share one normal
    corner_normal = mesh.corner_normal.copy()
    corner_normal[np.repeat(missing, 3)] = len(mesh.normals) + inverse
    return mesh.replace(normals=np.vstack([mesh.normals, normals[first]]), corner_normal=corner_normal)


def _assemble(tris, inputs, stacked, offsets, layout, vert_props, tri_verts, merge_from, merge_to,
              run_index, run_input, face_id, run_backside, exponent=0) -> Mesh:
    """The output Mesh from manifold3d's result arrays (see csg for the meaning).

    tris        list of the triangulated input Meshes; inputs their tuples
    stacked     float64 (U, n_prop) the inputs' property rows end to end (offsets (N + 1,) apart)
    vert_props  float64 (P, n_prop) result property vertices; tri_verts int64 (F, 3) into them
    run_index   int64 (R + 1,) run starts in tri_verts entries; run_input (R,) input of each run;
    face_id     int64 (F,) input triangle of each result triangle; run_backside bool (R,)
    exponent    the positions in vert_props and stacked are scaled by 2^-exponent (see "Scale")

    Whatever depends only on a property vertex is computed once per property vertex (P, about a
    sixth of the corners) and handed to the corners by one gather each.
    """
    native = _native()
    n_tri, n_pv = len(tri_verts), len(vert_props)
    tri_run = np.repeat(np.arange(len(run_input), dtype=_I64), np.diff(run_index) // 3)
    tri_input = run_input[tri_run]
    # faces in input order, then by input face (stable: the pieces of one face in manifold3d's
    # order): neighbouring faces keep their usemtl/g runs together
    n_face_max = max(m.n_faces for m in tris)
    order, place = native.stable_order(tri_input * n_face_max + face_id, len(tris) * n_face_max)
    n_corner = 3 * n_tri

    # positions: one per manifold vertex (property vertices merged by manifold's merge vectors),
    # numbered in the order of their first property vertex
    canonical = np.arange(n_pv, dtype=_I64)
    canonical[merge_from] = merge_to
    corner_position, used_pv = native.corner_labels(tri_verts, place, None, None, canonical, max(n_pv, 1))
    positions = vert_props[used_pv, :3]
    if exponent:
        positions = np.ldexp(positions, exponent)  # exact: undoes _scale_xyz
        if not np.isfinite(positions).all():
            raise InputError("the result's coordinates overflow float64")

    # the input tuple each property vertex is, if it came through unchanged (else -1)
    pv_tuple = native.pass_through(vert_props, stacked, layout.tuple_id)
    is_orig = pv_tuple >= 0
    g = np.where(is_orig, pv_tuple, 0)
    tuple_input = np.searchsorted(offsets, g, side="right") - 1

    # per manifold3d triangle: the input face it came from, as an index into the inputs' faces end
    # to end (source_face: the same per output face)
    face_off = np.zeros(len(tris) + 1, dtype=_I64)
    np.cumsum([m.n_faces for m in tris], out=face_off[1:])
    tri_source = face_off[tri_input] + face_id
    source_face = tri_source[order]
    tri_has_t = np.concatenate([i.face_has_texcoord for i in inputs])[tri_source]
    tri_has_n = np.concatenate([i.face_has_normal for i in inputs])[tri_source]

    if not layout.tex_dim:
        corner_texcoord = np.full(n_corner, -1, dtype=_I64)
        texcoords = np.zeros((0, 2))
    else:
        attr = np.concatenate([i.tuple_texcoord for i in inputs])[g]
        texcoords, corner_texcoord = _corner_table(
            tri_verts, place, tri_has_t, None, is_orig, tuple_input, attr,
            [m.texcoords for m in tris], vert_props[:, layout.tex], layout.tex_dim, False)
    if not layout.has_normals:
        corner_normal = np.full(n_corner, -1, dtype=_I64)
        normals = np.zeros((0, 3))
    else:
        attr = np.concatenate([i.tuple_normal for i in inputs])[g]
        normals, corner_normal = _corner_table(
            tri_verts, place, tri_has_n, run_backside[tri_run], is_orig, tuple_input, attr,
            [m.normals for m in tris], vert_props[:, layout.normal], 3, True)

    result = Mesh(positions=positions, texcoords=texcoords, normals=normals,
                  face_start=np.arange(0, 3 * n_tri + 1, 3, dtype=_I64),
                  corner_position=corner_position, corner_texcoord=corner_texcoord,
                  corner_normal=corner_normal)
    # per-face names and smoothing group: those of the input face
    for attr_name in ("object", "group", "material"):
        names, remaps = _merge_names(tris, f"{attr_name}_names")
        if names:
            per_input = [remap[getattr(m, f"face_{attr_name}")] if len(remap) > 1 else
                         np.full(m.n_faces, -1, dtype=_I32) for m, remap in zip(tris, remaps, strict=True)]
            values = np.concatenate(per_input)[source_face]
        else:  # no input has such names: every face has none
            values = np.full(n_tri, -1, dtype=_I32)
        setattr(result, f"face_{attr_name}", values)
        setattr(result, f"{attr_name}_names", names)
    if any(m.face_smoothing.any() for m in tris):
        result.face_smoothing = np.concatenate([m.face_smoothing for m in tris])[source_face]
    else:
        result.face_smoothing = np.zeros(n_tri, dtype=_I32)
    result.mtllibs = list(dict.fromkeys(name for m in tris for name in m.mtllibs))
    if layout.has_colors:
        result.colors = vert_props[used_pv, layout.color]
    return result


def _corner_table(tri_pv, place, tri_has, tri_flip, pv_is_orig, pv_input, pv_attr, input_tables,
                  pv_values, width, normalize):
    """(table (A, width), corner index (C,)) of one corner attribute (texcoords or normals).

    tri_pv      int64 (F, 3) property vertex of each corner of manifold3d's triangles; place (F,)
                triangle f is output face place[f]; tri_has bool (F,) triangles that get one
    tri_flip    bool (F,) or None: triangles of a subtracted mesh, normals negated and keyed apart
    pv_is_orig  bool (P,) property vertex is an input tuple passed through; pv_input, pv_attr (P,)
                its input and that input's attribute index (-1 none)
    pv_values   float64 (P, k) the attribute as manifold3d carried (interpolated on the cut)
    normalize   renormalise the interpolated values (normals)

    A corner whose property vertex came through unchanged reuses its input's entry (key: index in
    the concatenated input tables, so the output keeps the input's order); every other property
    vertex gets an entry of its own (key: n_input_entries + property vertex). A flipped face's
    corners take the key + n_keys. Keys are ranked per (side, property vertex) pair, once
    (meshtool.ops._csg.corner_labels).
    """
    n_pv = len(pv_values)
    off = np.zeros(len(input_tables) + 1, dtype=_I64)
    np.cumsum([len(t) for t in input_tables], out=off[1:])
    n_in = int(off[-1])
    orig = pv_is_orig & (pv_attr >= 0)
    pv_key = np.where(orig, off[pv_input] + pv_attr, n_in + np.arange(n_pv, dtype=_I64))
    every = bool(tri_has.all())
    n_keys = n_in + n_pv
    flip = tri_flip is not None and bool(tri_flip.any())
    labels, used = _native().corner_labels(
        tri_pv, place, np.ascontiguousarray(tri_flip).view(np.uint8) if flip else None,
        None if every else np.ascontiguousarray(tri_has).view(np.uint8), pv_key, max(n_keys, 1))
    # used is sorted: [input entries, new entries] (then the same again, flipped): slices, no masks
    segments = [(0, np.searchsorted(used, n_keys), 0)]
    if flip:
        segments = [(0, segments[0][1], 0), (segments[0][1], len(used), n_keys)]
    input_tables = [np.ascontiguousarray(t, dtype=np.float64) for t in input_tables]
    table = np.empty((len(used), width), dtype=np.float64)
    for lo, hi, shift in segments:
        mid = lo + int(np.searchsorted(used[lo:hi], shift + n_in))
        # the input entries, gathered from each input's table (rows ascending, so input by input)
        rows = used[lo:mid] - shift
        cut = lo + np.searchsorted(rows, off)
        for k, t in enumerate(input_tables):
            part = table[cut[k]:cut[k + 1]]
            if len(part):
                _native().gather_rows(part, 0, t, rows[cut[k] - lo:cut[k + 1] - lo] - off[k])
                part[:, t.shape[1]:] = 0.0  # 2-column texcoords in a 3-column table
        values = pv_values[used[mid:hi] - shift - n_in]
        if normalize:
            # interpolated normals are shorter than unit length: renormalise
            length = np.sqrt(np.einsum("ij,ij->i", values, values))[:, None]
            values = np.divide(values, length, out=np.zeros_like(values), where=length > 0)
        table[mid:hi, :values.shape[1]] = values
        table[mid:hi, values.shape[1]:] = 0.0
        if shift:
            np.negative(table[lo:hi], out=table[lo:hi])
    return table, labels
