"""Edge counts for the crosschecks, written inside refs/ (independent of meshtool.core.topology).

    edge_use_counts(face_start, corner_position) -> int64 (E,)  face sides per undirected edge
    closed(face_start, corner_position) -> bool                 every edge used by exactly two
    closed_triangles(triangles) -> bool                         the same for an (T, 3) array
"""

from __future__ import annotations

import numpy as np


def edge_use_counts(face_start: np.ndarray, corner_position: np.ndarray) -> np.ndarray:
    cp = np.asarray(corner_position, dtype=np.int64)
    start = np.asarray(face_start, dtype=np.int64)
    nxt = np.arange(1, len(cp) + 1)
    nxt[start[1:] - 1] = start[:-1]   # the last corner of a face is followed by its first
    edges = np.sort(np.stack([cp, cp[nxt]], axis=1), axis=1)
    if len(edges) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.unique(edges, axis=0, return_counts=True)[1].astype(np.int64)


def closed(face_start, corner_position) -> bool:
    if len(face_start) < 2:
        return False
    return bool((edge_use_counts(face_start, corner_position) == 2).all())


def closed_triangles(triangles) -> bool:
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    return closed(np.arange(0, 3 * len(triangles) + 1, 3), triangles.ravel())
