"""Affine and projective transforms of a mesh, and the step matrices the CLI composes.

    transform(mesh, matrix) -> Mesh
        mesh      Mesh
        matrix    float64 (4, 4) row-major homogeneous matrix acting on column vectors:
                  [x' y' z' w']^T = M [x y z 1]^T, then p' = (x', y', z') / w'
        returns   Mesh whose positions are transformed as points, normals by the inverse transpose
                  of the linear part M[:3, :3] (then renormalized; zero normals stay zero) and
                  texcoords untouched; tangents (Mesh.tangents) by M[:3, :3] itself, then
                  renormalized, their w negated by a mirror (core.rows.transform_tangents).
                  position_w (the OBJ rational weight) and colors are kept.
                  Free-form curves and surfaces (mesh.freeform) move with their control points,
                  which are positions: under an affine M, tessellating after equals tessellating
                  before and transforming (NURBS are affinely invariant), to rounding.
                  When det(M) < 0 (a mirror) the corner order of every face and every line is
                  reversed, with its texcoords and normals, so outward faces stay outward and the
                  signed volume keeps its sign. A face keeps its first corner (c0 c1 c2 c3 becomes
                  c0 c3 c2 c1: the same fan diagonals, so a non-planar polygon stays the same
                  surface); a line is reversed whole (l 1 2 3 becomes l 3 2 1). Free-form
                  surfaces turn too: their u and v directions are exchanged, with what the
                  trimming curves need (transposed_surfaces), so tessellating after the mirror
                  gives the mirrored triangles, winding and normals of tessellating before it.

    Raises InputError (exit 3 in the CLI) for a matrix that is not 4x4, has a NaN or inf entry, is
    singular (smallest singular value <= 1e-15 x the largest, of M[:3, :3] for an affine M, of M
    for a projective one), underflows (a singular value below 2.2e-308, the smallest normal
    float64: `--scale 1e-320` keeps 10 of 53 bits and maps neighbouring positions onto one), or is
    projective and sends some position to w <= 0; also when the result would overflow to inf, or
    underflow (every coordinate of a mesh that had a nonzero one becomes subnormal or zero). A
    composition of steps that overflows (`--scale 1e200 --scale 1e200`) says which step did.

    Under a projective M the normals use the linear part only, which is exact for affine maps
    and an approximation under perspective (recompute them with `meshtool normals`).

    Step matrices (each float64 (4, 4)): translation, scaling, rotation, mirror, shear; and
    compose(mesh, steps) -> (4, 4), the product of the steps in order (the first applies first),
    where the bbox steps 'center' and 'fit' look at the positions as transformed so far;
    transform_report(mesh, matrix, steps) -> the summary dict of `meshtool transform`.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.rows import transform_tangents, unit_rows
from ..errors import InputError, UsageError
from ..mesh import Mesh

AXES = {"x": 0, "y": 1, "z": 2}
_SINGULAR_RTOL = 1e-15
_TINY = float(np.finfo(np.float64).tiny)  # smallest normal float64, 2.2e-308


# ------------------------------------------------------------------------------ step matrices
def translation(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scaling(sx: float, sy: float | None = None, sz: float | None = None) -> np.ndarray:
    """Scale by sx (uniform) or by (sx, sy, sz) along the axes, about the origin."""
    if sy is None and sz is None:
        sy = sz = sx
    return np.diag([float(sx), float(sy), float(sz), 1.0])


def _cos_sin(degrees: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact at multiples of 90 (cos 90 is 0, not 6e-17)."""
    quarter = degrees / 90.0
    if quarter == round(quarter):
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(round(quarter)) % 4]
    rad = math.radians(degrees)
    return math.cos(rad), math.sin(rad)


def rotation(axis, degrees: float) -> np.ndarray:
    """Rotation by `degrees` about an axis through the origin, counter-clockwise when the axis
    points at the viewer (right-hand rule). axis: 'x', 'y', 'z' or a 3-vector (normalized here)."""
    if isinstance(axis, str):
        a = np.zeros(3)
        a[AXES[axis]] = 1.0
    else:
        a = np.asarray(axis, dtype=np.float64).reshape(3)
        length = float(np.sqrt(a @ a))
        if not (length > 0 and np.isfinite(length)):
            raise InputError(f"rotation axis ({', '.join(map(str, a))}) has no direction")
        a = a / length
    c, s = _cos_sin(float(degrees))
    x, y, z = a
    # Rodrigues: R = c I + s [a]x + (1 - c) a a^T
    r = c * np.eye(3) + s * np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]]) + (1 - c) * np.outer(a, a)
    m = np.eye(4)
    m[:3, :3] = r
    return m


