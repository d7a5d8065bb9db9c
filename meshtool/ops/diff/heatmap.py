"""Pictures of a diff as data: A coloured by its distance to B, and distance histograms.

    heatmap(mesh, distance, lo=None, hi=None) -> Mesh    A with per-vertex colours (v x y z r g b)
        distance  float64 (V,)  distance of each position (NaN: unused, coloured as lo)
        lo, hi    the ramp's ends (default 0 and the largest distance); values outside are clamped
    RAMP          the colour ramp, cold (lo) to hot (hi): a viridis-like sequence whose lightness
                  rises monotonically, so it reads the same in grey
    histogram_csv(a_to_b, b_to_a, bins=50) -> str       CSV: bin_low, bin_high, a_to_b, b_to_a
"""

from __future__ import annotations

import numpy as np

from ...mesh import Mesh

RAMP = np.array([[0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551],
                 [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]])


def ramp(t: np.ndarray) -> np.ndarray:
    """float64 (n, 3) colours for t in [0, 1] (clamped), piecewise linear through RAMP."""
    t = np.clip(np.nan_to_num(np.asarray(t, np.float64), nan=0.0), 0.0, 1.0)
    x = t * (len(RAMP) - 1)
    i = np.minimum(x.astype(np.int64), len(RAMP) - 2)
    f = (x - i)[:, None]
    return np.round(RAMP[i] * (1 - f) + RAMP[i + 1] * f, 6)


def heatmap(mesh: Mesh, distance: np.ndarray, lo: float | None = None, hi: float | None = None) -> Mesh:
    finite = distance[np.isfinite(distance)]
    lo = 0.0 if lo is None else float(lo)
    hi = (float(finite.max()) if len(finite) else 0.0) if hi is None else float(hi)
    span = hi - lo
    t = (distance - lo) / span if span > 0 else np.where(distance > lo, 1.0, 0.0)
    return mesh.replace(colors=ramp(t))


def histogram_csv(a_to_b: np.ndarray, b_to_a: np.ndarray, bins: int = 50) -> str:
    both = np.concatenate([a_to_b, b_to_a])
    both = both[np.isfinite(both)]
    top = float(both.max()) if len(both) else 0.0
    edges = np.linspace(0.0, top if top > 0 else 1.0, bins + 1)
    count_ab = np.histogram(a_to_b[np.isfinite(a_to_b)], edges)[0]
    count_ba = np.histogram(b_to_a[np.isfinite(b_to_a)], edges)[0]
    rows = ["bin_low,bin_high,a_to_b,b_to_a"]
    rows += [f"{float(edges[i])!r},{float(edges[i + 1])!r},{count_ab[i]},{count_ba[i]}" for i in range(bins)]
    return "\n".join(rows) + "\n"
