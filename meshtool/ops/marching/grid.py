"""The grid both marchers sample: option checks, finiteness of the field, the empty-result message.

    check_grid_args(shape, spacing, origin, ndim) -> (spacing, origin)   float64 arrays, checked
    check_iso(iso) -> float
    check_finite(block, i0, where=None)       InputError at the first nan or infinite grid value
    empty_result_message(what, low, high, iso, hint=None) -> str

Bad option values (spacing, origin, iso) raise UsageError (exit 2); bad data (a grid with fewer
than 2 points along an axis, a value that is not finite) raises InputError (exit 3).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError, UsageError


def check_grid_args(shape, spacing, origin, ndim):
    """(spacing, origin) as float64 arrays of ndim numbers (marching squares also takes 3)."""
    spacing = np.asarray(spacing, dtype=np.float64).ravel()
    origin = np.asarray(origin, dtype=np.float64).ravel()
    if spacing.shape != (ndim,) and not (ndim == 2 and spacing.shape == (3,)):
        raise UsageError(f"spacing needs {ndim} numbers, got {len(spacing)}")
    if origin.shape != (ndim,) and not (ndim == 2 and origin.shape == (3,)):
        raise UsageError(f"origin needs {ndim} numbers, got {len(origin)}")
    if not (np.isfinite(spacing).all() and (spacing > 0).all()):
        raise UsageError(f"spacing must be positive and finite, got {','.join(map(repr, spacing.tolist()))}")
    if not np.isfinite(origin).all():
        raise UsageError("origin must be finite")
    if any(n < 2 for n in shape):
        raise InputError(f"the grid needs at least 2 points along every axis, has shape {tuple(shape)}")
    return spacing, origin


def check_iso(iso) -> float:
    """iso as a float; UsageError when it is not a finite number."""
    try:
        value = float(iso)
    except (TypeError, ValueError):
        raise UsageError(f"iso must be a number, not {iso!r}") from None
    if not np.isfinite(value):
        raise UsageError("iso must be finite")
    return value


def check_finite(block, i0, where=None):
    """InputError naming the first grid point whose value is nan or infinite (interpolating it would
    give nonsense, and nan compares as neither inside nor outside)."""
    finite = np.isfinite(block)
    if not finite.all():
        bad = np.argwhere(~finite)[0]
        index = (int(bad[0]) + i0, *map(int, bad[1:]))
        at = where(index) if where else f"[{', '.join(map(str, index))}]"
        more = int((~finite).sum()) - 1
        also = f" (and at {more} more grid point(s) of planes {i0}..{i0 + len(block) - 1})" if more else ""
        raise InputError(f"the field is not finite ({block[tuple(bad)]}) at {at}{also}")


def empty_result_message(what: str, low: float, high: float, iso: float, hint: str | None = None) -> str:
    """Why marching found no `what` ('triangles', 'lines'): the field's range on the grid against
    iso, and what to try (`hint` replaces the advice when iso is outside the range)."""
    where = (f"the field is {low:.6g} everywhere on the grid" if low == high
             else f"the field ranges from {low:.6g} to {high:.6g} on the grid")
    if iso <= low:
        side = f"iso {iso:.6g} is not above any of it, so nothing is inside (inside: value < iso)"
    elif iso > high:
        side = f"iso {iso:.6g} is above all of it, so everything is inside (inside: value < iso)"
    else:
        return f"no {what}: {where}, and iso {iso:.6g} lies within that range, but every piece was degenerate"
    if low == 0 and high == 1:
        advice = "it looks like a 0/1 mask: use --iso 0.5"
    elif hint:
        advice = hint
    elif low < high:
        advice = f"choose an --iso between {low:.6g} and {high:.6g} (e.g. {(low + high) / 2:.6g})"
    else:
        advice = "a constant field has none at any iso"
    return f"no {what}: {where}, and {side}; {advice}"
