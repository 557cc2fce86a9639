"""Cycle segmentation and exact per-cycle integrals.

Cycles run between successive upward zero crossings of the filtered, de-meaned position,
located by linear interpolation. Integrals over a cycle use the cumulative trapezoid of the
piecewise-linear integrand, evaluated exactly at the fractional crossing times, so no
sample-counting leakage couples the velocity and acceleration projections (a plain sum over
whole samples leaks ~dt/T of C_la into C_lv).
"""

from __future__ import annotations

import numpy as np


def upward_crossings(t: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Times where s goes from < 0 to ≥ 0, interpolated linearly."""
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    frac = -s[i] / (s[i + 1] - s[i])
    return t[i] + frac * (t[i + 1] - t[i])


class CycleIntegrator:
    """∫ p dt over [a, b] for many (a, b) pairs on a uniform grid, exact for linear p."""

    def __init__(self, t: np.ndarray) -> None:
        self.t0 = float(t[0])
        self.dt = float((t[-1] - t[0]) / (len(t) - 1))
        self.n = len(t)

    def integrate(self, p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        c = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * self.dt)])
        return self._at(c, p, b) - self._at(c, p, a)

    def _at(self, c: np.ndarray, p: np.ndarray, tau: np.ndarray) -> np.ndarray:
        x = (tau - self.t0) / self.dt
        i = np.clip(np.floor(x).astype(int), 0, self.n - 2)
        h = (x - i) * self.dt
        slope = (p[i + 1] - p[i]) / self.dt
        return c[i] + h * (p[i] + 0.5 * slope * h)
