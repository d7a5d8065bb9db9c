"""meshtool tessellate (issue 27): 'con' joins that close whatever the control points' last bits,
and the OBJ 3.0 surface techniques stech cparmb (uniform along the trimming curves, refined inside)
and stech curv (distance and angle)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from meshtool.obj.reader import parse_obj
from meshtool.ops.tessellate import tessellate

DATA = Path(__file__).resolve().parent.parent / "data" / "freeform"
K = 4 / 3   # a cubic Bezier half circle: (0, -1) (K, -1) (K, 1) (0, 1)


def tube(con: bool, eps: float = 1e-9, head: str = "") -> bytes:
    """A tube of two bicubic-by-linear half-cylinder patches; the second one's seam control points
    are eps off the first one's, and with con=True two 'con' statements join both seams."""
    first = [(0, -1), (K, -1), (K, 1), (0, 1)]
    second = [(eps, 1), (-K, 1), (-K, -1), (eps, -1)]
    lines = [f"v {x!r} {y!r} {z!r}" for half in (first, second) for z in (0.0, 1.0)
             for x, y in half]
    text = "\n".join(lines) + "\nvp 0 0\nvp 0 1\nvp 1 0\nvp 1 1\n" + head
    text += "cstype bezier\ndeg 1\ncurv2 1 2\nparm u 0 1\nend\ncurv2 3 4\nparm u 0 1\nend\n"
    text += "deg 3 1\n" + "".join(f"surf 0 1 0 1 {' '.join(str(8 * k + i) for i in range(1, 9))}\n"
                                  "parm u 0 1\nparm v 0 1\nend\n" for k in (0, 1))
    if con:   # first's u = 0 side meets second's u = 1 side, first's u = 1 second's u = 0
        text += "con 1 0 1 1 2 0 1 2\ncon 1 0 1 2 2 0 1 1\n"
    return text.encode()


def open_edges(out):
    t = out.corner_position.reshape(-1, 3)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    assert counts.max() <= 2
    return edges[counts == 1]


def only_ends_open(out) -> bool:
    """Whether every open edge lies on one of the tube's end circles (z = 0 or z = 1)."""
    z = out.positions[open_edges(out)][..., 2]
    return bool((np.isin(z, [0.0, 1.0]) & (z[:, :1] == z[:, 1:])).all())


@pytest.mark.parametrize("mode", [{"steps": 4}, {"tolerance": 1e-3}])
def test_con_joins_close_patches_whose_seams_differ_in_the_last_bits(mode):
    mesh = parse_obj(tube(con=True))
    seam = mesh.positions[[0, 4]], mesh.positions[[11, 15]]
    assert not np.array_equal(*seam) and np.abs(seam[0] - seam[1]).max() == 1e-9
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, report = tessellate(mesh, **mode)
    assert report["joined"] == 2
    assert only_ends_open(out)                     # open only at the two ends: closed at the seams
    ends = out.positions[np.unique(open_edges(out))]
    assert len(ends) == 2 * len(np.unique(ends[:, :2].round(12), axis=0))   # same points at z=0, 1
    # and outward, as both patches are: Su x Sv points away from the axis
    n, p = out.normals[out.corner_normal], out.positions[out.corner_position]
    assert (np.einsum("nk,nk->n", n[:, :2], p[:, :2]) > 0).all()
    # without the con statements the seams stay open (their control points are not equal)
    apart, _ = tessellate(parse_obj(tube(con=False)), **mode)
    assert not only_ends_open(apart)


def test_con_on_a_trimming_curve():
    """A trimmed surface joined along its trim loop's curve to an untrimmed one: the trim curve's
    samples are the join's."""
    text = tube(con=True).replace(b"deg 3 1\nsurf 0 1 0 1 1 2 3 4 5 6 7 8\nparm u 0 1\nparm v 0 1\n",
                                  b"deg 3 1\nsurf 0 1 0 1 1 2 3 4 5 6 7 8\nparm u 0 1\nparm v 0 1\n"
                                  b"trim 0 1 1 0 1 3 1 0 2 1 0 4\n")
    text = text.replace(b"curv2 3 4\nparm u 0 1\nend\n", b"curv2 3 4\nparm u 0 1\nend\n"
                        b"curv2 2 4\nparm u 0 1\nend\ncurv2 1 3\nparm u 0 1\nend\n")
    mesh = parse_obj(text)
    out, report = tessellate(mesh, tolerance=1e-3)
    assert report["joined"] == 2 and report["trimmed"] == 1
    assert only_ends_open(out)


def test_a_con_off_the_boundary_is_not_made_and_says_so():
    # curv2 1 (in both joins) across the middle of the parameter square
    text = tube(con=True).replace(b"vp 0 0\nvp 0 1\n", b"vp 0.5 0\nvp 0.5 1\n")
    with pytest.warns(Warning, match=r"2 'con' join\(s\) not made \(con 1 first\): a curve is "
                                     r"neither a side of its surface's parameter rectangle"):
        _, report = tessellate(parse_obj(text), steps=2)
    assert report["joined"] == 0


