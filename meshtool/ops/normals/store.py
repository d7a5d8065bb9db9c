"""Storing computed normals into the mesh: each distinct normal once (core.rows.unique_rows).

    distinct(rows) -> (table (m, 3), inverse (n,))   rows compared as numbers (-0.0 == 0.0, stored
                                                     as +0.0), table in order of first appearance
    assign(mesh, candidates, corner_row, keep, all_used) -> Mesh
"""

from __future__ import annotations

import numpy as np

from ...core.rows import unique_rows
from ...mesh import Mesh


def distinct(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rows = np.ascontiguousarray(rows, dtype=np.float64).reshape(-1, 3)
    inverse, first = unique_rows(rows)
    return rows[first] + 0.0, inverse


def assign(mesh: Mesh, candidates: np.ndarray, corner_row: np.ndarray, keep: bool,
           all_used: bool = False) -> Mesh:
    """The mesh with corner normals candidates[corner_row], each distinct normal stored once.

    keep: corners that already have a normal keep it (and the normal table keeps its entries and
    their order); new normals equal to an existing entry reuse it, others are appended.
    """
    if all_used and not keep:  # every candidate is some corner's (fans): no compaction needed
        table, inverse = distinct(candidates)
        return mesh.replace(normals=table, corner_normal=inverse[corner_row])
    fill = np.flatnonzero(mesh.corner_normal < 0) if keep else None
    rows = corner_row if fill is None else corner_row[fill]
    # only the candidate rows some corner uses go into the table (a scatter, not a sort)
    used = np.zeros(len(candidates), dtype=bool)
    used[rows] = True
    if not keep and used.all():  # the usual case (every fan is some corner's): no compaction
        table, inverse = distinct(candidates)
        return mesh.replace(normals=table, corner_normal=inverse[corner_row])
    used_rows = np.flatnonzero(used)
    compact = np.cumsum(used) - 1
    if not keep:
        table, inverse = distinct(candidates[used_rows])
        return mesh.replace(normals=table, corner_normal=inverse[compact[corner_row]])
    old = mesh.normals
    n_old = len(old)
    table, inverse = distinct(np.concatenate([old, candidates[used_rows]]))
    # a value's first occurrence is an old entry whenever one exists (old rows come first)
    first = np.empty(len(table), dtype=np.int64)
    first[inverse[::-1]] = np.arange(len(inverse) - 1, -1, -1)
    is_new = first >= n_old
    new_index = np.where(is_new, n_old + np.cumsum(is_new) - 1, first)
    corner_normal = mesh.corner_normal.copy()
    corner_normal[fill] = new_index[inverse[n_old:]][compact[rows]]
    appended = table[is_new]
    return mesh.replace(normals=np.concatenate([old, appended]), corner_normal=corner_normal)
