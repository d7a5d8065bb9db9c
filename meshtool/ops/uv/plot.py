"""The --plot image of uv-check: the UV layout with its problems coloured, as PNG bytes.

    render_png(mesh, analysis, title=None, size_px=1000) -> bytes
        mesh      the Mesh that was checked
        analysis  meshtool.ops.uv.UVAnalysis of it (analyze_uv)
        returns   a PNG: every UV face filled (grey; mirrored islands tinted), island borders drawn,
                  faces out of range / stretched / overlapping / flipped in their own colours
                  (later ones win), degenerate faces marked, the unit square (or the UDIM tiles
                  used) outlined, and a legend with the count of each problem.

matplotlib (Agg backend) is imported here only, when a plot is asked for.
"""

from __future__ import annotations

import io

import numpy as np

from ...mesh import Mesh, gather_ranges

# (key, label, face colour); drawn in this order, so later categories paint over earlier ones
_CATEGORIES = (
    ("stretched", "stretched", "#1f77b4"),
    ("out_of_range", "out of range", "#9467bd"),  # with --udim: straddling a tile
    ("overlap", "overlapping", "#ff7f0e"),
    ("flipped", "flipped", "#d62728"),
)
_PLAIN = "#d9d9d9"
_MIRRORED = "#cfe8cf"


def render_png(mesh: Mesh, analysis, title: str | None = None, size_px: int = 1000) -> bytes:
    """PNG bytes of the UV layout of `mesh` with the problems found by `analysis` coloured."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    checks = analysis.report["checks"]
    faces = np.flatnonzero(analysis.face_uv)
    many = len(faces) > 20000

    # a square plot of the UV space, the legend to its right
    fig = Figure(figsize=(1.3 * size_px / 100, size_px / 100), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0.05, 0.06, 0.68, 0.84])
    ax.set_aspect("equal")

    def polys(which):
        if mesh.is_triangle_mesh():
            return analysis.corner_uv.reshape(-1, 3, 2)[which]
        return [analysis.corner_uv[mesh.face_start[f]:mesh.face_start[f + 1]] for f in which]

    handles = _plot_faces(ax, mesh, analysis, faces, polys, many)
    tiles, lo, hi = _extent(mesh, analysis, faces)
    # the plot's extent decides what is too small to see: under ~40 square pixels
    tiny_area = 40.0 * (float(np.max(hi - lo)) * 1.06 / (0.84 * size_px)) ** 2
    handles += _plot_problems(ax, mesh, analysis, polys, tiny_area)
    handles += _plot_borders(ax, mesh, analysis, many)
    _plot_tiles(ax, tiles, checks["out_of_range"]["udim"], lo, hi)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=10, frameon=False,
              borderaxespad=0.0)
    _titles(fig, analysis.report, title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _plot_faces(ax, mesh, analysis, faces, polys, many) -> list:
    """Every UV face filled (mirrored islands tinted); the legend entries for them."""
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    mirrored = np.zeros(mesh.n_faces, dtype=bool)
    neg = np.flatnonzero(analysis.island_sign < 0)
    if len(neg):
        mirrored[faces] = np.isin(analysis.face_island[faces], neg)
    colour = np.where(mirrored[faces], _MIRRORED, _PLAIN)
    edge = "#a0a0a0" if not many else "none"
    ax.add_collection(PolyCollection(polys(faces), facecolors=colour, edgecolors=edge,
                                     linewidths=0.15, zorder=1))
    problem = np.zeros(mesh.n_faces, dtype=bool)
    for m in (*_masks(analysis).values(), analysis.face_degenerate):
        problem |= m
    n_ok = int((analysis.face_uv & ~problem).sum())
    handles = [Patch(facecolor=_PLAIN, edgecolor="#808080", label=f"no problem ({_faces(n_ok)})")]
    if len(neg):
        handles.append(Patch(facecolor=_MIRRORED, edgecolor="#808080",
                             label=f"mirrored island{'s' if len(neg) > 1 else ''}, ok ({len(neg)})"))
    return handles


def _masks(analysis) -> dict:
    return {"out_of_range": analysis.face_out_of_range, "stretched": analysis.face_stretched,
            "overlap": analysis.face_overlap, "flipped": analysis.face_flipped}


def _extent(mesh, analysis, faces):
    """The UDIM tiles (u, v) to outline (the unit square without --udim), and the corners lo, hi
    of the UV space the plot shows (the faces and the tiles)."""
    out_of_range = analysis.report["checks"]["out_of_range"]
    uv = analysis.corner_uv
    used = uv[analysis.face_uv[mesh.corner_face()]] if len(faces) else np.zeros((0, 2))
    tiles = [(0, 0)]
    if out_of_range["udim"]:
        tiles = [((t - 1001) % 10, (t - 1001) // 10) for t in out_of_range["tiles"]] or tiles
    lo = np.minimum(used.min(axis=0) if len(used) else [0, 0], np.min(tiles, axis=0))
    hi = np.maximum(used.max(axis=0) if len(used) else [1, 1], np.max(tiles, axis=0) + 1)
    return tiles, lo, hi


def _plot_problems(ax, mesh, analysis, polys, tiny_area) -> list:
    """The faces of each problem in its colour (later categories over earlier ones), flipped or
    overlapping ones too small to see ringed; their legend entries."""
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    masks = _masks(analysis)
    udim = analysis.report["checks"]["out_of_range"]["udim"]
    handles = []
    for z, (key, label, col) in enumerate(_CATEGORIES):
        which = np.flatnonzero(masks[key])
        if len(which):
            ax.add_collection(PolyCollection(polys(which), facecolors=col, edgecolors=col, alpha=0.85,
                                             linewidths=0.4, zorder=2 + z))
            tiny = which[np.abs(analysis.face_area_uv[which]) < tiny_area]
            if key in ("overlap", "flipped") and len(tiny):
                ring = _centres(analysis.corner_uv, mesh.face_start, tiny)
                ax.scatter(ring[:, 0], ring[:, 1], s=90, facecolors="none", edgecolors=col,
                           linewidths=1.2, zorder=8)
        if key == "out_of_range" and udim:
            label = "straddling a tile"
        handles.append(Patch(facecolor=col, label=f"{label} ({_faces(len(which))})"))
    return handles


def _plot_borders(ax, mesh, analysis, many) -> list:
    """Island borders (so a person sees the islands) and degenerate faces marked; their legend
    entries."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    uv = analysis.corner_uv
    handles = []
    b = analysis.border_corner
    if len(b):
        nxt = mesh.corner_next()
        seg = np.stack([uv[b], uv[nxt[b]]], axis=1)
        ax.add_collection(LineCollection(seg, colors="#404040", linewidths=0.5 if many else 0.8, zorder=7))
        handles.append(Line2D([], [], color="#404040", lw=0.8, label="island border"))
    deg = np.flatnonzero(analysis.face_degenerate)
    if len(deg):
        centre = _centres(uv, mesh.face_start, deg)
        ax.scatter(centre[:, 0], centre[:, 1], s=28, marker="x", color="black", zorder=8, linewidths=1.2)
    handles.append(Line2D([], [], ls="none", marker="x", color="black",
                          label=f"degenerate ({_faces(len(deg))})"))
    return handles