def test_stech_cparmb_samples_the_trimming_curves_evenly():
    data = (DATA / "trimmed_surface.obj").read_bytes().replace(
        b"cstype bspline\ndeg 3 3", b"cstype bspline\ndeg 3 3\nstech cparmb 2")
    out, report = tessellate(parse_obj(data), tolerance=1.0)
    assert report["grids"] == [] and report["trimmed"] == 1
    boundary = out.texcoords[out.corner_texcoord][np.isin(out.corner_position,
                                                          np.unique(open_edges(out)))]
    uv = out.texcoords[out.corner_texcoord.reshape(-1, 3)]
    # the spacing of cparma 2 2 on this surface (2 knot spans of 0.5 a direction, degree 3):
    # 0.5 / (2 x 3); every edge within it, also along the loops
    edges = np.abs(uv[:, [1, 2, 0]] - uv)
    assert edges.max() <= 0.5 / 6 + 1e-12
    # the square loop (4 linear pieces of length 1): 2 x 1 intervals a piece, 6 more a piece for
    # the spacing: 12 a side; the circle (4 quadratic spans): 2 x 2 a span, twice for the spacing
    assert len(open_edges(out)) == 4 * 12 + 4 * 4 * 2
    hole = np.linalg.norm(boundary - 0.5, axis=1)
    assert np.isclose(hole[hole < 0.4], 0.25, atol=1e-12).all()   # the hole's points on its circle


def test_stech_curv_uses_its_angle():
    """stech curv maxdist maxangle: the normals at a grid cell's corners are at most maxangle apart
    (a large maxdist alone would leave the half cylinder coarse)."""
    def turn(head):
        out, report = tessellate(parse_obj(tube(con=False, head=head)), steps=1)
        nu, _ = report["grids"][0]
        return nu, out

    coarse, _ = turn("stech curv 10 180\n")
    fine, out = turn("stech curv 10 10\n")
    assert coarse <= 2 and fine >= 18                    # the half circle turns 180 degrees
    n = out.normals[out.corner_normal].reshape(-1, 3, 3)
    cos = np.einsum("tik,tjk->tij", n, n).min(axis=(1, 2))
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() <= 10 + 1e-9


def test_a_con_curve_a_few_ulps_off_its_side_still_joins():
    text = tube(con=True).replace(b"vp 1 0\nvp 1 1\n", b"vp 1.0000000000000002 0\nvp 0.9999999999999999 1\n")
    out, report = tessellate(parse_obj(text), steps=3)
    assert report["joined"] == 2
    assert only_ends_open(out)


def test_a_loop_outside_the_parameter_range_is_an_input_error():
    from meshtool.errors import InputError

    data = (DATA / "trimmed_surface.obj").read_bytes().replace(b"vp 0.5 0.25 1", b"vp 0.5 5.25 1")
    with pytest.raises(InputError, match=r"'surf' \(line \d+\): its 'hole' loop leaves the "
                                         r"parameter range 0.0..1.0 x 0.0..1.0 \(at u "):
        tessellate(parse_obj(data), steps=2)


def barrel(con: bool, bulge: float = 1.4) -> bytes:
    """tube() made bicubic: its half circles grow to `bulge` times the radius between the ends
    (both directions curved, the seams too)."""
    text = tube(con).decode()
    rows = text.split("\n")[:16]
    out = []
    for half in (rows[:8], rows[8:]):
        for k, z in enumerate((0.0, 1 / 3, 2 / 3, 1.0)):
            scale = 1.0 if k in (0, 3) else bulge
            for line in half[:4]:   # the z = 0 half circle, scaled
                _, x, y, _ = line.split()
                out.append(f"v {float(x) * scale!r} {float(y) * scale!r} {z!r}")
    text = "\n".join(out + text.split("\n")[16:]).replace("deg 3 1\n", "deg 3 3\n")
    return text.replace("surf 0 1 0 1 1 2 3 4 5 6 7 8\n", "surf 0 1 0 1 "
                        + " ".join(map(str, range(1, 17))) + "\n").replace(
        "surf 0 1 0 1 9 10 11 12 13 14 15 16\n", "surf 0 1 0 1 "
        + " ".join(map(str, range(17, 33))) + "\n").encode()


def references(mesh):
    """scipy's NdBSpline of each patch (Bezier: clamped knots), by the patches' x side."""
    from scipy.interpolate import NdBSpline
    refs = []
    for e in (x for x in mesh.freeform.elements if x.kind == "surf"):
        p, q = e.attributes.degree
        ku, kv = (np.r_[np.zeros(d + 1), np.ones(d + 1)] for d in (p, q))
        grid = mesh.positions[e.control].reshape(q + 1, p + 1, 3).transpose(1, 0, 2)
        refs.append(NdBSpline((ku, kv), grid, (p, q)))
    return refs


