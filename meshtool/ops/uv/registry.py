"""The registry of uv-check's checks: name -> (function, default severity), in report order.

uv_check / analyze_uv run them in this order; lint's UV rules take their severities from here.
A check function takes the UVContext and returns its report dict, or None when it does not apply
(padding without a resolution).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from . import checks_faces, checks_layout, checks_stretch


class Check(NamedTuple):
    name: str
    run: Callable       # run(ctx: UVContext) -> dict | None
    severity: str       # the default: "error" fails the report, "warning" only warns


REGISTRY: dict[str, Check] = {c.name: c for c in (
    Check("missing", checks_faces.check_missing, "error"),
    Check("out_of_range", checks_faces.check_out_of_range, "error"),
    Check("degenerate", checks_faces.check_degenerate, "error"),
    Check("flipped", checks_faces.check_flipped, "error"),
    Check("overlap", checks_layout.check_overlap, "error"),
    Check("seams", checks_layout.check_seams, "warning"),
    Check("islands", checks_layout.check_islands, "warning"),
    Check("stretch", checks_stretch.check_stretch, "error"),
    Check("padding", checks_layout.check_padding, "error"),
)}
CHECKS = tuple(REGISTRY)
DEFAULT_WARN = tuple(name for name, check in REGISTRY.items() if check.severity == "warning")


def default_severity(name: str) -> str:
    """"error" or "warning": the severity of check `name` unless warn / fail say otherwise."""
    return REGISTRY[name].severity
