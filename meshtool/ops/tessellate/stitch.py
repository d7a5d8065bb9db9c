"""The triangles of a surface's grid whose sides carry other samples: a 'con' join's points along
a side of an untrimmed surface (joins.py) take the place of the grid's own row there, and a
triangle strip stitches them to the grid's next row (a zipper of the two sorted sequences).

    stitched_grid(us, vs, chains) -> triangles (t, 3) | None
        us, vs   the grid's parameters (nx,), (ny,); grid point (i, j) is index j * nx + i
        chains   {side: (coordinates (n,) increasing, indices (n,))}: the points along a side
                 (0 bottom v=t0, 1 right u=s1, 2 top v=t1, 3 left u=s0), first and last at the
                 side's ends, as indices into the caller's points (the grid's first); coordinates
                 are u along the bottom and top, v along the right and left
        triangles  counter-clockwise in (u, v) as the grid's cells are; None when two opposite
                 sides are joined with no grid line between them (the caller cuts the domain then)
    zipper(outer, outer_index, inner, inner_index) -> triangles: the strip between two sequences
    cells(nx, i0, i1, j0, j1) -> the two triangles of each grid cell in columns i0..i1, rows j0..j1
    cell_triangles(v00, nx) -> the two triangles of the cells with lower left corners v00
    grid_uv(us, vs) -> the grid's points in (u, v), point (i, j) at row j * nx + i

The grid's cells keep their two triangles wherever they do not touch a joined side. A joined side
gives up its grid row; the strip between its chain and the grid's next row (or column) holds one
triangle per point of either sequence beyond the first: the zipper advances along whichever
sequence's next point comes first. Where two joined sides meet at a corner the corner cell is cut
along its diagonal between the two strips, so they share that edge.
"""

from __future__ import annotations

import numpy as np


def grid_uv(us, vs) -> np.ndarray:
    """The grid's points (len(us) * len(vs), 2) in (u, v), point (i, j) at row j * nx + i."""
    return np.column_stack([np.tile(us, len(vs)), np.repeat(vs, len(us))])


def cell_triangles(v00: np.ndarray, nx: int) -> np.ndarray:
    """The two triangles of the grid cells whose lower left corners are v00 (split along the
    diagonal from v00 to v00 + nx + 1), first triangles first."""
    v10, v01, v11 = v00 + 1, v00 + nx, v00 + nx + 1
    return np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])


def cells(nx: int, i0: int, i1: int, j0: int, j1: int) -> np.ndarray:
    """The two triangles of each grid cell with corners in columns i0..i1 and rows j0..j1."""
    j, i = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1), indexing="ij")
    return cell_triangles((j * nx + i).ravel(), nx)


def zipper(outer, outer_index, inner, inner_index) -> np.ndarray:
    """The strip between two sorted sequences (coordinates and point indices), from the rung
    outer[0]-inner[0] to outer[-1]-inner[-1]: (o_a, o_a+1, i_b) or (o_a, i_b+1, i_b) triangles,
    advancing the sequence whose next coordinate is smaller (the outer one on a tie)."""
    a = b = 0
    m, n = len(outer) - 1, len(inner) - 1
    tris = []
    while a < m or b < n:
        if b == n or (a < m and outer[a + 1] <= inner[b + 1]):
            tris.append((outer_index[a], outer_index[a + 1], inner_index[b]))
            a += 1
        else:
            tris.append((outer_index[a], inner_index[b + 1], inner_index[b]))
            b += 1
    return np.array(tris, dtype=np.int64).reshape(-1, 3)


def stitched_grid(us, vs, chains: dict):
    """See the module docstring: the triangles of the grid us x vs with chains on its sides."""
    nx, ny = len(us), len(vs)
    i0, i1 = int(3 in chains), nx - 1 - int(1 in chains)
    j0, j1 = int(0 in chains), ny - 1 - int(2 in chains)
    if i0 > i1 or j0 > j1:
        return None
    parts = [cells(nx, i0, i1, j0, j1)]
    columns, rows = np.arange(i0, i1 + 1), np.arange(j0, j1 + 1)
    inner_lines = {0: (us[columns], j0 * nx + columns), 1: (vs[rows], rows * nx + i1),
                   2: (us[columns], j1 * nx + columns), 3: (vs[rows], rows * nx + i0)}
    for side, (coords, index) in sorted(chains.items()):
        tris = zipper(coords, index, *inner_lines[side])
        parts.append(tris[:, ::-1] if side in (2, 3) else tris)   # top and left run clockwise
    return np.concatenate(parts)
