"""The text form of a uv-check report (meshtool uv-check without --json)."""

from __future__ import annotations


def _g(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def format_report(r: dict) -> str:
    c = r["checks"]
    verdict = "ok" if r["ok"] else "FAIL"
    lines = [f"{r['path']}: {_plural(r['faces'], 'face')}, {_plural(c['islands']['count'], 'island')}: "
             f"{verdict}"]

    def row(name, text):
        check = c[name]
        status = "ok" if check["ok"] else ("warn" if check["severity"] == "warning" else "FAIL")
        lines.append(f"  {name:<13} {status:<5} {text}")

    m = c["missing"]
    row("missing", f"{_plural(m['count'], 'face')} without texcoords"
        + (f" ({m['partial']} on some corners only)" if m["partial"] else ""))
    o = c["out_of_range"]
    if o["udim"]:
        tiles = ", ".join(map(str, o["tiles"][:8])) + (", ..." if len(o["tiles"]) > 8 else "")
        row("out_of_range", f"{_plural(o['count'], 'face')} straddling a tile or outside UDIM "
            f"(tiles {tiles or 'none'})")
    else:
        bounds = ""
        if o["bounds"] is not None:
            (u0, v0), (u1, v1) = o["bounds"]
            bounds = f" (u {_g(u0)}..{_g(u1)}, v {_g(v0)}..{_g(v1)})"
        row("out_of_range", f"{_plural(o['count'], 'face')} outside [0, 1]{bounds}")
    d = c["degenerate"]
    row("degenerate", f"{_plural(d['count'], 'face')} with zero UV area"
        + (f" ({d['zero_3d']} with zero 3D area, not counted)" if d["zero_3d"] else ""))
    f = c["flipped"]
    row("flipped", f"{_plural(f['count'], 'face')}; {_plural(f['mirrored_islands'], 'mirrored island')}"
        + (f" ({_plural(f['mirrored_faces'], 'face')})" if f["mirrored_islands"] else ""))
    ov = c["overlap"]
    where = f" ({ov['within_island']} within islands, {ov['between_islands']} between)" if ov["count"] else ""
    row("overlap", f"{_plural(ov['count'], 'face pair')}, area {_g(ov['area'])}{where}")
    s = c["seams"]
    row("seams", f"{_plural(s['count'], 'edge')}, 3D length {_g(s['length_3d'])}, {s['mismatched']} "
        f"with UV lengths differing > {s['tolerance']:.3g}")
    i = c["islands"]
    row("islands", f"{_plural(i['count'], 'island')}, coverage {100 * i['coverage']:.1f}%"
        + (" (mean of tiles)" if "tile_coverage" in i else " of the unit square"))
    st = c["stretch"]
    row("stretch", f"{_plural(st['count'], 'face')} above {st['max_stretch']:g}; max {_g(st['max'])}, "
        f"mean {_g(st['mean'])}, p95 {_g(st['p95'])} (angle p95 {_g(st['angle']['p95'])}, "
        f"area p95 {_g(st['area']['p95'])})")
    if "padding" in c:
        p = c["padding"]
        td = p["texel_density"]
        gap = "n/a (one island)" if p["min_gap_px"] is None else f"{p['min_gap_px']:.3g} px"
        row("padding", f"min gap {gap}, {_plural(p['count'], 'island pair')} closer than "
            f"{p['padding_px']:g} px at {p['resolution']:g} px; texel density {_g(td['min'])}.."
            f"{_g(td['max'])} px/unit (spread {_g(td['spread'])})")
    return "\n".join(lines)
