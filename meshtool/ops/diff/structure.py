"""The structural side of a diff: what `meshtool info` says of each mesh, side by side.

    structure(a, b, info_a=None, info_b=None) -> {"differences": [str], "a": {...}, "b": {...}}

Compared: element counts, face degrees, object/group/material names, mtllibs, smoothing groups,
and the topology that does not depend on coordinates (watertight, orientation, components,
genus, boundary and non-manifold edges, Euler number). Geometry (bbox, volume) is the distance
part's job. A difference reads `faces: 12 vs 10`.
"""

from __future__ import annotations

from ..info import info

COUNTS = ("positions", "texcoords", "normals", "faces", "corners", "lines", "points")
NAMES = ("objects", "groups", "materials", "mtllibs", "smoothing_groups", "face_degrees")
TOPOLOGY = ("watertight", "consistently_oriented", "components", "genus", "boundary_edges",
            "nonmanifold_edges", "euler")


def summary(report: dict) -> dict:
    """The structural keys of an info() report."""
    out = {k: report[k] for k in COUNTS + NAMES}
    out["topology"] = {k: report["topology"].get(k) for k in TOPOLOGY}
    return out


def structure(a, b, info_a: dict | None = None, info_b: dict | None = None) -> dict:
    sa = summary(info_a if info_a is not None else info(a))
    sb = sa if b is a else summary(info_b if info_b is not None else info(b))
    differences = []
    for key in COUNTS + NAMES:
        if sa[key] != sb[key]:
            differences.append(f"{key}: {_show(sa[key])} vs {_show(sb[key])}")
    for key in TOPOLOGY:
        if sa["topology"][key] != sb["topology"][key]:
            differences.append(f"{key}: {_show(sa['topology'][key])} vs {_show(sb['topology'][key])}")
    return {"differences": differences, "a": sa, "b": sb}


def _show(value) -> str:
    if isinstance(value, list):
        shown = ", ".join(map(str, value[:6])) + (", ..." if len(value) > 6 else "")
        return f"[{shown}]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {v}" for k, v in value.items()) + "}"
    if value is None:
        return "n/a"
    return str(value).lower() if isinstance(value, bool) else str(value)
