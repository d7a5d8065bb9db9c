"""uv-check: crafted UV defects, each detected exactly; the CLI's JSON, text and exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import run_meshtool

import meshtool
from meshtool.cli import main
from meshtool.mesh import Mesh
from meshtool.ops.uv import CHECKS, analyze_uv, uv_check
from meshtool.ops.uv import overlap as uv_overlap
from meshtool.refs.uv import brute_force_overlaps, crosscheck_uv

N = 8  # grid quads per side
F_GRID = 2 * N * N


def grid(n=N, origin=(0.1, 0.1), size=(0.8, 0.8), z=0.0):
    """A planar n x n grid of triangle pairs: positions (V, 3) in [0, 1]^2 at height z, UVs
    origin + size * (x, y), triangles (2 n^2, 3) counter-clockwise; quad (r, c) owns triangles
    2 (r n + c) (lower: a b e) and 2 (r n + c) + 1 (upper: a e d)."""
    x, y = np.meshgrid(np.arange(n + 1) / n, np.arange(n + 1) / n, indexing="xy")
    xy = np.stack([x.ravel(), y.ravel()], axis=1)
    positions = np.column_stack([xy, np.full(len(xy), z)])
    uv = np.asarray(origin) + np.asarray(size) * xy
    tris = []
    for r in range(n):
        for c in range(n):
            a = r * (n + 1) + c
            b, d = a + 1, a + n + 1
            e = d + 1
            tris += [[a, b, e], [a, e, d]]
    return positions, uv, np.array(tris)


def assemble(*parts, face_texcoords=None):
    """One mesh from several (positions, uv, triangles) parts; texcoord index = position index
    unless face_texcoords is given (then uv is the texcoord table of all parts concatenated)."""
    positions, uvs, tris, offset = [], [], [], 0
    for p, uv, t in parts:
        positions.append(p)
        uvs.append(uv)
        tris.append(t + offset)
        offset += len(p)
    positions, uvs, tris = np.concatenate(positions), np.concatenate(uvs), np.concatenate(tris)
    return Mesh.from_polygons(positions, tris, texcoords=uvs,
                              face_texcoords=tris if face_texcoords is None else face_texcoords)


def checks(mesh, **options):
    return uv_check(mesh, **options)["checks"]


# ------------------------------------------------------------------------------------ clean
def test_clean_mesh_passes_everything():
    mesh = assemble(grid())
    report = uv_check(mesh, resolution=1024)
    assert report["ok"] is True
    assert report["faces"] == F_GRID
    c = report["checks"]
    assert set(c) == set(CHECKS)
    for name in ("missing", "out_of_range", "degenerate", "flipped", "overlap"):
        assert c[name]["ok"] and c[name]["count"] == 0, name
    assert c["overlap"]["area"] == 0.0 and c["overlap"]["pairs"] == []
    assert c["seams"]["count"] == 0 and c["seams"]["length_3d"] == 0.0
    assert c["islands"]["count"] == 1
    assert c["islands"]["coverage"] == pytest.approx(0.64, abs=1e-12)
    assert c["stretch"]["max"] == pytest.approx(1.0, abs=1e-9)
    assert c["stretch"]["angle"]["max"] == pytest.approx(1.0, abs=1e-9)
    assert c["padding"]["min_gap_px"] is None  # one island: no gap
    assert c["padding"]["texel_density"]["min"] == pytest.approx(0.8 * 1024)


# ------------------------------------------------------------------------------------ flipped
FLIP_QUADS = [(1, 1), (1, 5), (5, 2), (4, 6), (6, 4)]


def flipped_grid(quads):
    """Fold the upper triangle of each quad over the quad's diagonal: its corner d moves onto
    the UV of corner b (a new texcoord with those coordinates), so it stays attached to its island
    along the diagonal but its UV winding is reversed."""
    p, uv, t = grid()
    ft = t.copy()
    uv = list(uv)
    flipped = []
    for r, c in quads:
        upper = 2 * (r * N + c) + 1
        a, e, d = t[upper]
        b = a + 1
        uv.append(uv[b].copy())
        ft[upper, 2] = len(uv) - 1
        flipped.append(upper)
    return Mesh.from_polygons(p, t, texcoords=np.array(uv), face_texcoords=ft), flipped


def test_mirrored_faces_are_flipped_exactly():
    mesh, flipped = flipped_grid(FLIP_QUADS)
    c = checks(mesh)
    k = len(FLIP_QUADS)
    assert c["flipped"]["count"] == k
    assert c["flipped"]["faces"] == sorted(flipped)
    assert c["flipped"]["mirrored_islands"] == 0
    assert c["islands"]["count"] == 1
    # each folded triangle lies exactly on its quad's other triangle
    assert c["overlap"]["pairs"] == [[f - 1, f] for f in sorted(flipped)]
    assert c["overlap"]["area"] == pytest.approx(k * 0.5 * 0.1 * 0.1, rel=1e-12)
    # its two other edges became seams of equal UV length (1/8 long in 3D each)
    assert c["seams"]["count"] == 2 * k
    assert c["seams"]["length_3d"] == pytest.approx(2 * k / N, rel=1e-12)
    assert c["seams"]["mismatched"] == 0
    assert c["degenerate"]["count"] == 0


def test_mirrored_island_is_reported_as_mirrored_not_flipped():
    a = grid(origin=(0.05, 0.1), size=(0.4, 0.8))
    p, uv, t = grid(origin=(0.55, 0.1), size=(0.4, 0.8), z=2.0)
    uv = uv.copy()
    uv[:, 0] = 1.5 - uv[:, 0]  # mirror in u, staying inside [0.55, 0.95]
    mesh = assemble(a, (p, uv, t))
    report = uv_check(mesh)
    c = report["checks"]
    assert c["flipped"]["count"] == 0
    assert c["flipped"]["mirrored_islands"] == 1
    assert c["flipped"]["mirrored_faces"] == F_GRID
    assert c["islands"]["count"] == 2 and c["islands"]["mirrored"] == 1
    assert c["overlap"]["count"] == 0
    assert report["ok"] is True


# ------------------------------------------------------------------------------------ overlap
def test_duplicated_island_overlaps_face_by_face():
    mesh = assemble(grid(), grid(z=3.0))  # the same UVs, a separate 3D copy
    report = uv_check(mesh, resolution=512, max_listed=1000)
    c = report["checks"]
    assert c["overlap"]["count"] == F_GRID
    assert c["overlap"]["pairs"] == [[i, i + F_GRID] for i in range(F_GRID)]
    assert c["overlap"]["area"] == pytest.approx(0.64, rel=1e-12)
    assert c["overlap"]["between_islands"] == F_GRID and c["overlap"]["within_island"] == 0
    assert c["islands"]["count"] == 2
    assert c["islands"]["coverage"] == pytest.approx(0.64, rel=1e-12)  # 1.28 minus the overlap
    assert c["padding"]["min_gap_px"] == 0.0 and not c["padding"]["ok"]
    assert c["flipped"]["count"] == 0
    assert not report["ok"]


def test_islands_touching_along_an_edge_do_not_overlap():
    left = grid(origin=(0.1, 0.1), size=(0.4, 0.8))
    right = grid(origin=(0.5, 0.1), size=(0.4, 0.8), z=1.0)  # shares the UV line u = 0.5
    c = checks(assemble(left, right), resolution=1024)
    assert c["overlap"]["count"] == 0
    assert c["padding"]["min_gap_px"] == 0.0  # touching: no gap at all


def test_concave_polygon_is_triangulated_in_uv():
    # an L-shaped hexagon and a square: first touching the L's notch, then pushed into the L
    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    square = np.array([[1, 1], [2, 1], [2, 2], [1, 2]], float)

    def mesh_with(square_uv):
        uv = 0.1 + 0.4 * np.concatenate([ell, square_uv])
        pos = np.column_stack([np.concatenate([ell, square_uv]), np.r_[np.zeros(6), np.ones(4)]])
        return Mesh.from_polygons(pos, [list(range(6)), [6, 7, 8, 9]], texcoords=uv)

    c = checks(mesh_with(square))
    assert c["overlap"]["count"] == 0 and c["flipped"]["count"] == 0
    c = checks(mesh_with(square - 0.5))
    assert c["overlap"]["pairs"] == [[0, 1]]
    assert c["overlap"]["area"] == pytest.approx(0.75 * 0.16, rel=1e-12)


def test_overlap_matches_exact_brute_force_on_random_triangles():
    rng = np.random.default_rng(7)
    centres = rng.random((300, 1, 2))
    tri = centres + 0.06 * rng.standard_normal((300, 3, 2))
    tri[10:20] = tri[0:10]  # exact duplicates
    face = np.arange(300) // 3  # some triangles share a face: never compared
    ti, tj, area, _, _ = uv_overlap.overlapping_triangles(tri, face)
    reference = brute_force_overlaps(tri, face)
    assert set(zip(ti.tolist(), tj.tolist(), strict=True)) == set(reference)
    for i, j, a in zip(ti, tj, area, strict=True):
        assert a == pytest.approx(reference[(i, j)], rel=1e-9, abs=1e-15)


def test_native_and_numpy_candidate_search_agree():
    rng = np.random.default_rng(3)
    tri = rng.random((2000, 1, 2)) + 0.02 * rng.standard_normal((2000, 3, 2))  # both windings
    tri[:3] *= 30.0  # boxes too big for the grid
    tri[5] = tri[5, 0]  # no area: never a candidate
    area = uv_overlap.signed_areas(tri)
    group = np.arange(2000) // 2
    native = uv_overlap.candidate_pairs(tri, group, area, backend="native")
    numpy_ = uv_overlap.candidate_pairs(tri, group, area, backend="numpy")
    as_set = lambda pairs: set(zip(pairs[0].tolist(), pairs[1].tolist(), strict=True))  # noqa: E731
    assert len(native[0]) == len(as_set(native)) > 0
    assert as_set(native) == as_set(numpy_)
    assert 5 not in set(native[0].tolist()) | set(native[1].tolist())
    # far outliers make the grid sparse: the sorted-entries kernel path, same pairs
    tri[7] += 1e9
    area = uv_overlap.signed_areas(tri)
    assert as_set(uv_overlap.candidate_pairs(tri, group, area)) == \
        as_set(uv_overlap.candidate_pairs(tri, group, area, backend="numpy"))


# ------------------------------------------------------------------------------------ range
def test_island_shifted_out_of_range():
    a = grid(origin=(0.05, 0.1), size=(0.4, 0.8))
    b = grid(origin=(1.55, 0.1), size=(0.4, 0.8), z=1.0)
    c = checks(assemble(a, b), max_listed=1000)
    assert c["out_of_range"]["count"] == F_GRID
    assert c["out_of_range"]["faces"] == list(range(F_GRID, 2 * F_GRID))
    assert c["out_of_range"]["bounds"] == [[0.05, 0.1], [pytest.approx(1.95), pytest.approx(0.9)]]
    udim = checks(assemble(a, b), udim=True)["out_of_range"]
    assert udim["count"] == 0 and udim["tiles"] == [1001, 1002]


def test_udim_counts_faces_straddling_a_tile():
    a = grid(origin=(0.05, 0.1), size=(0.4, 0.8))
    b = grid(origin=(0.825, 0.1), size=(0.4, 0.8), z=1.0)  # u = 1 falls inside quad column 3
    plain = checks(assemble(a, b))["out_of_range"]
    assert plain["count"] == 5 * 2 * N  # columns 3..7 of b reach past u = 1
    udim = checks(assemble(a, b), udim=True)["out_of_range"]
    assert udim["count"] == 2 * N and udim["straddling"] == 2 * N
    assert udim["faces"] == sorted(F_GRID + 2 * (r * N + 3) + k for r in range(N) for k in (0, 1))


# ------------------------------------------------------------------------------------ degenerate
def test_collapsed_face_is_degenerate():
    p, uv, t = grid()
    ft = t.copy()
    ft[37] = ft[37, 0]  # every corner on one texcoord
    c = checks(Mesh.from_polygons(p, t, texcoords=uv, face_texcoords=ft))
    assert c["degenerate"]["count"] == 1 and c["degenerate"]["faces"] == [37]
    assert c["flipped"]["count"] == 0 and c["overlap"]["count"] == 0
    assert c["islands"]["count"] == 1  # still attached to its island through corner 0
    # left out of the stretch figures, but its island lost that face's UV area: the island scale
    # is 0.8 sqrt(127/128), so every other face is stretched by sqrt(128/127)
    assert c["stretch"]["max"] == pytest.approx(np.sqrt(128 / 127), rel=1e-12)
    assert c["stretch"]["p95"] == pytest.approx(np.sqrt(128 / 127), rel=1e-12)


def test_collinear_face_is_degenerate_but_tiny_island_scale_is_not():
    p, uv, t = grid()
    ft = t.copy()
    a, b = ft[12, 0], ft[12, 1]
    uv = np.vstack([uv, 0.5 * (uv[a] + uv[b])])  # third corner on the first edge's midpoint
    ft[12, 2] = len(uv) - 1
    c = checks(Mesh.from_polygons(p, t, texcoords=uv, face_texcoords=ft))
    assert c["degenerate"]["faces"] == [12]
    # a whole island scaled down 100x is small, not degenerate: the tolerance is per island ...
    big = grid(origin=(0.1, 0.1), size=(0.3, 0.3))
    small = grid(origin=(0.5, 0.5), size=(3e-3, 3e-3))
    c = checks(assemble(big, (small[0] + [0, 0, 5], *small[1:])))
    assert c["degenerate"]["count"] == 0 and c["islands"]["count"] == 2
    # ... unless the island itself has collapsed (area ratio below the tolerance x the mesh's)
    gone = grid(origin=(0.5, 0.5), size=(3e-5, 3e-5))
    c = checks(assemble(big, (gone[0] + [0, 0, 5], *gone[1:])), max_listed=1000)
    assert c["degenerate"]["faces"] == list(range(F_GRID, 2 * F_GRID))


# ------------------------------------------------------------------------------------ padding
@pytest.mark.parametrize("gap_px, ok", [(2.0, False), (8.0, True)])
def test_padding_between_islands(gap_px, ok):
    res = 1024
    g = gap_px / res
    a = grid(origin=(0.1, 0.1), size=(0.35, 0.35))
    b = grid(origin=(0.45 + g, 0.1), size=(0.35, 0.35), z=1.0)
    pad = checks(assemble(a, b), resolution=res, padding=4)["padding"]
    assert pad["min_gap_px"] == pytest.approx(gap_px, rel=1e-9)
    assert pad["ok"] is ok
    assert pad["count"] == (0 if ok else 1) and pad["islands"] == ([] if ok else [[0, 1]])
    assert pad["texel_density"]["min"] == pytest.approx(0.35 * res)
    assert pad["texel_density"]["spread"] == pytest.approx(1.0)
    # a looser requirement passes the same layout
    assert checks(assemble(a, b), resolution=res, padding=1)["padding"]["ok"]


# ------------------------------------------------------------------------------------ seams
def cylinder(m=12, h=3, dz=0.5):
    """An open cylinder of h x m quads with one UV seam (texcoord column m repeats column 0)."""
    ang = 2 * np.pi * np.arange(m) / m
    pos = np.array([[np.cos(a), np.sin(a), r * dz] for r in range(h + 1) for a in ang])
    uv = np.array([[j / m, r / (h + 1)] for r in range(h + 1) for j in range(m + 1)])
    faces, ftex = [], []
    for r in range(h):
        for j in range(m):
            faces.append([r * m + j, r * m + (j + 1) % m, (r + 1) * m + (j + 1) % m, (r + 1) * m + j])
            w = m + 1
            ftex.append([r * w + j, r * w + j + 1, (r + 1) * w + j + 1, (r + 1) * w + j])
    return pos, uv, np.array(faces), np.array(ftex)


def test_seams_counted_with_exact_3d_length():
    pos, uv, faces, ftex = cylinder()
    c = checks(Mesh.from_polygons(pos, faces, texcoords=uv, face_texcoords=ftex))
    assert c["seams"]["count"] == 3
    assert c["seams"]["length_3d"] == pytest.approx(1.5, rel=1e-12)
    assert c["seams"]["mismatched"] == 0 and c["seams"]["ok"]
    assert c["islands"]["count"] == 1
    assert c["seams"]["mismatched_edges"] == []
    # squash the seam column's v: the texture now jumps along all 3 seam edges
    uv = uv.copy()
    uv[12::13, 1] *= 0.5
    report = uv_check(Mesh.from_polygons(pos, faces, texcoords=uv, face_texcoords=ftex))
    s = report["checks"]["seams"]
    assert s["mismatched"] == 3 and not s["ok"] and s["severity"] == "warning"
    assert s["mismatched_edges"] == [[0, 12], [12, 24], [24, 36]]
    failing = uv_check(Mesh.from_polygons(pos, faces, texcoords=uv, face_texcoords=ftex), fail=["seams"],
                       max_stretch=100)
    assert failing["checks"]["seams"]["severity"] == "error" and not failing["ok"]


# ------------------------------------------------------------------------------------ stretch
def test_anisotropic_map_stretch_values():
    mesh = assemble(grid(size=(0.8, 0.2)))
    st = checks(mesh)["stretch"]
    # island scale sqrt(0.16) = 0.4: u stretched 2x, v squashed 2x
    assert st["max"] == pytest.approx(2.0, rel=1e-12) and st["p95"] == pytest.approx(2.0, rel=1e-12)
    assert st["angle"]["max"] == pytest.approx(4.0, rel=1e-12)
    assert st["area"]["max"] == pytest.approx(1.0, rel=1e-12)
    assert st["ok"] and st["count"] == 0
    strict = checks(mesh, max_stretch=1.5)["stretch"]
    assert strict["count"] == F_GRID and not strict["ok"]


# ------------------------------------------------------------------------------------ missing
def test_missing_and_partial_texcoords():
    mesh = assemble(grid())
    mesh.corner_texcoord[:15] = -1  # faces 0..4 have none
    mesh.corner_texcoord[16] = -1   # face 5 has some
    c = checks(mesh)
    assert c["missing"]["count"] == 6 and c["missing"]["partial"] == 1
    assert c["missing"]["faces"] == [0, 1, 2, 3, 4, 5]
    assert c["overlap"]["count"] == 0 and c["flipped"]["count"] == 0
    no_uv = Mesh.from_triangles(*grid()[::2])
    report = uv_check(no_uv)
    assert report["checks"]["missing"]["count"] == F_GRID and not report["ok"]
    assert report["checks"]["islands"]["count"] == 0


def test_unknown_check_name_is_an_error():
    with pytest.raises(ValueError, match="unknown check"):
        uv_check(assemble(grid()), warn=["nope"])


@pytest.mark.parametrize("options, message", [
    ({"warn": ["nope"]}, "unknown check name(s) in warn: nope"),
    ({"fail": "stretchy"}, "unknown check name(s) in fail: stretchy"),
    ({"colour": 1}, "unknown uv_check option(s): colour"),
    ({"resolution": 0}, "resolution must be positive"),
    ({"resolution": -512}, "resolution must be positive"),
])
def test_bad_option_values_are_usage_errors(options, message):
    from meshtool.errors import UsageError

    with pytest.raises(UsageError) as info:
        uv_check(assemble(grid()), **options)
    assert str(info.value).startswith(message) and isinstance(info.value, ValueError)
    assert info.value.exit_code == 2


def test_registry_drives_report_and_lint_severities():
    from meshtool.ops.lint import rules_uv  # noqa: F401  (registers the UV rules)
    from meshtool.ops.lint.model import REGISTRY as RULES
    from meshtool.ops.uv import DEFAULT_WARN, REGISTRY

    assert CHECKS == tuple(REGISTRY) == ("missing", "out_of_range", "degenerate", "flipped", "overlap",
                                         "seams", "islands", "stretch", "padding")
    assert DEFAULT_WARN == ("seams", "islands")
    report = uv_check(assemble(grid()), resolution=256)
    assert list(report["checks"]) == list(CHECKS)
    assert [c["severity"] for c in report["checks"].values()] == [REGISTRY[n].severity for n in CHECKS]
    assert list(uv_check(assemble(grid()))["checks"]) == list(CHECKS[:-1])  # padding needs a resolution
    # lint's UV001..UV009 are the checks in registry order, with the registry's severities
    assert [RULES[f"UV00{i}"].severity for i in range(1, 10)] == [REGISTRY[n].severity for n in CHECKS]
    assert RULES["UV006"].name == "uv-seam-mismatch" and RULES["UV006"].severity == "warning"


def test_crosscheck_window_reads_the_analysis_pairs(monkeypatch):
    import meshtool.refs.uv as refs_uv

    mesh, _ = flipped_grid(FLIP_QUADS)
    analysis = analyze_uv(mesh)
    k = len(analysis.tri_face)
    monkeypatch.setattr(refs_uv, "BRUTE_FORCE_LIMIT", 40)   # force the window path
    rows = {r["what"]: r for r in crosscheck_uv(mesh, analysis)}
    pairs = rows["overlapping triangle pairs"]
    assert pairs["ok"] and pairs["note"].startswith(f"window of 40 of {k} triangles")
    assert rows["overlap area"]["ok"] and "reported overlap (face pairs, area)" not in rows
    # the window's pairs, read from the analysis, are what meshtool's search finds on the window alone
    tri_uv = analysis.corner_uv[analysis.tri_corner]
    subset, _ = refs_uv.brute_force_subset(tri_uv, analysis.overlap_tri_pairs)
    ours, _ = refs_uv.pairs_within(subset, k, analysis.overlap_tri_pairs, analysis.overlap_tri_area)
    ti, tj, area, _, _ = uv_overlap.overlapping_triangles(tri_uv[subset], analysis.tri_face[subset])
    assert ours == dict(zip(zip(ti.tolist(), tj.tolist(), strict=True), area.tolist(), strict=True))
    assert len(ours) >= 1


def test_crosscheck_agrees_on_defects():
    mesh, _ = flipped_grid(FLIP_QUADS)
    p, uv, t = grid(z=4.0)
    ft = t.copy()
    ft[3] = ft[3, 0]
    # the folded grid plus a stacked 3D copy of it with one collapsed face
    nv, nt = len(mesh.positions), len(mesh.texcoords)
    both = Mesh.from_polygons(np.vstack([mesh.positions, p]),
                              np.vstack([mesh.corner_position.reshape(-1, 3), t + nv]),
                              texcoords=np.vstack([mesh.texcoords, uv]),
                              face_texcoords=np.vstack([mesh.corner_texcoord.reshape(-1, 3), ft + nt]))
    analysis = analyze_uv(both)
    results = crosscheck_uv(both, analysis)
    assert all(r["ok"] for r in results), results
    assert analysis.report["checks"]["degenerate"]["count"] == 1
    assert analysis.report["checks"]["overlap"]["count"] > len(FLIP_QUADS)  # the stacked copy too


# ------------------------------------------------------------------------------------ CLI
@pytest.fixture
def files(tmp_path):
    clean = tmp_path / "clean.obj"
    meshtool.write_obj(assemble(grid()), clean)
    bad = tmp_path / "flipped.obj"
    meshtool.write_obj(flipped_grid(FLIP_QUADS)[0], bad)
    return clean, bad


def invoke(*args):
    return CliRunner().invoke(main, ["uv-check", *map(str, args)])


def test_cli_json_keys_and_exit_codes(files):
    clean, bad = files
    r = invoke(clean, "--json")
    assert r.exit_code == 0, r.output
    obj = json.loads(r.output)
    assert set(obj) == {"path", "faces", "ok", "checks"}
    assert obj["path"] == str(clean) and obj["faces"] == F_GRID and obj["ok"] is True
    assert set(obj["checks"]) == set(CHECKS) - {"padding"}
    for check in obj["checks"].values():
        assert {"ok", "count", "severity"} <= set(check)
    assert {"area", "pairs"} <= set(obj["checks"]["overlap"])

    r = invoke(clean, bad, "--json", "--resolution", "256")
    assert r.exit_code == 1
    both = json.loads(r.output)
    assert [o["ok"] for o in both] == [True, False]
    assert "min_gap_px" in both[0]["checks"]["padding"]
    assert both[1]["checks"]["flipped"]["count"] == len(FLIP_QUADS)

    assert invoke(bad, "--warn", "flipped,overlap").exit_code == 0
    assert invoke(clean, "--fail", "bogus").exit_code == 2


def test_cli_text_summary(files):
    clean, bad = files
    r = invoke(bad)
    assert r.exit_code == 1
    lines = r.output.splitlines()
    assert lines[0] == f"{bad}: {F_GRID} faces, 1 island: FAIL"
    assert any(line.split()[:3] == ["flipped", "FAIL", str(len(FLIP_QUADS))] for line in lines)
    assert any(line.split()[:2] == ["seams", "ok"] for line in lines)


def test_cli_unreadable_input_exits_3(tmp_path, files):
    broken = tmp_path / "broken.obj"
    broken.write_bytes(b"v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    rc, out, err = run_meshtool("uv-check", files[0], broken, "--json")
    assert rc == 3
    assert "meshtool: error:" in err and "broken.obj" in err and "Traceback" not in err
    reports = json.loads(out)
    assert reports[0]["ok"] is True and "error" in reports[1]


def test_cli_plot_and_crosscheck(tmp_path, files):
    _, bad = files
    png = tmp_path / "uv.png"
    r = CliRunner().invoke(main, ["uv-check", str(bad), "--plot", str(png), "--crosscheck"])
    assert r.exit_code == 1  # the defects; the crosscheck itself agrees
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "crosscheck: flipped faces vs igl.doublearea" in r.output and "FAIL" not in r.output.split("\n")[0]
    assert r.output.count(") ok") >= 4


def test_native_and_numpy_edge_topology_agree():
    from meshtool.ops.uv.topology import uv_edge_topology

    pos, uv, faces, ftex = cylinder()
    meshes = [flipped_grid(FLIP_QUADS)[0], assemble(grid(), grid(z=3.0)),
              Mesh.from_polygons(pos, faces, texcoords=uv, face_texcoords=ftex)]
    rng = np.random.default_rng(5)
    soup = Mesh.from_triangles(rng.integers(0, 4, (30, 3)).astype(float), rng.integers(0, 30, (200, 3)),
                               texcoords=rng.integers(0, 3, (30, 2)) / 2.0)
    soup.corner_texcoord[rng.random(600) < 0.05] = -1  # some faces lose texcoords
    meshes.append(soup)
    # a fan of 100 triangles, 40 of them twice reversed: the centre has more corners and edges than
    # the kernel chains (its hash tables), some wedges split there, seams at the centre
    k = 100
    ring = np.column_stack([np.cos(np.arange(k)), np.sin(np.arange(k)), np.zeros(k)])
    fan = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    fan_uv = fan.copy()
    fan_uv[::7, 0] = k + 1  # another UV at the centre
    meshes.append(Mesh.from_polygons(np.vstack([[0, 0, 0], ring]), np.vstack([fan, fan[:40, ::-1]]),
                                     texcoords=np.vstack([[0.5, 0.5], rng.random((k, 2)), [0.4, 0.4]]),
                                     face_texcoords=np.vstack([fan_uv, fan_uv[:40, ::-1]])))
    for mesh in meshes:
        face = mesh.corner_face()
        has = mesh.corner_texcoord >= 0
        face_uv = np.bincount(face, weights=has, minlength=mesh.n_faces) == mesh.face_degrees()
        args = (mesh, mesh.texcoords[:, :2], face_uv)
        a, b = uv_edge_topology(*args, backend="native"), uv_edge_topology(*args, backend="numpy")
        assert a.n_islands == b.n_islands and len(a.seam_edges) == len(b.seam_edges)
        np.testing.assert_array_equal(a.border_corner, b.border_corner)
        np.testing.assert_array_equal(a.face_island, b.face_island)
        np.testing.assert_array_equal(a.he_corner, b.he_corner)
        np.testing.assert_array_equal(a.he_interior, b.he_interior)
        np.testing.assert_array_equal(a.seam_edges, b.seam_edges)
        np.testing.assert_array_equal(a.seam_he, b.seam_he)
        np.testing.assert_array_equal(a.seam_of, b.seam_of)
        assert a.seam_length == b.seam_length


def test_quad_faces_overlap_per_original_face():
    n = 4
    x, y = np.meshgrid(np.arange(n + 1) / n, np.arange(n + 1) / n, indexing="xy")
    xy = np.stack([x.ravel(), y.ravel()], axis=1)
    quads = np.array([[r * (n + 1) + c, r * (n + 1) + c + 1, (r + 1) * (n + 1) + c + 1, (r + 1) * (n + 1) + c]
                      for r in range(n) for c in range(n)])
    pos = np.column_stack([xy, np.zeros(len(xy))])
    uv = 0.1 + 0.8 * xy
    # the same quads twice (a separate 3D copy), the second shifted by half a quad in u
    shifted = uv + [0.1, 0.0]
    mesh = Mesh.from_polygons(np.vstack([pos, pos + [0, 0, 1]]), np.vstack([quads, quads + len(pos)]),
                              texcoords=np.vstack([uv, shifted]))
    c = checks(mesh, max_listed=1000)
    # each shifted quad covers half of two original quads (one at the right border: half of one)
    expected = sorted([q, n * n + q] for q in range(n * n)) + \
        sorted([q + 1, n * n + q] for q in range(n * n) if (q % n) < n - 1)
    assert c["overlap"]["pairs"] == sorted(expected)
    assert c["overlap"]["area"] == pytest.approx((2 * n - 1) * n * 0.5 * 0.2 * 0.2, rel=1e-12)
    assert c["islands"]["count"] == 2 and c["flipped"]["count"] == 0


def test_plot_with_several_inputs_names_each_file(tmp_path, files):
    clean, bad = files
    r = invoke(clean, bad, "--plot", tmp_path / "uv.png", "-q")
    assert r.exit_code == 1
    assert (tmp_path / "uv-clean.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "uv-flipped.png").read_bytes()[:4] == b"\x89PNG"


def test_unusable_coordinates_are_an_input_error():
    mesh = assemble(grid())
    mesh.texcoords[7] = [np.nan, 0.5]
    with pytest.raises(meshtool.InputError, match=r"texcoords\[7\]"):
        uv_check(mesh)
    mesh = assemble(grid())
    mesh.positions[3, 2] = 1e300
    with pytest.raises(meshtool.InputError, match=r"positions\[3\]"):
        uv_check(mesh)


def test_self_intersecting_uv_polygon_is_reported():
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                    [2, 0, 0], [3, 0, 0], [3, 1, 0], [2, 1, 0]], float)
    # the first quad's UV outline is a bowtie (corners 2 and 3 swapped); the second is a clean square
    uv = np.array([[0.1, 0.1], [0.4, 0.1], [0.1, 0.4], [0.4, 0.4],
                   [0.6, 0.1], [0.9, 0.1], [0.9, 0.4], [0.6, 0.4]])
    c = checks(Mesh.from_polygons(pos, [[0, 1, 2, 3], [4, 5, 6, 7]], texcoords=uv))
    assert c["overlap"]["self_intersecting"] == 1 and c["overlap"]["self_intersecting_faces"] == [0]
    assert c["overlap"]["count"] == 0