def _plot_tiles(ax, tiles, udim, lo, hi):
    """The unit square, or the UDIM tiles in use (numbered), and the axes' limits and labels."""
    from matplotlib.patches import Rectangle

    for tu, tv in tiles:
        ax.add_patch(Rectangle((tu, tv), 1, 1, fill=False, ls="--", lw=1.0, ec="#202020", zorder=9))
        if udim:
            ax.text(tu + 0.015, tv + 0.985, str(1001 + tu + 10 * tv), ha="left", va="top", fontsize=9,
                    color="#202020", zorder=10)
    margin = 0.03 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_xlabel("u")
    ax.set_ylabel("v")


def _titles(fig, report, title):
    """The verdict as the title; faces, islands, coverage, overlap and the failing and warning
    checks below it."""
    checks = report["checks"]
    ov = checks["overlap"]
    verdict = "ok" if report["ok"] else "FAIL"
    failing = [n for n, c in checks.items() if not c["ok"] and c["severity"] == "error"]
    warning = [n for n, c in checks.items() if not c["ok"] and c["severity"] == "warning"]
    head = f"{title or report.get('path') or 'mesh'}: {verdict}"
    n_isl = checks["islands"]["count"]
    sub = (f"{_faces(report['faces'])}, {n_isl} island{'' if n_isl == 1 else 's'}, "
           f"coverage {100 * checks['islands']['coverage']:.1f}%, overlap area {ov['area']:.3g}")
    if failing or warning:
        sub += "\n" + "; ".join(part for part in (
            "fails: " + ", ".join(failing) if failing else "",
            "warns: " + ", ".join(warning) if warning else "") if part)
    fig.suptitle(head, fontsize=14, x=0.39, y=0.985)
    fig.text(0.39, 0.93, sub, ha="center", va="center", fontsize=10)


def _centres(uv: np.ndarray, start: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """float64 (n, 2) mean UV of the corners of each face in `faces`."""
    deg = start[faces + 1] - start[faces]
    corners = gather_ranges(start[faces], deg)
    sums = np.add.reduceat(uv[corners], np.cumsum(deg) - deg, axis=0) if len(faces) else np.zeros((0, 2))
    return sums / np.maximum(deg, 1)[:, None]


def _faces(n: int) -> str:
    return f"{n} face" + ("" if n == 1 else "s")
