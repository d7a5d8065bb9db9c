"""Edge flips toward the constrained Delaunay triangulation of an ear-cut domain: an ear cutter
leaves fans of long, thin triangles (a strip between two rows of points becomes a fan from one of
them); flipping every edge whose opposite point lies inside the circumcircle of the triangle
across it (Lawson's flips) turns them into triangles about as wide as the rows are apart, which
refine.py then splits far less.

    delaunay_flips(points (n, 2), triangles (t, 3), held=()) -> triangles (t, 3)
        counter-clockwise triangles in, counter-clockwise triangles out, the same points and the
        same outline; edges on one triangle only (the outline) and held ones ({(lo, hi)} index
        pairs, a loop's or a join's edges) are never flipped

The flips run natively (ops._flips.lawson: a stack of edges, each flip pushing the four around
its quad); a point on the circle (a grid's four corners) does not flip, so they end.
"""

from __future__ import annotations

import numpy as np

from ...core.native import load
from .refine import edge_keys, triangle_edges


def neighbours(triangles: np.ndarray, n: int) -> np.ndarray:
    """(t, 3) the triangle across each edge (corner k to corner k + 1), -1 where none (or where
    more than two triangles share the edge)."""
    key = edge_keys(triangle_edges(triangles), n).ravel()
    order = np.argsort(key, kind="stable")
    ks = key[order]
    out = np.full(key.shape, -1, dtype=np.int64)
    pair = np.flatnonzero(ks[1:] == ks[:-1])
    lone = np.ones(len(pair), dtype=bool)   # exactly two: not a third one after or before
    lone &= np.concatenate([pair[1:] - pair[:-1] > 1, [True]])
    lone &= np.concatenate([[True], pair[1:] - pair[:-1] > 1])
    e1, e2 = order[pair[lone]], order[pair[lone] + 1]
    out[e1], out[e2] = e2 // 3, e1 // 3
    return out.reshape(-1, 3)


def delaunay_flips(points, triangles, held=()):
    t = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    n = len(points)
    keys = np.array(sorted(a * n + b for a, b in held), dtype=np.int64)
    nb = neighbours(t, n)
    load("meshtool.ops._flips").lawson(np.ascontiguousarray(points, dtype=np.float64), t, nb,
                                       keys, 64 * len(t) + 1024)
    return t
