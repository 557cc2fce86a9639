"""Free decays (pluck tests): the logarithmic decrement and the backbone curve.

A pluck is a free decay from a held displacement, so its damping is read from the decay of
the motion, not from Eq. 7 (there is no steady forcing whose phase could carry it). The
backbone, the frequency of each cycle against its amplitude, is what a nonlinear spring
shows in a pluck: flat for a linear one.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from vivrig.analysis.record import Record
from vivrig.errors import DataError


def _peaks(t: np.ndarray, y: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """One peak per cycle: the largest sample between successive upward zero crossings, so
    quantization and noise cannot make two; only peaks above `floor`."""
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if len(up) < 4:
        raise DataError(f"decay too short: {max(len(up) - 1, 0)} cycles, at least 3 are needed")
    pk_i = np.array([a + int(np.argmax(y[a:b])) for a, b in itertools.pairwise(up)])
    keep = y[pk_i] > floor
    if keep.sum() < 3:
        raise DataError(f"decay falls below {floor:g} within {int(keep.sum())} cycles; at least 3 are needed")
    return pk_i[keep], y[pk_i[keep]]


def log_decrement(t: np.ndarray, y: np.ndarray, floor: float = 0.0) -> tuple[float, float, int]:
    """ζ and the damped frequency ω_d of a free decay y(t) about zero.

    δ is the least-squares slope of ln(peak) against the cycle number, ζ = δ/√(4π² + δ²).
    Returns (ζ, ω_d, cycles used).

    Examples
    --------
    >>> t = np.linspace(0, 20, 8001)
    >>> z, w, n = log_decrement(t, np.exp(-0.01 * 5 * t) * np.sin(5 * t))
    >>> round(z, 3), round(w, 2)
    (0.01, 5.0)
    """
    pk_i, pk = _peaks(t, y, floor)
    n = np.arange(len(pk))
    delta = -np.polyfit(n, np.log(pk), 1)[0]
    w_d = 2 * math.pi * (len(pk) - 1) / (t[pk_i[-1]] - t[pk_i[0]])
    return float(delta / math.sqrt(4 * math.pi**2 + delta**2)), float(w_d), len(pk)


@dataclass(frozen=True)
class Decay:
    """A free decay: ζ by logarithmic decrement, ω_d, and the backbone per cycle."""

    zeta: float
    omega_d: float
    cycles: int
    amplitude: np.ndarray  # peak of each cycle [m]
    omega: np.ndarray  # 2π over the time between that peak and the next [rad/s]

    def to_json(self) -> dict:
        return {
            "zeta": self.zeta, "omega_d": self.omega_d, "cycles": self.cycles,
            "backbone": [{"amplitude_m": float(a), "omega_rad_s": float(w)}
                         for a, w in zip(self.amplitude, self.omega, strict=True)],
        }  # fmt: skip


def analyze_decay(r: Record, after_s: float = 0.0, floor_fraction: float = 0.02) -> Decay:
    """The decay of a record's position after `after_s` (the release), about its final rest.

    Peaks below `floor_fraction` of the first are left out (noise and quantization)."""
    keep = r.t > after_s
    t, y = r.t[keep], r.y[keep]
    if len(t) < 64:
        raise DataError(f"{r.source}: nothing to analyse after t = {after_s:g} s (the release)")
    y = y - np.mean(y[-max(len(y) // 10, 1) :])  # about where it comes to rest
    sign = 1.0 if abs(y.max()) >= abs(y.min()) else -1.0
    y = sign * y
    floor = floor_fraction * float(np.max(y))
    zeta, w_d, n = log_decrement(t, y, floor)
    pk_i, pk = _peaks(t, y, floor)
    omega = 2 * math.pi / np.diff(t[pk_i])
    return Decay(zeta, w_d, n, pk[:-1], omega)
