"""Marching squares: the iso-lines of a sampled 2D field as OBJ polylines.

    marching_squares(image, iso, spacing, origin) -> Mesh   'l' polylines, closed loops closed
    chain_segments(segments, n_vertices) -> (line_start, line_position)
    closed_lines(mesh) -> int                                how many of its lines are closed loops

Image corner (di, dj) has bit di + 2 dj (see tables.square_tables); a saddle cell is resolved by
the bilinear interpolant's saddle, with the corner ring of a cube face, so a 2D slice of a volume
gets the same decisions as marching cubes makes there.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError, warn
from ...mesh import Mesh
from .grid import check_finite, check_grid_args, check_iso, empty_result_message
from .tables import square_tables


def marching_squares(image, iso=0.0, spacing=(1.0, 1.0), origin=(0.0, 0.0)) -> Mesh:
    """The iso-lines of a sampled 2D field as OBJ polylines ('l' elements).

    image    (ni, nj) array; image[i, j] is the value at origin + (i, j) * spacing = (x, y)
    iso      float; a point is inside when its value is < iso
    spacing  (2,) or (3,) grid step (a third number is ignored)
    origin   (2,) or (3,) position of image[0, 0]; a third number is the lines' z (else 0)
    returns  Mesh with no faces and one line per contour: open lines run from the image border to
             the border, closed loops repeat their first vertex at the end; the inside is on the
             left of every line (closed loops around an inside region run counter-clockwise seen
             from +z). Ambiguous (saddle) cells are resolved by the bilinear interpolant's saddle.
             No lines at all: a warning with the field's range (see empty_result_message).
    """
    image = np.asarray(image)
    if image.ndim != 2:
        raise InputError(f"marching squares needs a 2D array, got {image.ndim} dimension(s)")
    if not (np.issubdtype(image.dtype, np.floating) or np.issubdtype(image.dtype, np.integer)
            or image.dtype == bool):
        raise InputError(f"the image must hold numbers, has dtype {image.dtype}")
    spacing, origin = check_grid_args(image.shape, spacing, origin, 2)
    iso = check_iso(iso)
    values = np.asarray(image, dtype=np.float64)
    check_finite(values, 0)
    inside = values < iso
    edge_id, positions = _edge_vertices(values, inside, iso, spacing, origin)
    segments = _cell_segments(values, inside, iso, edge_id)
    line_start, line_position = chain_segments(segments, len(positions))
    nl = len(line_start) - 1
    if nl == 0:
        warn(empty_result_message("lines", float(values.min()), float(values.max()), iso))
    return Mesh(positions=positions, line_start=line_start, line_position=line_position,
                line_texcoord=np.full(len(line_position), -1, np.int64),
                line_object=np.full(nl, -1, np.int32), line_group=np.full(nl, -1, np.int32),
                line_material=np.full(nl, -1, np.int32))


def closed_lines(mesh: Mesh) -> int:
    """How many of the mesh's lines are closed loops (their last position is their first), as
    marching_squares closes them."""
    start = mesh.line_start
    return int(np.count_nonzero(mesh.line_position[start[1:] - 1] == mesh.line_position[start[:-1]]))


def _edge_vertices(values, inside, iso, spacing, origin):
    """(edge_id, positions): a vertex on each grid edge that crosses iso, numbered edges along i
    first (edge_id[flat index]; the j-edges from (ni - 1) * nj on), at the linear interpolation."""
    ni, nj = values.shape
    cross_a = inside[:-1] != inside[1:]        # (ni - 1, nj)
    cross_b = inside[:, :-1] != inside[:, 1:]  # (ni, nj - 1)
    size_a = cross_a.size
    flat_a, flat_b = np.flatnonzero(cross_a), np.flatnonzero(cross_b)
    edge_id = np.empty(size_a + cross_b.size, dtype=np.int64)
    edge_id[flat_a] = np.arange(len(flat_a))
    edge_id[size_a + flat_b] = len(flat_a) + np.arange(len(flat_b))
    z = origin[2] if len(origin) == 3 else 0.0
    positions = np.empty((len(flat_a) + len(flat_b), 3))
    positions[:, 2] = z
    vflat = values.reshape(-1)
    for axis, flat, low, step, start in ((0, flat_a, flat_a, nj, 0),
                                         (1, flat_b, flat_b + flat_b // (nj - 1), 1, len(flat_a))):
        v0, v1 = vflat[low], vflat[low + step]
        t = (iso - v0) / (v1 - v0)
        i, j = np.divmod(low, nj)
        grid = [i.astype(np.float64), j.astype(np.float64)]
        grid[axis] = grid[axis] + t
        rows = slice(start, start + len(flat))
        positions[rows, 0] = origin[0] + grid[0] * spacing[0]
        positions[rows, 1] = origin[1] + grid[1] * spacing[1]
    return edge_id, positions


def _cell_segments(values, inside, iso, edge_id):
    """int64 (M, 2) directed segments (vertex, vertex) of every cell, the inside on their left."""
    ni, nj = values.shape
    vflat = values.reshape(-1)
    u8 = inside.view(np.uint8)
    c1 = u8[:-1] | (u8[1:] << 1)
    case = c1[:, :-1] | (c1[:, 1:] << 2)   # (ni - 1, nj - 1)
    case = case.reshape(-1)
    active = np.flatnonzero((case != 0) & (case != 15))
    case = case[active].astype(np.int64)
    ci, cj = np.divmod(active, nj - 1)
    config = case * 2
    ambiguous = np.flatnonzero((case == 6) | (case == 9))
    if len(ambiguous):
        b = ci[ambiguous] * nj + cj[ambiguous]
        f00, f10, f11, f01 = (vflat[b + off] - iso for off in (0, nj, nj + 1, 1))
        numerator = f00 * f11 - f10 * f01
        saddle_inside = np.where(f00 < 0, numerator > 0, numerator < 0)
        config[ambiguous] += saddle_inside
    seg_count, seg_edges = square_tables()
    nseg = seg_count[config]
    cell = np.repeat(np.arange(len(config)), nseg)
    local = np.arange(len(cell)) - np.repeat(np.cumsum(nseg) - nseg, nseg)
    edges = seg_edges[config[cell], local].astype(np.int64)   # (M, 2)
    # where each cell edge sits in edge_id
    size_a = (ni - 1) * nj
    base_a = ci[cell] * nj + cj[cell]
    base_b = size_a + ci[cell] * (nj - 1) + cj[cell]
    offset = np.array([0, 1, 0, nj - 1])
    is_a = edges < 2
    flat = np.where(is_a, base_a[:, None], base_b[:, None]) + offset[edges]
    return edge_id[flat]


def chain_segments(segments, n_vertices):
    """Join directed segments (M, 2), each vertex the start of at most one and the end of at most
    one, into polylines: (line_start (L + 1,), line_position) CSR, closed loops ending where they
    began. Vectorized list ranking (pointer jumping), O(M log M).

    Order: open lines first by their first vertex, then loops by their smallest vertex (where each
    loop starts).
    """
    if len(segments) == 0:
        return np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    src, dst = segments[:, 0], segments[:, 1]
    prev = np.arange(n_vertices, dtype=np.int64)
    prev[dst] = src
    used = np.zeros(n_vertices, dtype=bool)
    used[src] = used[dst] = True
    is_head = used & (prev == np.arange(n_vertices))
    # smallest vertex over each vertex's predecessors (all of a loop after enough doublings)
    jump = prev.copy()
    smallest = np.arange(n_vertices, dtype=np.int64)
    steps = 1
    while steps < n_vertices:
        smallest = np.minimum(smallest, smallest[jump])
        jump = jump[jump]
        steps *= 2
    in_loop = used & ~is_head[jump]
    loop_head = in_loop & (smallest == np.arange(n_vertices))
    prev[loop_head] = np.flatnonzero(loop_head)   # cut each loop at its smallest vertex
    # distance from the head
    jump = prev.copy()
    dist = (prev != np.arange(n_vertices)).astype(np.int64)
    steps = 1
    while steps < n_vertices:
        dist = dist + dist[jump]
        jump = jump[jump]
        steps *= 2
    head = jump
    vertices = np.flatnonzero(used)
    loop_of = in_loop[vertices]
    order = np.lexsort((dist[vertices], head[vertices], loop_of))
    ordered = vertices[order]
    heads = head[ordered]
    new_line = np.ones(len(ordered), dtype=bool)
    new_line[1:] = heads[1:] != heads[:-1]
    starts = np.flatnonzero(new_line)
    lengths = np.diff(np.append(starts, len(ordered)))
    closed = in_loop[ordered[starts]]
    # a closed loop repeats its head at the end
    extra = closed.astype(np.int64)
    out_lengths = lengths + extra
    line_start = np.zeros(len(starts) + 1, dtype=np.int64)
    np.cumsum(out_lengths, out=line_start[1:])
    line_position = np.empty(int(line_start[-1]), dtype=np.int64)
    within = np.arange(len(ordered)) - np.repeat(starts, lengths)
    line_position[np.repeat(line_start[:-1], lengths) + within] = ordered
    line_position[line_start[1:][closed] - 1] = ordered[starts[closed]]
    return line_start, line_position
