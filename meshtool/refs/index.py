"""Reference merge counts for `convert --crosscheck`: libigl and trimesh on the same arrays.

    igl_distinct_positions(V, epsilon)        int  rows of V (V, 3) left by igl.remove_duplicate_vertices
                                                   (epsilon 0: exact; else igl snaps V / epsilon to
                                                   integers first, a grid, not a distance)
    trimesh_merged_vertices(V, F, uv, N)      int  vertices trimesh's merge_vertices keeps for the
                                                   triangles F (n, 3) over V, with per-vertex uv
                                                   (n, 2) and normals (n, 3) when given (then a vertex
                                                   is a distinct (position, uv, normal) tuple); values
                                                   are rounded to `digits` decimals (trimesh's method)
    fan_triangles(face_start)                 int64 (sum(k - 2), 3) corner indices of a fan of
                                                   every polygon (corner 0, i, i + 1)
    rounding_digits(*arrays)                  decimals keeping x * 10**d inside int64
    distinct_rows(X) -> (inverse, count)      exactly equal rows by np.unique(axis=0) (0.0 == -0.0)
    greedy_clusters(X, tolerance) -> (inverse, first)   meshtool's welding definition (a row joins the
                                                   earliest cluster whose first row is within the
                                                   tolerance), computed here from scipy's cKDTree
    crosscheck_convert(mesh, tolerance, written)  list of print_crosscheck result dicts

igl, trimesh and scipy are imported inside the functions (they are heavy). Nothing here uses
meshtool's own rows or welding code (core.rows): the counts are recomputed with numpy.
"""

from __future__ import annotations

import math

import numpy as np


def fan_triangles(face_start: np.ndarray) -> np.ndarray:
    degree = np.diff(face_start)
    n_tri = degree - 2
    first = np.repeat(face_start[:-1], n_tri)
    # the i-th triangle of a face (i = 0 .. k-3) is (c0, c0 + i + 1, c0 + i + 2)
    offsets = np.cumsum(n_tri) - n_tri
    i = np.arange(int(n_tri.sum())) - np.repeat(offsets, n_tri)
    return np.stack([first, first + i + 1, first + i + 2], axis=1).astype(np.int64)


def rounding_digits(*arrays) -> int:
    """The most decimals (<= 12) for which x * 10**d of every value stays well inside int64."""
    largest = max((float(np.abs(a).max()) for a in arrays if a is not None and a.size), default=1.0)
    room = 17 - math.ceil(math.log10(largest + 1.0))
    return int(max(0, min(12, room)))


def distinct_rows(X: np.ndarray) -> tuple[np.ndarray, int]:
    """(inverse (n,), count): rows of X (n, k) that are equal as numbers share an id (ids in
    sorted-row order, not first occurrence; the count is what is compared)."""
    X = np.asarray(X, dtype=np.float64)
    if len(X) == 0:
        return np.zeros(0, dtype=np.int64), 0
    # + 0.0 turns -0.0 into 0.0, so the two compare (and sort) as the same number
    _, inverse = np.unique(X.reshape(len(X), -1) + 0.0, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1).astype(np.int64)
    return inverse, int(inverse.max()) + 1


def greedy_clusters(X: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """(inverse (n,), first (U,)): in row order, a row joins the earliest cluster whose first row is
    within `tolerance` (Euclidean, <=), else opens a new one; clusters in order of opening."""
    from scipy.spatial import cKDTree

    X = np.asarray(X, dtype=np.float64) + 0.0
    n = len(X)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    # equal rows always share a cluster: work on the distinct rows, in order of first occurrence
    _, first_row, inverse = np.unique(X, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first_row, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    rows = first_row[order]              # distinct row k is X[rows[k]]
    pairs = cKDTree(X[rows]).query_pairs(float(tolerance), output_type="ndarray")
    cluster = np.arange(len(rows), dtype=np.int64)   # the opener (a distinct row) of each row's cluster
    if len(pairs):
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 0], pairs[:, 1]))]   # by the later row, then the earlier
        later = pairs[:, 1]
        starts = np.searchsorted(later, np.arange(len(rows) + 1))
        opener = np.ones(len(rows), dtype=bool)
        for k in np.unique(later):   # only rows with an earlier neighbour can join a cluster
            earlier = pairs[starts[k]: starts[k + 1], 0]
            earlier = earlier[opener[earlier]]
            if len(earlier):
                opener[k] = False
                cluster[k] = earlier.min()
    openers, cluster_number = np.unique(cluster, return_inverse=True)
    return cluster_number.reshape(-1)[rank[inverse.reshape(-1)]], rows[openers]


def igl_distinct_positions(positions: np.ndarray, epsilon: float = 0.0) -> int:
    import igl

    V = np.ascontiguousarray(positions, dtype=np.float64)
    if len(V) == 0:
        return 0
    SV, _, _ = igl.remove_duplicate_vertices(V, float(epsilon))
    return int(len(SV))


