"""uv-check's options: their defaults and their validation (bad values raise UsageError, exit 2)."""

from __future__ import annotations

from ...errors import UsageError
from .registry import CHECKS, DEFAULT_WARN

DEFAULTS = {
    "resolution": None,          # texture size in pixels; enables the padding check
    "padding": 4.0,              # smallest allowed gap between islands, pixels
    "udim": False,
    "max_stretch": 4.0,          # largest allowed per-face length distortion (1 = none)
    "warn": None,                # checks that only warn (default DEFAULT_WARN)
    "fail": None,                # checks that fail (overrides warn)
    "degenerate_tolerance": 1e-6,
    "seam_tolerance": 0.01,
    "range_tolerance": 1e-6,
    "min_coverage": 0.0,
    "max_density_spread": None,  # largest allowed max/min texel density over islands
    "max_listed": 100,           # face indices / pairs listed per check
}


def resolve_options(options: dict) -> dict:
    """DEFAULTS updated by `options`; unknown names or check names, or a resolution that is not
    positive, raise UsageError (a ValueError)."""
    unknown = set(options) - set(DEFAULTS) - {"path"}
    if unknown:
        raise UsageError(f"unknown uv_check option(s): {', '.join(sorted(unknown))}")
    opts = {**DEFAULTS, "path": None, **options}
    for key in ("warn", "fail"):
        names = opts[key]
        if isinstance(names, str):
            names = [names]
        names = list(DEFAULT_WARN if (key == "warn" and names is None) else (names or ()))
        bad = [n for n in names if n not in CHECKS]
        if bad:
            raise UsageError(f"unknown check name(s) in {key}: {', '.join(bad)} (have: {', '.join(CHECKS)})")
        opts[key] = names
    if opts["resolution"] is not None and not opts["resolution"] > 0:
        raise UsageError("resolution must be positive")
    return opts
