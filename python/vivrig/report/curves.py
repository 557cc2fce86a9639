"""A fitted curve through a free-vibration series, for the figures.

A series is run at a set of nominal reduced velocities V_rn (its ω_n); V_rm, V_f and the
coefficients are what each run gave. Outside lock-in the runs cluster in V_rm (the cylinder
barely moves, at the shedding frequency, V_rm ≈ 4.5–5) beside the locked-in runs at the same
V_rm, so a curve in V_rm, or points joined in V_rm order, zig-zags between the two. The fitted
curve is instead a path in the series' own variable: V_rm (or V_f) and the coefficient are
each fitted against V_rn by a local-linear kernel regression, and the path (x̂(V_rn), ŷ(V_rn))
is drawn through the points, which stay as they are.
"""

from __future__ import annotations

import numpy as np

BANDWIDTH_SPACINGS = 0.8  # the Gaussian kernel's σ, in median spacings of the series' V_rn


def local_linear(s, v, grid, bandwidth: float) -> np.ndarray:
    """The local-linear kernel regression of `v` on `s` (Gaussian kernel of σ = `bandwidth`),
    at `grid`."""
    d = s[None, :] - grid[:, None]  # grid × runs
    w = np.exp(-0.5 * (d / bandwidth) ** 2)
    s0, s1, s2 = w.sum(1), (w * d).sum(1), (w * d**2).sum(1)
    t0, t1 = (w * v).sum(1), (w * d * v).sum(1)
    det = s0 * s2 - s1**2
    ok = det > 1e-9 * s0**2 * bandwidth**2
    return np.where(ok, (s2 * t0 - s1 * t1) / np.where(ok, det, 1.0), t0 / s0)


def fitted_path(v_rn, x, y, points: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """The fitted path (x̂, ŷ) of a series whose runs were made at `v_rn`, through the points
    (`x`, `y`): both fitted against V_rn on a grid over its range. Fewer than four finite runs
    give empty arrays (nothing to fit)."""
    v_rn, x, y = (np.asarray(a, float) for a in (v_rn, x, y))
    keep = np.isfinite(v_rn) & np.isfinite(x) & np.isfinite(y)
    v_rn, x, y = v_rn[keep], x[keep], y[keep]
    if len(v_rn) < 4 or np.ptp(v_rn) == 0:
        return np.array([]), np.array([])
    spacing = float(np.median(np.diff(np.unique(v_rn)))) if len(np.unique(v_rn)) > 1 else 1.0
    grid = np.linspace(v_rn.min(), v_rn.max(), points)
    h = BANDWIDTH_SPACINGS * spacing
    return local_linear(v_rn, x, grid, h), local_linear(v_rn, y, grid, h)