def mirror(axis: str) -> np.ndarray:
    """Reflection through the plane `axis` = 0 (negates that coordinate)."""
    m = np.eye(4)
    m[AXES[axis], AXES[axis]] = -1.0
    return m


def shear(axes: str, k: float) -> np.ndarray:
    """axes 'ab' (two different letters of x, y, z): coordinate a += k * coordinate b."""
    if len(axes) != 2 or axes[0] not in AXES or axes[1] not in AXES or axes[0] == axes[1]:
        raise InputError(f"shear axes must be two different letters of x, y, z, not '{axes}'")
    m = np.eye(4)
    m[AXES[axes[0]], AXES[axes[1]]] = float(k)
    return m


def bbox(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(points) == 0:
        raise InputError("the mesh has no positions: it has no bounding box")
    return points.min(axis=0), points.max(axis=0)


def center_matrix(points: np.ndarray) -> np.ndarray:
    """Translation moving the bbox centre of points (V, 3) to the origin."""
    lo, hi = bbox(points)
    return translation(*(-0.5 * (lo + hi)))


def fit_matrix(points: np.ndarray, size: float) -> np.ndarray:
    """Uniform scale about the bbox centre of points (V, 3) making the largest extent `size`."""
    lo, hi = bbox(points)
    extent = float((hi - lo).max())
    if not extent > 0:
        raise InputError("cannot fit: the mesh has zero extent (all positions are one point)")
    if not (size > 0 and np.isfinite(size)):
        raise InputError(f"fit size must be a positive number, not {size}")
    centre = 0.5 * (lo + hi)
    return translation(*centre) @ scaling(size / extent) @ translation(*(-centre))


def compose(mesh: Mesh, steps) -> np.ndarray:
    """The matrix of `steps` applied in order: steps is a sequence of (name, args) with
    name in translate (x, y, z), scale (s,) or (sx, sy, sz), rotate (axis, degrees) with axis
    'x'|'y'|'z' or (ax, ay, az), mirror (axis,), shear (axes, k), matrix (4x4 array),
    center (), fit (size,)."""
    total = np.eye(4)
    done: list[str] = []
    for name, args in steps:
        if name == "translate":
            step = translation(*args)
        elif name == "scale":
            step = scaling(*args)
        elif name == "rotate":
            step = rotation(*args)
        elif name == "mirror":
            step = mirror(*args)
        elif name == "shear":
            step = shear(*args)
        elif name == "matrix":
            step = check_matrix(args[0] if len(args) == 1 else args)
        elif name in ("center", "fit"):
            current = transform_points(total, mesh.positions)
            step = center_matrix(current) if name == "center" else fit_matrix(current, *args)
        else:
            raise UsageError(f"unknown transform step {name!r}")
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            product = step @ total
        if not np.isfinite(product).all():
            raise InputError(f"the transform overflows at step {len(done) + 1} ({name}): the "
                             "composed matrix has an infinite entry")
        if (np.abs(product[:3, :3]).max() < _TINY and np.abs(step[:3, :3]).max() > 0
                and np.abs(total[:3, :3]).max() > 0):
            raise InputError(f"the transform underflows at step {len(done) + 1} ({name}): the "
                             "composed scale is below the smallest normal float64 (2.2e-308)")
        total = product
        done.append(name)
    return total


# ------------------------------------------------------------------------------ application
def check_matrix(matrix) -> np.ndarray:
    """The matrix as float64 (4, 4), or InputError when it is unusable (see module docstring)."""
    try:
        m = np.array(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("a transform matrix must be 16 numbers") from None
    if m.size != 16:
        raise InputError(f"a transform matrix must have 16 numbers (4x4), has {m.size}")
    m = m.reshape(4, 4)
    if not np.isfinite(m).all():
        raise InputError("the transform matrix has a NaN or infinite entry")
    core = m[:3, :3] if is_affine(m) else m
    sv = np.linalg.svd(core, compute_uv=False)
    if not sv[-1] > sv[0] * _SINGULAR_RTOL:
        raise InputError(f"the transform matrix is singular (singular values {_fmt(sv)})"
                         " and cannot be undone: it would flatten the mesh")
    if not sv[-1] >= _TINY:
        # relative to its own scale the matrix may be fine (diag(1e-320) is a uniform scale), but
        # a subnormal factor has lost most of its digits: positions it maps collide
        raise InputError(f"the transform matrix underflows (singular values {_fmt(sv)}, below the "
                         "smallest normal float64 2.2e-308): it is numerically singular")
    if not np.isfinite(sv[0]):
        raise InputError("the transform matrix overflows (its largest singular value is infinite)")
    return m


def is_affine(m: np.ndarray) -> bool:
    return bool(m[3, 0] == 0 and m[3, 1] == 0 and m[3, 2] == 0 and m[3, 3] == 1)


def _fmt(values) -> str:
    return ", ".join(f"{v:.3g}" for v in values)


def transform_points(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """float64 (V, 3) points (V, 3) mapped by the 4x4 matrix (divided by w when projective)."""
    m = check_matrix(matrix)
    a, t = m[:3, :3], m[:3, 3]
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below, by position
        out = points @ a.T + t
    if not is_affine(m):
        w = points @ m[3, :3] + m[3, 3]
        bad = np.flatnonzero(~(w > 0))
        if len(bad):
            i = int(bad[0])
            raise InputError(f"the projective matrix sends position {i + 1} "
                             f"({_fmt(points[i])}) to w = {w[i]:.6g} <= 0 ({len(bad)} position(s) "
                             "in all): they would land behind the eye")
        with np.errstate(over="ignore", invalid="ignore"):
            out /= w[:, None]
    if not np.isfinite(out).all():
        i = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
        raise InputError(f"the transform overflows: position {i + 1} ({_fmt(points[i])}) "
                         "would become infinite")
    if len(points):
        before, after = float(np.abs(points).max()), float(np.abs(out).max())
        if before > 0 and after < _TINY:
            raise InputError(f"the transform underflows: the largest coordinate {before:.6g} becomes "
                             f"{after:.3g}, below the smallest normal float64 (2.2e-308): the "
                             "positions would lose their digits")
    return out


def determinant_text(matrix: np.ndarray) -> str:
    """det(matrix) in decimal, also beyond float64's range (from slogdet: 1e+900, not inf)."""
    sign, logdet = np.linalg.slogdet(np.asarray(matrix, dtype=np.float64))
    if sign == 0:
        return "0"
    log10 = logdet / math.log(10.0)
    if abs(log10) < 300:
        return f"{sign * 10.0 ** log10:.6g}"
    exp10 = math.floor(log10)
    mantissa = 10.0 ** (log10 - exp10)
    if round(mantissa, 5) >= 10:  # 9.9999996 prints as 10
        mantissa, exp10 = mantissa / 10, exp10 + 1
    return f"{'-' if sign < 0 else ''}{mantissa:.6g}e{exp10:+d}"


def transform_report(mesh: Mesh, matrix: np.ndarray, steps: int) -> dict:
    """The summary of transforming `mesh` by `matrix` (composed of `steps` steps): {"steps",
    "determinant" (float64: inf or 0 beyond its range; determinant_text says it), "mirrored"
    (det < 0: the corner order of every face and line was reversed), "faces"}."""
    return {"steps": steps, "determinant": float(np.linalg.det(matrix)),
            "mirrored": bool(np.linalg.slogdet(matrix)[0] < 0), "faces": mesh.n_faces}


def transform_normals(matrix: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """float64 (N, 3) unit normals by the inverse transpose of matrix[:3, :3] (zero stays zero)."""
    a = np.asarray(matrix, dtype=np.float64)[:3, :3]
    if len(normals) == 0:
        return np.zeros((0, 3))
    sv = np.linalg.svd(a, compute_uv=False)
    if not sv[-1] > sv[0] * _SINGULAR_RTOL:
        raise InputError("the linear part of the projective matrix is singular: "
                         "normals cannot be transformed (drop them, or recompute with meshtool normals)")
    # row vectors: (A^-T n)^T = n^T A^-1
    return unit_rows(normals @ np.linalg.inv(a))[0]


def reversed_order(start: np.ndarray, keep_first: bool = False) -> np.ndarray:
    """int64 (C,) corner permutation reversing every element of a CSR layout (start (E + 1,)).

    keep_first: each element keeps its first corner first (c0 c3 c2 c1 for c0 c1 c2 c3), so a
    polygon's fan from corner 0 uses the same diagonals and a non-planar polygon describes the
    same triangulated surface, only facing the other way.
    """
    degree = np.diff(start)
    first = np.repeat(start[:-1], degree)
    corner = np.arange(int(start[-1]), dtype=np.int64)
    if keep_first:
        return np.where(corner == first, first, 2 * first + np.repeat(degree, degree) - corner)
    return np.repeat(start[:-1] + start[1:] - 1, degree) - corner


def transform(mesh: Mesh, matrix) -> Mesh:
    """The mesh mapped by a 4x4 matrix (see the module docstring)."""
    m = check_matrix(matrix)
    changes = {"positions": transform_points(m, mesh.positions)}
    if len(mesh.normals):
        changes["normals"] = transform_normals(m, mesh.normals)
    if mesh.tangents is not None:
        changes["tangents"] = transform_tangents(m[:3, :3], mesh.tangents)
    if np.linalg.slogdet(m)[0] < 0:  # the sign without overflowing (det of 1e300 scales)
        # a mirror turns every face inside out: reverse corner order to keep outward faces outward
        face_perm = reversed_order(mesh.face_start, keep_first=True)
        changes.update(corner_position=mesh.corner_position[face_perm],
                       corner_texcoord=mesh.corner_texcoord[face_perm],
                       corner_normal=mesh.corner_normal[face_perm], **mesh.optional_corners(face_perm))
        line_perm = reversed_order(mesh.line_start)
        changes.update(line_position=mesh.line_position[line_perm],
                       line_texcoord=mesh.line_texcoord[line_perm])
        if mesh.freeform is not None:
            changes["freeform"], texcoords = transposed_surfaces(mesh.freeform, mesh.texcoords)
            if len(texcoords) != len(mesh.texcoords):
                changes["texcoords"] = texcoords
    return mesh.replace(**changes)


# ------------------------------------------------------------------------------ free-form mirror
_SURFACES = ("surf", "bzp", "bsp", "cdp")


def _swap(pair):
    return None if pair is None or len(pair) < 2 else (pair[1], pair[0], *pair[2:])


def _transposed_element(e, swapped_parameter):
    """A surface with u and v exchanged (the same surface, facing the other way: Sv x Su)."""
    import dataclasses

    from ..freeform import Loop
    if e.kind != "surf":   # bzp bsp cdp: 16 control points, top row first
        def grid(x):
            return x.reshape(4, 4)[::-1].T[::-1].ravel().copy()
        a = e.attributes
        return dataclasses.replace(e, control=grid(e.control),
                                   attributes=dataclasses.replace(a, res=_swap(a.res) or a.res))
    from ..obj.freeform_checks import controls_for, step_of
    a = e.attributes
    degree = a.degree if len(a.degree) > 1 else a.degree * 2
    ku = controls_for(a.cstype, 3 if a.cstype == "cardinal" else degree[0], step_of(a, 0),
                      len(e.parm_u))

    def grid(x):
        return None if x is None else x.reshape(-1, ku).T.ravel().copy()

    stech = a.stech if a.stech is None or a.stech[0] != "cparma" else (a.stech[0], *_swap(a.stech[1:]))
    changes = {"degree": _swap(degree), "stech": stech}
    if a.cstype == "bmatrix":   # (else step and bmat say nothing, and stay as the file's state)
        changes.update(step=_swap(a.step) or a.step, bmat_u=a.bmat_v, bmat_v=a.bmat_u)
    attributes = dataclasses.replace(a, **changes)
    # a trim / hole loop runs the other way round in the mirrored (u, v) plane: reverse it so it
    # keeps its sense; the curv2 themselves are mirrored by swapping their u and v (vp rows)
    loops = tuple(lp if lp.kind == "scrv" else
                  Loop(lp.kind, tuple((u1, u0, c) for u0, u1, c in reversed(lp.curves)))
                  for lp in e.loops)
    return dataclasses.replace(
        e, attributes=attributes, control=grid(e.control), control_texcoord=grid(e.control_texcoord),
        control_normal=grid(e.control_normal), range=(*e.range[2:], *e.range[:2]),
        parm_u=e.parm_v, parm_v=e.parm_u, loops=loops, special=swapped_parameter(e.special))


def _identity(cstype: str, degree: int, parm: np.ndarray) -> np.ndarray | None:
    """Control values whose curve is its own parameter (a B-spline's Greville abscissae, a Bezier
    span's equally spaced values); None for the bases without that linear precision."""
    if cstype == "bspline":
        if degree == 0:
            return None
        return np.array([parm[i + 1:i + 1 + degree].mean() for i in range(len(parm) - degree - 1)])
    if cstype == "bezier" and degree > 0:
        r = np.arange(degree) / degree
        return np.concatenate([a + (b - a) * r for a, b in zip(parm[:-1], parm[1:], strict=True)]
                              + [parm[-1:]])
    return None


def _parameter_texture(e, texcoords):
    """A transposed surface without vt given vt control points that reproduce its old parameters
    (u, v), i.e. its new (v, u), as the texture coordinates tessellate gives it (so a mirror does
    not transpose them); (element, texcoords) unchanged where the basis cannot."""
    import dataclasses

    a = e.attributes
    if e.kind != "surf" or e.has_vt or len(a.degree) < 2:
        return e, texcoords, False
    if e.control_texcoord is not None and (e.control_texcoord >= 0).any():
        return e, texcoords, True   # some vt, not all: kept as the file has them
    su = _identity(a.cstype, a.degree[0], e.parm_u)
    sv = _identity(a.cstype, a.degree[1], e.parm_v)
    if su is None or sv is None or len(su) * len(sv) != len(e.control):
        return e, texcoords, True
    values = np.zeros((len(e.control), max(2, texcoords.shape[1])))
    values[:, 0] = np.repeat(sv, len(su))   # the new v is the old u ...
    values[:, 1] = np.tile(su, len(sv))     # ... and the new u the old v
    rows = np.arange(len(texcoords), len(texcoords) + len(values), dtype=np.int64)
    return (dataclasses.replace(e, control_texcoord=rows),
            np.concatenate([texcoords, values[:, :texcoords.shape[1]] if texcoords.shape[1]
                            else values]), False)


def transposed_surfaces(ff, texcoords):
    """(mesh.freeform as a mirror needs it, the texcoords with what it adds): every surface with
    its u and v directions exchanged (control grid transposed with its vt / vn, degree, step, bmat,
    parm, range and stech cparma swapped), so its front (Su x Sv) turns with the mirrored faces;
    the trimming curves (curv2, and a surface's 'sp' points) have their (u, v) swapped and the
    trim / hole loops reversed. Works for every cstype (a reversal of u would not: Taylor and
    bmatrix bases are not symmetric). A B-spline or Bezier surface without vt gets vt control
    points equal to its old (u, v), so its texture coordinates stay as they were; a Cardinal,
    Taylor or bmatrix one (no such control points) warns that they are transposed. Curves keep
    their direction. A 'vp' both a curve and a surface use is copied."""
    import dataclasses

    import numpy as np

    from ..freeform import Freeform
    swap_rows = set()
    keep_rows = set()
    for e in ff.elements:
        # 2D: a curv2's control points, a surface's special points; 1D: a curve's special points
        if e.kind in _SURFACES:
            swap_rows.update(e.special.tolist())
        else:
            keep_rows.update(e.special.tolist())
        if e.kind == "curv2":
            swap_rows.update(e.control.tolist())
    parameters, width = ff.parameters.copy(), ff.parameter_width.copy()
    moved = {}
    shared = sorted(swap_rows & keep_rows)
    if shared:
        moved = {r: len(parameters) + k for k, r in enumerate(shared)}
        parameters = np.concatenate([parameters, parameters[shared]])
        width = np.concatenate([width, width[shared]])
    rows = np.array(sorted((swap_rows - keep_rows) | set(moved.values())), np.int64)
    if len(rows):
        parameters[rows, :2] = parameters[rows, 1::-1]
        width[rows] = np.maximum(width[rows], 2)

    def swapped_parameter(index):
        return np.array([moved.get(i, i) for i in index.tolist()], np.int64)

    elements, transposed = [], 0
    for e in ff.elements:
        if e.kind == "curv2":
            elements.append(dataclasses.replace(e, control=swapped_parameter(e.control)))
        elif e.kind in _SURFACES:
            e, texcoords, lost = _parameter_texture(_transposed_element(e, swapped_parameter),
                                                    texcoords)
            transposed += lost or (e.kind != "surf" and not e.has_vt)
            elements.append(e)
        else:
            elements.append(dataclasses.replace(e))
    if transposed:
        import warnings

        from ..errors import MeshtoolWarning
        warnings.warn(f"{transposed} mirrored surfaces without vt for every control point "
                      "(cardinal, taylor, bmatrix, an old bzp/bsp/cdp patch, or vt on some "
                      "control points only) have their parameter-space texture coordinates "
                      "transposed: their u and v are exchanged to keep them facing out",
                      MeshtoolWarning, stacklevel=2)
    return Freeform(parameters, width.astype(np.int8), elements, list(ff.connections)), texcoords
