"""Implicit modelling: the zero set (iso set) of a formula in x, y, z as a triangle mesh.

    implicit(expr, bounds, resolution, iso=0.0, normals=False, max_cells=512**3) -> Mesh
    sample_grid(expr, bounds, resolution, max_points=300**3) -> (volume, spacing, origin)
                the whole field on the same grid (for --crosscheck, which hands it to refs/)

    expr        str in the language of meshtool.ops.expr (negative inside, positive outside)
    bounds      (6,) x0, y0, z0, x1, y1, z1: the box sampled (x0 < x1, y0 < y1, z0 < z1)
    resolution  int N or (nx, ny, nz): grid points per axis (N - 1 cells), the first and last
                on the bounds
    iso         float: the surface is expr = iso; inside means expr < iso
    normals     bool: per-vertex unit normals from the formula's gradient (central differences
                of the formula itself at each vertex), pointing outward (toward larger values)
    max_cells   int: refuse (UsageError), before allocating anything, a grid of more cells than
                this, or one whose slab (below) needs more than slab_budget(max_cells) bytes
    returns     Mesh from marching_cubes (see meshtool.ops.marching), outward triangles; with no
                triangles a warning gives the formula's range on the grid

The field is never held whole: it is evaluated slab by slab (a few planes of constant x, about a
million points, but at least two whole planes) and each slab is marched as it comes, so memory is a
slab plus the output. A slab takes about SLAB_BYTES_PER_POINT bytes per grid point (the field, its
inside bits, the edge-id map, the case indices, the formula's temporaries; measured 40 for a sphere),
so a grid of few, huge planes (2 x 11586 x 11586: 134M cells in one slab, ~12 GiB) is refused.
Coordinates are passed to numpy as broadcastable (n, 1, 1), (1, m, 1), (1, 1, k) arrays, so terms
in a single variable cost a line, not a slab.
"""

from __future__ import annotations

import numpy as np

from ..errors import UsageError
from ..mesh import Mesh
from .expr import compile_expression
from .marching import check_finite, check_iso, marching_cubes_slabs, slab_planes

DEFAULT_MAX_CELLS = 512 ** 3
GRADIENT_STEP = 1e-3      # central-difference step, as a fraction of the grid spacing
_GRADIENT_CHUNK = 1 << 18  # vertices per gradient evaluation (7 points each)
SLAB_BYTES_PER_POINT = 48  # memory of one slab per grid point, estimated (see the module docstring)
SLAB_BYTES_FLOOR = 64 << 20  # slabs of the usual million cells always pass


def slab_budget(max_cells) -> int:
    """Bytes one slab may take: 8 per allowed cell (1 GiB at the default), at least 64 MiB."""
    return max(SLAB_BYTES_FLOOR, 8 * int(max_cells))


def check_slab_memory(shape, max_cells) -> None:
    """InputError (with the estimate) if one slab of the grid would need more than the budget."""
    planes = slab_planes(shape) + 1
    need = planes * shape[1] * shape[2] * SLAB_BYTES_PER_POINT
    budget = slab_budget(max_cells)
    if need > budget:
        raise UsageError(
            f"the grid {shape[0]} x {shape[1]} x {shape[2]} needs about {need / 2 ** 30:.1f} GiB at once "
            f"({planes} planes of {shape[1]} x {shape[2]} points are marched together, about "
            f"{SLAB_BYTES_PER_POINT} bytes per point), more than the {budget / 2 ** 30:.2f} GiB that "
            f"max_cells (--max-cells) {int(max_cells):,} allows (8 bytes per cell): lower the resolution "
            f"along y and z or raise the limit")


def grid_axes(bounds, resolution):
    """(bounds (2, 3), shape (3,)) checked; raises UsageError naming what is wrong."""
    b = _numbers(bounds, "bounds")
    if b.shape != (6,):
        raise UsageError(f"bounds need 6 numbers (x0,y0,z0,x1,y1,z1), got {len(b)}")
    if not np.isfinite(b).all():
        raise UsageError("bounds must be finite")
    lo, hi = b[:3], b[3:]
    for axis, name in enumerate("xyz"):
        if not hi[axis] > lo[axis]:
            raise UsageError(f"bounds: {name}1 = {hi[axis]:g} must be larger than {name}0 = {lo[axis]:g}")
    r = _numbers(resolution, "resolution")
    if r.shape == (1,):
        r = np.repeat(r, 3)
    if r.shape != (3,):
        raise UsageError(f"resolution needs 1 or 3 numbers, got {len(r)}")
    if not all(float(v).is_integer() for v in r):
        raise UsageError(f"resolution must be whole numbers, got {','.join(map(str, r.tolist()))}")
    shape = tuple(int(v) for v in r)
    if min(shape) < 2:
        raise UsageError(f"resolution must be at least 2 points per axis, got {','.join(map(str, shape))}")
    return np.stack([lo, hi]), shape


def _numbers(value, name):
    """value as a flat float64 array; UsageError when it is not numbers."""
    try:
        return np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise UsageError(f"{name} must be numbers, not {value!r}") from None