def _best_grid(ref, tol) -> int:
    """The fewest triangles of a uniform nu x nv grid of a patch that meets tol (measured as
    test_tessellate's 2x test does), by the smallest nu for each nv (bisection: a finer grid
    deviates less)."""
    from test_tessellate import grid_triangles, triangle_deviation

    def least_nu(nv):
        lo, hi = 0, 1
        while triangle_deviation(ref, *grid_triangles(ref, hi, nv), n=4) > tol:
            lo, hi = hi, 2 * hi
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if triangle_deviation(ref, *grid_triangles(ref, mid, nv), n=4) <= tol:
                hi = mid
            else:
                lo = mid
        return hi

    floor = least_nu(64)   # no grid with fewer u intervals meets tol, whatever its nv
    best, nv = math.inf, 1
    while 2 * floor * nv < best:
        best = min(best, 2 * least_nu(nv) * nv)
        nv += 1
    return best


@pytest.mark.parametrize("make", [tube, barrel])
def test_con_joined_patches_stay_on_their_grids(make):
    """A surface joined by 'con' along its sides is tessellated on the grid it has without the
    join, the join's points stitched to it: the tolerance kept (measured densely), no cracks,
    outward and counter-clockwise in (u, v) as the grid's triangles, and (the tube) at most 2x the
    triangles of the best uniform grids that meet the tolerance."""
    from test_tessellate import triangle_deviation

    tol = 1e-3
    mesh = parse_obj(make(con=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, report = tessellate(mesh, tolerance=tol)
    alone, alone_report = tessellate(parse_obj(make(con=False)), tolerance=tol)
    assert report["joined"] == 2 and report["grids"] == alone_report["grids"]   # the same grids
    assert only_ends_open(out) and not only_ends_open(alone)
    assert report["triangles"] <= 1.1 * alone_report["triangles"]   # the strips add few
    tri = out.corner_position.reshape(-1, 3)
    xyz = out.positions[tri]
    uv = out.texcoords[out.corner_texcoord.reshape(-1, 3)][..., :2]   # no vt: T = (u, v)
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    assert (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0).all()
    n, p = out.normals[out.corner_normal], out.positions[out.corner_position]
    assert (np.einsum("nk,nk->n", n[:, :2], p[:, :2]) > 0).all()
    refs = references(mesh)
    second = xyz[..., 0].mean(axis=1) < 0   # the second patch is the x <= 0 half
    for ref, mine in zip(refs, (~second, second), strict=True):
        assert triangle_deviation(ref, uv[mine], xyz[mine], n=8) <= tol
    if make is tube:
        best = sum(_best_grid(ref, tol) for ref in refs)
        assert report["triangles"] <= 2 * best, (report["triangles"], best)


@pytest.mark.parametrize("joined", [(1,), (0, 3), (0, 2), (0, 1, 2, 3)])
def test_stitched_grid_tiles_the_rectangle(joined):
    """Joined sides (corners shared by two of them too) zipped to a 4 x 3 grid: counter-clockwise
    triangles that tile the parameter square, every edge used at most twice, and open only along
    the boundary rows (the joins' and the grid's own)."""
    from meshtool.ops.tessellate.stitch import stitched_grid

    us, vs = np.linspace(0, 1, 5), np.linspace(0, 1, 4)
    points = [np.column_stack([np.tile(us, len(vs)), np.repeat(vs, len(us))])]
    along = {0: np.linspace(0, 1, 7), 1: np.array([0, 0.1, 0.5, 1]), 2: np.array([0, 0.3, 1]),
             3: np.linspace(0, 1, 3)}
    index: dict = {}
    chains = {}
    for side in joined:
        c = along[side]
        uv = {0: (c, 0 * c), 1: (1 + 0 * c, c), 2: (c, 1 + 0 * c), 3: (0 * c, c)}[side]
        chains[side] = (c, np.array([index.setdefault(p, 20 + len(index)) for p in zip(*uv, strict=True)]))
    points.append(np.array(list(index)))
    uv = np.concatenate(points)[stitched_grid(us, vs, chains)]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    assert (area > 0).all() and abs(area.sum() - 1.0) < 1e-12
    tri = stitched_grid(us, vs, chains)
    edges, counts = np.unique(np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]],
                                                      tri[:, [2, 0]]]), axis=1),
                              axis=0, return_counts=True)
    assert counts.max() == 2
    own = {0: 4, 1: 3, 2: 4, 3: 3}   # the grid's intervals along each side
    assert (counts == 1).sum() == sum(len(along[k]) - 1 if k in joined else own[k] for k in own)
