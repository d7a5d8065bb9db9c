"""meshtool tessellate (issue 27) on trimmed surfaces that curve: the tolerance kept when measured
densely (inside the triangles and along the trimming loops), the grid's own cells kept inside the
domain (clip.py) so a trimmed surface costs no more than its grid, the ear cutter's fans flipped
into strips (flips.py), conforming splits (refine.py), and resolutions beyond the limits refused
with a located error."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_tessellate import triangle_deviation
from test_tessellate_techniques import barrel, references

from meshtool.errors import InputError
from meshtool.obj.reader import parse_obj
from meshtool.ops.tessellate import tessellate

DATA = Path(__file__).resolve().parent.parent / "data" / "freeform"


def trimmed_barrel(kind: str) -> bytes:
    """data/freeform/trimmed_barrel.obj: the two bicubic halves of a barrel (test_tessellate_
    techniques' barrel, its seams shared), each cut by the circle of radius 1/4 around (1/2, 1/2)
    in its parameter square: a 'hole' (the square without the disc) or a 'trim' (the disc)."""
    return (DATA / "trimmed_barrel.obj").read_bytes().replace(b"hole 0 4 1", f"{kind} 0 4 1".encode())


def _pieces(out, refs):
    tri = out.corner_position.reshape(-1, 3)
    xyz = out.positions[tri]
    uv = out.texcoords[out.corner_texcoord.reshape(-1, 3)][..., :2]   # no vt: T = (u, v)
    second = xyz[..., 0].mean(axis=1) < 0                             # the x <= 0 half
    return [(ref, uv[mine], xyz[mine]) for ref, mine in zip(refs, (~second, second), strict=True)]


def _open_segments(xyz):
    """The 3D segments of the edges that only one triangle has."""
    flat = xyz.reshape(-1, 3)
    pts, idx = np.unique(flat, axis=0, return_inverse=True)
    t = idx.reshape(-1, 3)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return pts[edges[counts == 1]]


def _distance_to_segments(p, seg):
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    worst = 0.0
    for chunk in np.array_split(p, max(1, len(p) // 64)):
        t = np.einsum("pnk,nk->pn", chunk[:, None] - a[None], ab) / np.einsum("nk,nk->n", ab, ab)
        q = a[None] + np.clip(t, 0, 1)[..., None] * ab[None]
        worst = max(worst, float(np.linalg.norm(chunk[:, None] - q, axis=-1).min(axis=1).max()))
    return worst


@pytest.mark.parametrize("kind", ["hole", "trim"])
@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_trimmed_curved_surface_keeps_the_tolerance_densely(kind, tol):
    mesh = parse_obj(trimmed_barrel(kind))
    out, report = tessellate(mesh, tolerance=tol)
    assert report["trimmed"] == 2
    refs = references(mesh)
    s = np.linspace(0, 2 * math.pi, 1501)
    circle = np.column_stack([0.5 + 0.25 * np.cos(s), 0.5 + 0.25 * np.sin(s)])
    for ref, uv, xyz in _pieces(out, refs):
        # inside the triangles: 45 barycentric samples each, against scipy's NdBSpline
        assert triangle_deviation(ref, uv, xyz, n=8) <= tol
        # along the loop: the true trimmed edge (the circle's image) within tol of the cut's edge
        assert _distance_to_segments(ref(circle), _open_segments(xyz)) <= tol
        # and every triangle where the domain is: in the disc (trim) or outside it (hole), to the
        # chords' sagitta (the loop polygon is inscribed in the circle)
        r = np.linalg.norm(uv.mean(axis=1) - 0.5, axis=1)
        assert ((r < 0.25) if kind == "trim" else (r > 0.24)).all()


@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_a_trimmed_surface_costs_no_more_than_its_grid(tol):
    """The hole's square keeps the grid's cells away from the circle: fewer triangles than the
    untrimmed grid (which meets the 2x of the best uniform grid); the disc alone: within twice
    its share of the grid's area (pi / 16), the band along the circle included."""
    whole = tessellate(parse_obj(barrel(con=False)), tolerance=tol)[1]["triangles"]
    hole = tessellate(parse_obj(trimmed_barrel("hole")), tolerance=tol)[1]["triangles"]
    disc = tessellate(parse_obj(trimmed_barrel("trim")), tolerance=tol)[1]["triangles"]
    assert hole < whole
    assert disc <= 2 * (math.pi / 16) * whole


def test_the_grids_cells_are_kept_and_the_band_tiles_the_rest():
    from meshtool.ops.tessellate.clip import clipped

    us, vs = np.linspace(0, 1, 21), np.linspace(0, 1, 11)
    s = np.linspace(0, 2 * math.pi, 200, endpoint=False)
    hole = np.column_stack([0.5 + 0.3 * np.cos(s), 0.5 + 0.2 * np.sin(s)])[::-1]
    # the rectangle's sides sampled at the grid's points (as trim.py does with cells)
    side = np.concatenate([np.column_stack([us, 0 * us])[:-1], np.column_stack([0 * vs + 1, vs])[:-1],
                           np.column_stack([us[::-1], 0 * us + 1])[:-1],
                           np.column_stack([0 * vs, vs[::-1]])[:-1]])
    pts, tri, on_grid = clipped([(side, [hole])], us, vs)
    uv = pts[tri]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    assert (area > 0).all()
    x, y = hole[:, 0], hole[:, 1]
    ring = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    assert abs(area.sum() - (1 - ring)) < 1e-12
    c = uv.mean(axis=1)
    assert (((c[:, 0] - 0.5) / 0.3) ** 2 + ((c[:, 1] - 0.5) / 0.2) ** 2 > 0.99).all()   # chords
    # the kept cells: the grid's two triangles each; every cell clear of the ellipse (the closest
    # point of its rectangle to the centre outside it, by 1e-3) kept, the sides' cells included (their
    # edges on the rectangle are no loop's to give way to), and none that reaches inside the
    # hole's polygon (inscribed in the ellipse to within 1 - cos(pi / 200))
    assert np.allclose(np.abs(area[on_grid]), 0.5 * 0.05 * 0.1)
    lo = np.round(uv[on_grid].min(axis=1) / [0.05, 0.1]).astype(int)
    kept = {(int(i), int(j)) for i, j in lo}
    assert len(kept) == on_grid.sum() // 2
    ci, cj = np.meshgrid(np.arange(20), np.arange(10), indexing="ij")
    near = np.column_stack([np.clip(0.5, ci.ravel() * 0.05, ci.ravel() * 0.05 + 0.05),
                            np.clip(0.5, cj.ravel() * 0.1, cj.ravel() * 0.1 + 0.1)])
    reach = np.hypot((near[:, 0] - 0.5) / 0.3, (near[:, 1] - 0.5) / 0.2)
    cell_ids = list(zip(ci.ravel().tolist(), cj.ravel().tolist(), strict=True))
    assert {c for c, r in zip(cell_ids, reach, strict=True) if r > 1.001} <= kept
    assert not {c for c, r in zip(cell_ids, reach, strict=True) if r < 0.999} & kept


def test_flips_turn_a_fan_into_a_strip():
    from meshtool.ops.tessellate.flips import delaunay_flips

    n = 30   # two rows of n points, h apart: the ear cutter's fan from one corner to the far row
    bottom = np.column_stack([np.arange(n, dtype=float), np.zeros(n)])
    top = np.column_stack([np.arange(n, dtype=float)[::-1], np.full(n, 0.5)])
    pts = np.concatenate([bottom, top])
    fan = [[0, k, k + 1] for k in range(1, n - 1)] + [[0, n - 1, n]]
    fan += [[0, k, k + 1] for k in range(n, 2 * n - 1)]
    tri = delaunay_flips(pts, np.array(fan), held={(k, k + 1) for k in range(2 * n - 1)} | {(0, 2 * n - 1)})
    uv = pts[tri]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    assert (area > 0).all() and abs(area.sum() - 0.5 * (n - 1)) < 1e-9
    assert np.ptp(uv[..., 0], axis=1).max() <= 1.0    # every triangle spans one column: a strip
    ring = {tuple(sorted(e)) for t in tri.tolist() for e in zip(t, t[1:] + t[:1], strict=True)}
    assert {(k, k + 1) for k in range(2 * n - 1)} <= ring   # the outline is kept


def test_split_is_conforming():
    from meshtool.ops.tessellate.refine import split

    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    out_pts, out, parent = split(pts, tri, np.array([[0, 2]]))   # the shared diagonal
    assert len(out_pts) == 5 and np.allclose(out_pts[4], [0.5, 0.5])
    assert len(out) == 4 and parent.tolist() == [0, 0, 1, 1]
    uv = out_pts[out]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    assert np.allclose((e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2, 0.25)
    _, out, parent = split(pts, tri, np.array([[0, 1], [1, 2], [0, 2]]))
    assert len(out) == 4 + 2 and parent.tolist() == [0, 0, 0, 0, 1, 1]


def test_a_resolution_beyond_the_limits_is_a_located_input_error(monkeypatch):
    from meshtool.ops.tessellate import sampling

    monkeypatch.setattr(sampling, "MAX_CELLS", 4096)
    with pytest.raises(InputError, match=r"'surf' \(line \d+\): its grid needs more than 4,096 "
                                         r"cells \(\d+ x \d+ intervals in each of its 1 spans "
                                         r"still deviate up to [\d.]+ times what is asked\)"):
        tessellate(parse_obj(barrel(con=False)), tolerance=1e-6)
    with pytest.raises(InputError, match=r"'surf' \(line \d+\): 100 x 100 intervals in each of "
                                         r"its 1 spans are more than 4,096 grid cells"):
        tessellate(parse_obj(barrel(con=False)), steps=100)
    monkeypatch.setattr(sampling, "MAX_INTERVALS", 64)
    circle = (sampling.__file__.rsplit("/meshtool/", 1)[0] + "/data/freeform/nurbs_circle.obj")
    with pytest.raises(InputError, match=r"'curv' \(line \d+\): needs more than 64 intervals to "
                                         r"stay within 1e-09"):
        tessellate(parse_obj(open(circle, "rb").read()), tolerance=1e-9)


def test_the_cli_refuses_a_too_fine_steps_with_exit_3(tmp_path):
    from click.testing import CliRunner

    from meshtool.cli import main

    src = tmp_path / "barrel.obj"
    src.write_bytes(barrel(con=False))
    result = CliRunner().invoke(main, ["tessellate", str(src), "--steps", "100000",
                                       "-o", str(tmp_path / "out.obj")])
    assert result.exit_code == 3, result.output
    assert "more than 4,194,304 grid cells" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "out.obj").exists()


def test_flips_leave_every_free_edge_locally_delaunay():
    """A star-shaped polygon of 400 corners ear-cut and flipped: the same area, counter-clockwise
    triangles, the outline kept, and no inner edge with the opposite point inside the circle."""
    from meshtool.ops.tessellate.flips import delaunay_flips, neighbours
    from meshtool.ops.tessellate.trim import triangulate_region

    rng = np.random.default_rng(5)
    s = np.sort(rng.random(400)) * 2 * math.pi
    r = 1 + 0.3 * rng.random(400)
    poly = np.column_stack([r * np.cos(s), r * np.sin(s)])
    pts, tri = triangulate_region(poly, [])
    out = delaunay_flips(pts, tri)
    uv = pts[out]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    x, y = poly[:, 0], poly[:, 1]
    assert (area > 0).all() and abs(area.sum() - 0.5 * (np.dot(x, np.roll(y, -1))
                                                        - np.dot(np.roll(x, -1), y))) < 1e-9
    nb = neighbours(out, len(pts))
    violated = 0
    for t, k in zip(*np.nonzero(nb >= 0), strict=True):
        a, b, c = (pts[out[t, (k + j) % 3]] for j in range(3))
        o = nb[t, k]
        d = pts[[v for v in out[o] if v not in out[t]][0]]
        m = np.array([[*(p - d), np.dot(p - d, p - d)] for p in (a, b, c)])
        scale = max(np.dot(p - d, p - d) for p in (a, b, c)) ** 2
        violated += np.linalg.det(m) / scale > 1e-9
    assert violated == 0
    def edge_count(t):
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        return len(np.unique(np.sort(e, axis=1), axis=0))

    assert edge_count(out) == edge_count(tri)   # flips trade an edge for an edge


def stacked(con: bool = True, eps: float = 1e-9) -> bytes:
    """Three half-cylinder patches (bicubic by linear, test_tessellate_techniques' tube halves)
    stacked in z, the middle one joined by 'con' along both its bottom and top sides (the top
    patch eps higher): with one interval in v, its grid has no line between the two joins."""
    k = 4 / 3
    half = [(0, -1), (k, -1), (k, 1), (0, 1)]
    lines = []
    for s in range(3):
        for z in (s + (eps if s == 2 else 0.0), s + 1.0):
            lines += [f"v {x!r} {y!r} {z!r}" for x, y in half]
    text = "\n".join(lines) + "\nvp 0 0\nvp 1 0\nvp 1 1\nvp 0 1\n"
    text += "cstype bezier\ndeg 1\ncurv2 1 2\nparm u 0 1\nend\ncurv2 4 3\nparm u 0 1\nend\n"
    text += "deg 3 1\n" + "".join(f"surf 0 1 0 1 {' '.join(str(8 * s + i) for i in range(1, 9))}\n"
                                  "parm u 0 1\nparm v 0 1\nend\n" for s in range(3))
    if con:
        text += "con 1 0 1 2 2 0 1 1\ncon 2 0 1 2 3 0 1 1\n"
    return text.encode()


@pytest.mark.parametrize("tol", [1e-2, 1e-3])
def test_a_surface_joined_on_opposite_sides_is_cut_on_its_grids_cells(tol):
    """Where a grid cannot take the joins (nothing between its joined bottom and top), the surface
    is cut in its domain on its grid's cells: closed at both joins, within the tolerance densely,
    and at most twice the triangles of the unjoined grids."""
    from scipy.interpolate import NdBSpline

    mesh = parse_obj(stacked())
    out, report = tessellate(mesh, tolerance=tol)
    alone = tessellate(parse_obj(stacked(con=False)), tolerance=tol)[1]
    assert report["joined"] == 2
    assert report["triangles"] <= 2 * alone["triangles"]   # (the whole domain refined: 1974 at 1e-2)
    t = out.corner_position.reshape(-1, 3)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    assert counts.max() <= 2
    ends = out.positions[edges[counts == 1]]
    on_end = (np.abs(ends[..., 2] - 0) < 1e-12).all(1) | (np.abs(ends[..., 2] - 3) < 1e-12).all(1)
    on_seam = (np.abs(ends[..., 0]) < 1e-9).all(1)
    assert (on_end | on_seam).all()                       # closed where the patches meet
    xyz = out.positions[t]
    uv = out.texcoords[out.corner_texcoord.reshape(-1, 3)][..., :2]
    level = np.floor(xyz[..., 2].mean(axis=1)).astype(int)
    knots = np.r_[np.zeros(4), np.ones(4)], np.r_[np.zeros(2), np.ones(2)]
    for s, e_ in enumerate(mesh.freeform.of_kind("surf")):
        grid = mesh.positions[e_.control].reshape(2, 4, 3).transpose(1, 0, 2)
        ref = NdBSpline(knots, grid, (3, 1))
        assert triangle_deviation(ref, uv[level == s], xyz[level == s], n=8) <= tol