def implicit(expr, bounds, resolution, iso=0.0, normals=False, max_cells=DEFAULT_MAX_CELLS) -> Mesh:
    expression = compile_expression(expr)  # rejects a bad formula before anything else happens
    box, shape = grid_axes(bounds, resolution)
    cells = (shape[0] - 1) * (shape[1] - 1) * (shape[2] - 1)
    if cells > max_cells:
        raise UsageError(f"the grid {shape[0]} x {shape[1]} x {shape[2]} has {cells:,} cells, more than "
                         f"the limit of {int(max_cells):,} (max_cells, --max-cells): lower the resolution "
                         f"or raise the limit")
    check_slab_memory(shape, max_cells)
    iso = check_iso(iso)
    spacing = (box[1] - box[0]) / (np.array(shape) - 1)
    origin = box[0]
    # grid coordinates as origin + index * spacing, the same formula the marcher uses for vertices
    axes = [origin[d] + np.arange(shape[d]) * spacing[d] for d in range(3)]
    y = axes[1][None, :, None]
    z = axes[2][None, None, :]
    cache = {}

    def where(index):
        return "x={:.6g}, y={:.6g}, z={:.6g}".format(*(axes[d][index[d]] for d in range(3)))

    def planes(i0, i1):
        # the first plane of this slab is the last of the previous one: reuse it
        first = cache.pop(i0, None)
        start = i0 if first is None else i0 + 1
        x = axes[0][start: i1 + 1, None, None]
        block = np.ascontiguousarray(expression.evaluate(x, y, z), dtype=np.float64)
        if first is not None:
            block = np.concatenate([first[None], block])
        check_finite(block, i0, where)
        cache[i1] = block[-1].copy()
        return block

    hint = "the surface does not pass through the box: move or widen --bounds (or change --iso)"
    mesh = marching_cubes_slabs(shape, planes, iso, spacing, origin, slab=slab_planes(shape),
                                empty_hint=hint)
    if normals and len(mesh.positions):
        mesh.normals = gradient_normals(expression, mesh, spacing * GRADIENT_STEP)
        mesh.corner_normal = mesh.corner_position.copy()
    return mesh


def check_sample_grid(bounds, resolution, max_points=300 ** 3):
    """(box, shape) of the grid; UsageError when sample_grid would hold more than max_points points
    (the CLI calls it before any work, so a refused --crosscheck writes nothing)."""
    box, shape = grid_axes(bounds, resolution)
    if np.prod(shape, dtype=np.float64) > max_points:
        raise UsageError(f"--crosscheck samples the whole grid; {shape[0]}x{shape[1]}x{shape[2]} is more "
                         f"than {max_points:,} points")
    return box, shape


def sample_grid(expr, bounds, resolution, max_points=300 ** 3):
    """(volume float64 (nx, ny, nz), spacing (3,), origin (3,)): the formula on the grid implicit()
    marches, held whole; UsageError beyond max_points grid points (checked before allocating)."""
    expression = compile_expression(expr)
    box, shape = check_sample_grid(bounds, resolution, max_points)
    spacing = (box[1] - box[0]) / (np.array(shape) - 1)
    origin = box[0]
    x, y, z = (origin[d] + np.arange(shape[d]) * spacing[d] for d in range(3))
    volume = expression.evaluate(x[:, None, None], y[None, :, None], z[None, None, :])
    return np.ascontiguousarray(volume, dtype=np.float64), spacing, origin


def gradient_normals(expression, mesh: Mesh, step) -> np.ndarray:
    """(V, 3) unit normals: the central-difference gradient of the formula at each vertex.

    Where the gradient vanishes or is not finite (a crease or a flat spot of the formula) the
    area-weighted normal of the vertex's triangles is used instead.
    """
    from ..core.geometry import face_vectors

    p = mesh.positions
    out = np.empty_like(p)
    step = np.asarray(step, dtype=np.float64)
    for s in range(0, len(p), _GRADIENT_CHUNK):
        q = p[s: s + _GRADIENT_CHUNK]
        for d in range(3):
            lo, hi = q.copy(), q.copy()
            lo[:, d] -= step[d]
            hi[:, d] += step[d]
            f_hi = expression.evaluate(hi[:, 0], hi[:, 1], hi[:, 2])
            f_lo = expression.evaluate(lo[:, 0], lo[:, 1], lo[:, 2])
            out[s: s + len(q), d] = (f_hi - f_lo) / (2.0 * step[d])
    length = np.sqrt(np.einsum("ij,ij->i", out, out))
    bad = ~(np.isfinite(length) & (length > 0))
    if bad.any():
        vectors = face_vectors(mesh)
        summed = np.zeros_like(p)
        for k in range(3):
            np.add.at(summed, mesh.triangles()[:, k], vectors)
        out[bad] = summed[bad]
        length[bad] = np.sqrt(np.einsum("ij,ij->i", out[bad], out[bad]))
    with np.errstate(invalid="ignore", divide="ignore"):
        out /= length[:, None]
    out[~np.isfinite(out).all(axis=1)] = 0.0
    return out
