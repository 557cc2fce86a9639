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
    amplitude: np.ndarray  # each cycle's amplitude, the geometric mean of its two peaks [m]
    omega: np.ndarray  # 2π over the time between those peaks [rad/s]
    peaks: np.ndarray  # the peaks themselves, one more than the cycles [m]
    peak_times: np.ndarray  # when each peak is, from the parabola through it [s]
    t: np.ndarray  # the decay after the release [s]
    y: np.ndarray  # its position about the final rest, signed so that the first peak is up [m]
    source: str = ""

    def plot(self):
        """The decay with the peaks the decrement used, and the backbone ω(A): a matplotlib
        Figure of its own (the notebook's backend is left alone)."""
        from vivrig.report.notebook_plots import decay_figure

        title = f"pluck {self.source}: ζ = {self.zeta:.4g} over {self.cycles} cycles"
        return decay_figure(
            self.t, self.y, self.amplitude, self.omega, self.peak_times, self.peaks, self.zeta, title
        )

    def __repr__(self) -> str:
        return f"Decay(ζ = {self.zeta:.5g}, ω_d = {self.omega_d:.5g} rad/s, {self.cycles} cycles)"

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
    y = y - rest_position(y[-max(len(y) // 10, 1) :])
    sign = 1.0 if abs(y.max()) >= abs(y.min()) else -1.0
    y = sign * y
    floor = floor_fraction * float(np.max(y))
    zeta, w_d, n = log_decrement(t, y, floor)
    pk_i, _ = _peaks(t, y, floor)
    t_pk, pk = _vertex(t, y, pk_i)
    # a cycle's frequency from peak to peak, at the amplitude midway through it (the
    # geometric mean of its peaks: the decay is exponential to first order)
    omega = 2 * math.pi / np.diff(t_pk)
    return Decay(zeta, w_d, n, np.sqrt(pk[:-1] * pk[1:]), omega, pk, t_pk, t, y, r.source)


def rest_position(tail: np.ndarray) -> float:
    """Where a decay comes to rest, from its last samples: their mean over whole cycles (from
    the first to the last upward crossing of their mean) while it still swings, since a
    partial cycle's mean is off by up to a third of the amplitude; their plain mean once the
    swing has died out."""
    mid = float(np.mean(tail))
    up = np.flatnonzero((tail[:-1] < mid) & (tail[1:] >= mid))
    if len(up) < 2:
        return mid
    return float(np.mean(tail[up[0] : up[-1]]))


def _vertex(t: np.ndarray, y: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each peak's time and height from the parabola through it and its neighbours: a peak's
    time to a small fraction of a sample, where the sample itself is up to half one off
    (0.2 % of a 1.25 s period at 400 Hz, too coarse for a backbone)."""
    i = np.clip(i, 1, len(y) - 2)
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2 * b + c
    shift = np.where(den < 0, 0.5 * (a - c) / np.where(den < 0, den, 1.0), 0.0)
    dt = (t[-1] - t[0]) / (len(t) - 1)
    return t[i] + shift * dt, b - 0.25 * (a - c) * shift


DAMPING_TERMS = ("linear", "quadratic", "coulomb")


@dataclass(frozen=True)
class DampingFit:
    """The damping laws a decay's envelope shows, fitted per cycle (`fit_damping`):
    c [N·s/m] of c ẏ, c₂ [N·s²/m²] of c₂|ẏ|ẏ and F_c [N] of Coulomb friction, each None
    where it was not fitted; the rms misfit of the per-cycle decay rates [1/s]."""

    linear: float | None
    quadratic: float | None
    coulomb: float | None
    misfit: float
    cycles: int

    def to_json(self) -> dict:
        return {"linear_N_s_m": self.linear, "quadratic_N_s2_m2": self.quadratic, "coulomb_N": self.coulomb,
                "misfit_per_s": self.misfit, "cycles": self.cycles}  # fmt: skip


def fit_damping(
    d: Decay,
    mass: float,
    terms: tuple[str, ...] = ("linear", "quadratic"),
    parasitic: DampingFit | None = None,
) -> DampingFit:
    """Each damping law's constant from the decay of a structure of `mass` [kg].

    Averaged over a cycle of amplitude A at ω, each law takes its own share of the decay rate
    −(1/A) dA/dt (the energy it dissipates per cycle over the energy at that amplitude):

        linear c ẏ:         c / (2M)
        quadratic c₂|ẏ|ẏ:   (4/3π) c₂ ω A / M       (1/A grows linearly in time)
        Coulomb F_c:        (2/π) F_c / (M ω A)      (A falls linearly in time)

    so the per-cycle rates ln(A_i/A_{i+1})/T_i are linear in the constants: least squares
    over the cycles. A nonlinear spring only changes ω per cycle, which the rates carry.

    `parasitic` is the rig's own damping, fitted the same way from a pluck of the structure
    without the laws in question: its share of each cycle's rate is taken off first, so the
    fit gives the laws the structure was set to have. (The twin's drive backlash alone
    looks like F_c ≈ 0.1 N of friction; fitting it together with the laws asked for is
    ill-conditioned over one decade of amplitude: docs/structures.md.)"""
    bad = [t for t in terms if t not in DAMPING_TERMS]
    if bad or not terms:
        allowed = ", ".join(DAMPING_TERMS)
        raise DataError(f"damping terms {list(terms)}: allowed a non-empty choice of {allowed}")
    if not (mass > 0 and math.isfinite(mass)):
        raise DataError(f"fit_damping: mass {mass} kg must be finite and > 0")
    amp, omega = d.amplitude, d.omega
    if len(amp) < len(terms) + 2:
        raise DataError(f"decay too short to fit {len(terms)} damping laws: {len(amp)} cycles")
    # the peaks either side of each cycle, from its mid amplitude A and its rate
    peaks = d.peaks
    rate = np.log(peaks[:-1] / peaks[1:]) * omega / (2 * math.pi)
    column = {
        "linear": np.full_like(amp, 1.0 / (2.0 * mass)),
        "quadratic": 4.0 * omega * amp / (3.0 * math.pi * mass),
        "coulomb": 2.0 / (math.pi * mass * omega * amp),
    }
    if parasitic is not None:
        for law, value in (("linear", parasitic.linear), ("quadratic", parasitic.quadratic),
                           ("coulomb", parasitic.coulomb)):  # fmt: skip
            if value is not None:
                rate = rate - value * column[law]
    X = np.column_stack([column[t] for t in terms])
    coef, *_ = np.linalg.lstsq(X, rate, rcond=None)
    misfit = float(np.sqrt(np.mean((X @ coef - rate) ** 2)))
    got = dict(zip(terms, (float(c) for c in coef), strict=True))
    return DampingFit(got.get("linear"), got.get("quadratic"), got.get("coulomb"), misfit, len(amp))
