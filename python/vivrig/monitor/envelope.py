"""Decimation to the display's resolution that keeps every peak: per bin, the minimum and the
maximum of the samples in it, so the drawn band's extremes are the record's extremes."""

from __future__ import annotations

import numpy as np


def envelope(t: np.ndarray, x: np.ndarray, t0: float, t1: float, bins: int) -> tuple[np.ndarray, ...]:
    """Bin centres [s], and per bin and channel the minimum and maximum of `x` (samples ×
    channels) over [t0, t1]; a bin without samples is NaN.

    Every sample with t0 ≤ t ≤ t1 falls in exactly one bin, so the maximum over the bins is
    the maximum of the record over the window (and likewise the minimum).
    """
    bins = max(int(bins), 1)
    edges = np.linspace(t0, t1, bins + 1)
    centres = 0.5 * (edges[:-1] + edges[1:])
    lo, hi = np.searchsorted(t, t0, "left"), np.searchsorted(t, t1, "right")
    k = x.shape[1]
    mins = np.full((bins, k), np.nan)
    maxs = np.full((bins, k), np.nan)
    if hi <= lo or t1 <= t0:
        return centres, mins, maxs
    ts, xs = t[lo:hi], x[lo:hi]
    which = np.minimum(((ts - t0) / (t1 - t0) * bins).astype(np.int64), bins - 1)
    starts = np.flatnonzero(np.r_[True, np.diff(which) != 0])
    filled = which[starts]
    mins[filled] = np.minimum.reduceat(xs, starts, axis=0)
    maxs[filled] = np.maximum.reduceat(xs, starts, axis=0)
    return centres, mins, maxs
