"""Edge flips toward the constrained Delaunay triangulation of an ear-cut domain: an ear cutter
leaves fans of long, thin triangles (a strip between two rows of points becomes a fan from one of
them); flipping every edge whose opposite point lies inside the circumcircle of the triangle
across it (Lawson's flips, course notes: Delaunay-Triangulierung) turns them into triangles about
as wide as the rows are apart, which refine.py then splits far less.

    delaunay_flips(points (n, 2), triangles (t, 3), held=()) -> triangles (t, 3)
        counter-clockwise triangles in, counter-clockwise triangles out, the same points and the
        same outline; edges on one triangle only (the outline) and held ones ({(lo, hi)} index
        pairs, a loop's or a join's edges) are never flipped

Each round flips an independent set of the violating edges (no two share a triangle), chosen by
how far their opposite points lie inside; a point on the circle (a grid's four corners) does not
flip, so the rounds end.
"""

from __future__ import annotations

import numpy as np

ROUNDS = 200


def _incircle(a, b, c, d):
    """> 0 where d lies inside the circumcircle of the counter-clockwise triangle a b c, scaled
    by the triangle's size (so the sign test below has a relative threshold)."""
    ad, bd, cd = a - d, b - d, c - d
    det = ((ad[:, 0] ** 2 + ad[:, 1] ** 2) * (bd[:, 0] * cd[:, 1] - cd[:, 0] * bd[:, 1])
           - (bd[:, 0] ** 2 + bd[:, 1] ** 2) * (ad[:, 0] * cd[:, 1] - cd[:, 0] * ad[:, 1])
           + (cd[:, 0] ** 2 + cd[:, 1] ** 2) * (ad[:, 0] * bd[:, 1] - bd[:, 0] * ad[:, 1]))
    scale = np.maximum.reduce([np.einsum("nk,nk->n", x, x) for x in (ad, bd, cd)]) ** 2
    return det / np.where(scale > 0, scale, 1.0)


def delaunay_flips(points, triangles, held=()):
    t = np.array(triangles, dtype=np.int64)
    n = len(points)
    held_keys = np.array(sorted(a * n + b for a, b in held), dtype=np.int64)
    for _ in range(ROUNDS):
        a, b = t, np.roll(t, -1, axis=1)
        key = (np.minimum(a, b) * n + np.maximum(a, b)).ravel()
        order = np.argsort(key, kind="stable")
        ks = key[order]
        pair = np.flatnonzero(ks[1:] == ks[:-1])
        if not len(pair):
            break
        e1, e2 = order[pair], order[pair + 1]          # (triangle * 3 + edge) on either side
        keep = ~np.isin(ks[pair], held_keys) if len(held_keys) else np.ones(len(pair), bool)
        e1, e2 = e1[keep], e2[keep]
        t1, k1, t2, k2 = e1 // 3, e1 % 3, e2 // 3, e2 % 3
        pa, pb = t[t1, k1], t[t1, (k1 + 1) % 3]          # t1 = (a, b, c), t2 = (b, a, d)
        pc, pd = t[t1, (k1 + 2) % 3], t[t2, (k2 + 2) % 3]
        score = _incircle(points[pa], points[pb], points[pc], points[pd])
        bad = score > 1e-9
        if not bad.any():
            break
        t1, t2, pa, pb, pc, pd, score = (x[bad] for x in (t1, t2, pa, pb, pc, pd, score))
        # an independent set: each triangle goes to its most violating edge (ties: the first)
        rank = np.empty(len(score), dtype=np.int64)
        rank[np.argsort(-score, kind="stable")] = np.arange(len(score))
        winner = np.full(len(t), len(score))
        np.minimum.at(winner, t1, rank)
        np.minimum.at(winner, t2, rank)
        take = (winner[t1] == rank) & (winner[t2] == rank)
        t[t1[take]] = np.column_stack([pc[take], pa[take], pd[take]])
        t[t2[take]] = np.column_stack([pc[take], pd[take], pb[take]])
    return t
