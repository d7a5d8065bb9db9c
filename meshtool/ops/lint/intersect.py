"""Self-intersection for MT307 (opt-in): a bounding-box sweep over the fan triangles of the faces,
then libigl's triangle-triangle test on each candidate pair that shares no position.

    intersecting_faces(ctx) -> int64 (P, 2) face pairs (a < b), sorted
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError


def intersecting_faces(ctx) -> np.ndarray:
    try:
        import igl
    except ImportError:
        raise InputError("MT307 (self-intersection) needs libigl: pip install libigl") from None
    m = ctx.mesh
    first = np.repeat(m.face_start[:-1], ctx.degrees)
    ci = np.arange(m.n_corners)
    fan = (ci != first) & (ctx.corner_next != first)
    tri = np.stack([first[fan], ci[fan], ctx.corner_next[fan]], axis=1)
    tri_face = ctx.corner_face[fan]
    pts = ctx.corner_points[tri]                     # (T, 3, 3)
    tpos = m.corner_position[tri]
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    order = np.argsort(lo[:, 0], kind="stable")
    sorted_lo = lo[order, 0]
    pairs = set()
    for rank, i in enumerate(order):
        end = np.searchsorted(sorted_lo, hi[i, 0], side="right")
        cand = order[rank + 1:end]
        cand = cand[(lo[cand] <= hi[i]).all(axis=1) & (hi[cand] >= lo[i]).all(axis=1)]
        cand = cand[tri_face[cand] != tri_face[i]]
        cand = cand[~np.isin(tpos[cand], tpos[i]).any(axis=1)]
        for j in cand:
            a, b = pts[i][:, None, :], pts[j][:, None, :]   # (3, 1, 3): corners as (1, 3) rows
            hit = igl.tri_tri_intersection_test_3d(a[0], a[1], a[2], b[0], b[1], b[2])[0]
            if hit:
                fa, fb = sorted((int(tri_face[i]), int(tri_face[j])))
                pairs.add((fa, fb))
    return np.array(sorted(pairs), np.int64).reshape(-1, 2)
