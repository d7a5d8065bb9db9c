"""Refinement of a triangulated parameter domain: edges split at their midpoints, conformingly
(an edge split in one triangle is split in the triangle across it too, so no T-junctions).

    refine_triangles(points, triangles, deviation, limit, fixed=(), good=None) -> (points, triangles)
        every triangle whose deviation(points, triangles) > limit split at its longest edge that
        is not fixed, round after round until none is left (sampling.TooFine if that takes more
        than MAX_POINTS points or ROUNDS rounds); a triangle that met the limit and was not split
        is not measured again (good: the triangles known to meet it already)
    refine_edges(points, triangles, excess, fixed=()) -> (points, triangles)
        every edge that is not fixed and whose excess(points, a, b) > 1 split, until none is left
    triangle_edges(triangles) -> (t, 3, 2) each triangle's edges as (lo, hi), edge k from corner k
    edge_keys(edges, n) -> int64 keys lo * n + hi of (lo, hi) index pairs
    split(points, triangles, marked) -> (points, triangles, parent)
        marked (k, 2) edges (lo < hi) split at their midpoints, each triangle by its split edges
        (one, two or four children, in the triangles' order); parent: each child's triangle
    fixed      edges (uv bytes pairs) never split: a 'con' join's samples, which both surfaces share
"""

from __future__ import annotations

import numpy as np

from .sampling import TooFine

ROUNDS = 40
MAX_POINTS = 1 << 22


def triangle_edges(triangles):
    """Each triangle's three edges (t, 3, 2) as (lo, hi) index pairs: edge k runs from corner k to
    corner k + 1."""
    a, b = triangles, np.roll(triangles, -1, axis=1)
    return np.stack([np.minimum(a, b), np.maximum(a, b)], axis=-1)


def edge_keys(edges, n: int) -> np.ndarray:
    """(lo, hi) pairs (..., 2) of points 0..n-1 as one int64 key each, lo * n + hi."""
    return edges[..., 0] * n + edges[..., 1]


def _index_pairs(points, fixed) -> np.ndarray:
    """The fixed edges as sorted index keys lo * n + hi (those whose ends are points)."""
    if not fixed:
        return np.zeros(0, np.int64)
    index = {p.tobytes(): i for i, p in enumerate(points)}
    n = len(points)
    keys = [min(index[a], index[b]) * n + max(index[a], index[b]) for a, b in fixed
            if a in index and b in index]
    return np.unique(np.array(keys, dtype=np.int64))


def _rekey(keys, n_old, n_new):
    """Edge keys lo * n_old + hi as lo * n_new + hi (the points grew; old indices kept)."""
    return (keys // n_old) * n_new + keys % n_old


def refine_triangles(points, triangles, deviation, limit, fixed=(), good=None, rounds=ROUNDS):
    held = _index_pairs(points, fixed)
    good = np.zeros(len(triangles), dtype=bool) if good is None else good.copy()
    for _ in range(rounds):
        todo = np.flatnonzero(~good)
        bad_rows = todo[deviation(points, triangles[todo]) > limit]
        good[todo] = True
        good[bad_rows] = False
        if not len(bad_rows):
            return points, triangles
        if len(points) + len(bad_rows) > MAX_POINTS:
            raise TooFine(f"needs more than {MAX_POINTS:,} points to stay within {limit!r}")
        t = triangles[bad_rows]
        lengths = np.linalg.norm(points[np.roll(t, -1, axis=1)] - points[t], axis=-1)
        e = triangle_edges(t)
        if len(held):
            lengths = np.where(np.isin(edge_keys(e, len(points)), held), -1.0, lengths)
        longest = np.argmax(lengths, axis=1)
        rows = np.arange(len(t))
        usable = lengths[rows, longest] >= 0
        good[bad_rows[~usable]] = True   # every edge a join's: as both sides have it
        marked = e[rows, longest][usable]
        if not len(marked):
            return points, triangles
        n_old = len(points)
        points, triangles, parent = split(points, triangles, marked)
        held = _rekey(held, n_old, len(points))
        good = good[parent] & (np.bincount(parent, minlength=len(good)) == 1)[parent]
    raise TooFine(f"does not come within {limit!r} in {rounds} rounds of halving")


def refine_edges(points, triangles, excess, fixed=(), rounds=4 * 12):
    held = _index_pairs(points, fixed)
    for _ in range(rounds):
        n = len(points)
        keys = np.unique(edge_keys(triangle_edges(triangles), n))
        e = np.column_stack([keys // n, keys % n])
        e = e[excess(points, e[:, 0], e[:, 1]) > 1]
        if len(held):
            e = e[~np.isin(edge_keys(e, n), held)]
        if not len(e):
            break
        if len(points) + len(e) > MAX_POINTS:
            raise TooFine(f"needs more than {MAX_POINTS:,} points for its stech cparmb spacing")
        n_old = len(points)
        points, triangles, _ = split(points, triangles, e)
        held = _rekey(held, n_old, len(points))
    return points, triangles


def split(points, triangles, marked):
    n = len(points)
    keys = np.unique(edge_keys(marked, n))
    lo, hi = keys // n, keys % n
    points = np.concatenate([points, 0.5 * (points[lo] + points[hi])])
    # only triangles with two corners at split edges' ends can have a split edge
    ends = np.zeros(n, dtype=bool)
    ends[lo] = ends[hi] = True
    cand = np.flatnonzero(ends[triangles].sum(axis=1) >= 2)
    k = edge_keys(triangle_edges(triangles[cand]), n)
    pos = np.minimum(np.searchsorted(keys, k), max(len(keys) - 1, 0))
    found = keys[pos] == k
    mid = np.where(found, n + pos, -1)
    count = found.sum(axis=1)
    # rotate each triangle so that its split edges come first: one split: edge 0; two: edges 0, 1
    r = np.where(count == 1, np.argmax(found, axis=1),
                 np.where(count == 2, (np.argmin(found, axis=1) - 2) % 3, 0))
    cols = (r[:, None] + np.arange(3)) % 3
    rows = np.arange(len(cand))[:, None]
    t, m = triangles[cand][rows, cols], mid[rows, cols]
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    m0, m1, m2 = m[:, 0], m[:, 1], m[:, 2]
    children = np.ones(len(triangles), dtype=np.int64)
    children[cand] = np.array([1, 2, 3, 4])[count]
    start = np.concatenate([[0], np.cumsum(children)[:-1]])
    out = np.empty((int(children.sum()), 3), dtype=np.int64)
    parent = np.repeat(np.arange(len(triangles)), children)
    whole = children == 1
    out[start[whole]] = triangles[whole]
    cases = {1: [(a, m0, c), (m0, b, c)],
             2: [(a, m0, c), (m0, b, m1), (m0, m1, c)],
             3: [(a, m0, m2), (m0, b, m1), (m2, m1, c), (m0, m1, m2)]}
    for n_split, shapes in cases.items():
        sel = np.flatnonzero(count == n_split)
        for j, shape in enumerate(shapes):
            out[start[cand[sel]] + j] = np.column_stack([x[sel] for x in shape])
    return points, out, parent