def trimesh_merged_vertices(positions: np.ndarray, triangles: np.ndarray, uv: np.ndarray | None = None,
                            normals: np.ndarray | None = None, digits: int | None = None) -> int:
    import trimesh

    if len(triangles) == 0:
        return 0
    if digits is None:
        digits = rounding_digits(positions, uv, normals)
    kw = {}
    if uv is not None:
        kw["visual"] = trimesh.visual.TextureVisuals(uv=np.asarray(uv, dtype=np.float64))
    if normals is not None:
        kw["vertex_normals"] = np.asarray(normals, dtype=np.float64)
    mesh = trimesh.Trimesh(vertices=np.asarray(positions, dtype=np.float64), faces=triangles,
                           process=False, validate=False, **kw)
    mesh.merge_vertices(merge_tex=uv is None, merge_norm=normals is None, digits_vertex=digits,
                        digits_norm=digits, digits_uv=digits)
    return int(len(mesh.vertices))


def crosscheck_convert(mesh, tolerance: float, written=None, welded=None) -> list[dict]:
    """meshtool's merge counts against libigl and trimesh on the same input (see refs/index.py).

    Compared exactly (tolerance 0), where all three define a duplicate the same way: distinct
    positions (igl), distinct positions of face corners (trimesh) and distinct (position, texcoord,
    normal) tuples of face corners (trimesh, when every face corner has them). With --tolerance T
    the libraries snap to a grid instead of merging by distance, so the counts are not comparable;
    then each welded position is checked to lie within T of the input position it replaced.
    `written`: the output mesh when it is the exact multi layout of `mesh`; its position count is
    compared too (when positions carry no w or colours, which igl does not know). `welded`: the
    output of a weld with tolerance T (multi layout, not compacted): its positions must be exactly
    the reference's greedy cluster openers (scipy cKDTree, written here), in order.
    """
    results = []
    positions = mesh.positions
    p_inverse, n_positions = distinct_rows(positions)
    n_igl = igl_distinct_positions(positions, 0.0)
    results.append(_count_result("distinct positions (exact)", "igl.remove_duplicate_vertices",
                                 n_positions, n_igl))
    if written is not None and mesh.position_w is None and mesh.colors is None:
        results.append(_count_result("positions written", "igl.remove_duplicate_vertices",
                                     len(written.positions), n_igl))
    if mesh.n_faces:
        cp = mesh.corner_position
        corner_p = positions[cp]
        triangles = fan_triangles(mesh.face_start)
        ours = len(np.unique(p_inverse[cp]))
        theirs = trimesh_merged_vertices(corner_p, triangles)
        results.append(_count_result("distinct face-corner positions", "trimesh merge_vertices",
                                     ours, theirs))
        ct, cn = mesh.corner_texcoord, mesh.corner_normal
        has_t = bool(len(ct) and (ct >= 0).all() and mesh.texcoords.shape[1] == 2)
        has_n = bool(len(cn) and (cn >= 0).all())
        if has_t or has_n:
            key = [p_inverse[cp]]
            uv = normals = None
            if has_t:
                key.append(distinct_rows(mesh.texcoords)[0][ct])
                uv = mesh.texcoords[ct]
            if has_n:
                key.append(distinct_rows(mesh.normals)[0][cn])
                normals = mesh.normals[cn]
            ours = distinct_rows(np.column_stack(key).astype(np.float64))[1]
            theirs = trimesh_merged_vertices(corner_p, triangles, uv=uv, normals=normals)
            what = "distinct (position" + (", texcoord" if has_t else "") + (", normal" if has_n else "") \
                + ") face corners"
            results.append(_count_result(what, "trimesh merge_vertices", ours, theirs))
    if tolerance > 0 and len(positions):
        inverse, first = greedy_clusters(positions, tolerance)
        moved = positions - positions[first[inverse]]
        deviation = float(np.sqrt(np.einsum("ij,ij->i", moved, moved)).max())
        n_grid = igl_distinct_positions(positions, tolerance)
        results.append({"what": "welded positions within tolerance of their inputs",
                        "reference": "greedy clusters by scipy cKDTree, numpy distances",
                        "deviation": deviation,
                        "tolerance": tolerance, "ok": deviation <= tolerance,
                        "note": f"the greedy definition keeps {len(first)}; igl's grid snapping at epsilon "
                                f"{tolerance:g} keeps {n_grid} (a different definition)"})
        if welded is not None and mesh.position_w is None and mesh.colors is None:
            # meshtool's welded positions: the same clusters, each kept as its first input row
            results.append(_count_result("positions after welding", "greedy clusters by scipy cKDTree",
                                         len(welded.positions), len(first)))
            if len(welded.positions) == len(first):
                gap = float(np.abs(welded.positions - positions[first]).max()) if len(first) else 0.0
                results.append({"what": "welded positions", "reference": "greedy cluster openers",
                                "deviation": gap, "tolerance": 0.0, "ok": gap == 0.0,
                                "note": f"{len(first)} positions compared"})
    return results


def _count_result(what: str, reference: str, ours: int, theirs: int) -> dict:
    return {"what": what, "reference": reference, "deviation": float(abs(ours - theirs)),
            "tolerance": 0.0, "ok": ours == theirs, "note": f"meshtool {ours}, reference {theirs}"}
