"""Stability margins from frequency-response data of the sampled loop.

The loop of Fig. 2 closes positively through the inertial force; `loop_gain_freq` returns
it in the negative-feedback convention L = −R_F D K Q, so the usual readings hold: gain
margin at the phase crossovers, phase margin at the gain crossovers, and the modulus
margin min |1 + L| (the distance of the Nyquist curve from −1), also reported over the
structural-mode region 50–300 rad/s where the paper's rig was limited.

The crossovers are read off the response on its dense grid, each interpolated between the two
points around it (in log ω, and log |L| for the gain margin), and chosen as python-control's
`stability_margins` chooses them (the gain margin nearest 0 dB, the phase margin nearest
0°). python-control gets the same numbers (`tests/unit/test_design.py` holds the two within
0.01 dB and 0.01°) by fitting a spline to the data and root-finding on it, which took 1.5 s of
every run's 2 s of design on the reference rig; the grid reading takes milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from vivrig.config import Rig
from vivrig.design.closed_loop import loop_gain_freq
from vivrig.design.controller import Controller
from vivrig.errors import DesignError

STRUCTURAL_BAND = (50.0, 300.0)


@dataclass(frozen=True)
class Margins:
    """Stability margins of the sampled loop from its frequency response (docs/design.md):
    gain margin and where, phase margin where |L| crosses 1, and the modulus margin."""

    gain_margin: float | None  # ratio; None when the phase never crosses −180°
    gain_margin_db: float | None
    gain_margin_at_rad_s: float | None  # the phase crossover where the gain margin is read
    phase_margin_deg: float | None  # None when |L| never crosses 1
    phase_margin_at_rad_s: float | None  # the gain crossover where the phase margin is read
    modulus_margin: float  # min over ω of |1 + L|
    modulus_rad_s: float
    structural_max_loop_gain: float  # max |L| over 50–300 rad/s
    structural_modulus_margin: float  # min |1 + L| over 50–300 rad/s

    def as_dict(self) -> dict[str, float | None]:
        return asdict(self)


def _finite(x: float) -> float | None:
    return None if (x is None or not math.isfinite(x)) else float(x)


def _between(w: np.ndarray, f: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Where f crosses zero between grid points i and i + 1, linear in log ω."""
    lw = np.log(w)
    frac = f[i] / (f[i] - f[i + 1])
    return np.exp(lw[i] + frac * (lw[i + 1] - lw[i]))


def crossover_margins(L: np.ndarray, w: np.ndarray) -> tuple[float, float, float, float]:
    """(gain margin, phase margin [deg], phase crossover, gain crossover [rad/s]) of a loop's
    frequency response L(jω) on the grid w, as `control.stability_margins` reads them (inf and
    nan where there is no crossover)."""
    arg = np.angle(-L)  # zero where the phase is −180°
    i = np.flatnonzero(np.diff(np.sign(arg)) != 0)
    i = i[(np.abs(arg[i] - arg[i + 1]) < np.pi) & (L.real[i] <= 0)]  # not the ±180° wrap of −L
    w180 = _between(w, arg, i)
    frac = np.log(w180 / w[i]) / np.log(w[i + 1] / w[i])
    mag180 = np.exp(np.log(np.abs(L[i])) + frac * np.log(np.abs(L[i + 1]) / np.abs(L[i])))
    mod = np.abs(L) - 1.0
    j = np.flatnonzero(np.diff(np.sign(mod)) != 0)
    wc = _between(w, mod, j)
    frac_c = np.log(wc / w[j]) / np.log(w[j + 1] / w[j])
    phase = np.unwrap(np.angle(L))
    pm = np.remainder(np.degrees(phase[j] + frac_c * (phase[j + 1] - phase[j])), 360.0) - 180.0
    gm, wpc = math.inf, math.nan
    if len(mag180):
        k = int(np.argmin(np.abs(np.log(mag180))))
        gm, wpc = float(1.0 / mag180[k]), float(w180[k])
    pmin, wgc = math.inf, math.nan
    if len(pm):
        k = int(np.argmin(np.abs(pm)))
        pmin, wgc = float(pm[k]), float(wc[k])
    return gm, pmin, wpc, wgc


def loop_margins(rig: Rig, ctrl: Controller, n_points: int = 4000) -> Margins:
    """Margins of the sampled loop, from its frequency response on a log grid from 10 ω_n
    up to Nyquist.

    Below that the loop passes |L| ≈ 1 by design: near ω_n the inertia compensation cancels
    the cylinder's own inertia, so L → −M_c/M̂_c there and the classical readings say
    nothing about robustness (the sampled closed-loop eigenvalues decide stability).
    """
    w_hi = 0.999 * math.pi / ctrl.dt
    w_n = ctrl.structure.omega_n
    if 10.0 * w_n > min(STRUCTURAL_BAND[1], w_hi):
        # below 10 ω_n the simulated structure's own resonance dominates |L| (about 7 at the
        # band's edge at ω_n = 45 rad/s), so the band's readings would judge the structure
        # instead of the rig's modes
        top = min(STRUCTURAL_BAND[1], w_hi)
        raise DesignError(
            f"structure.omega_n = {w_n:g} rad/s: compensation 'auto' keeps the loop away from the rig's "
            f"structural modes, which it reads on {STRUCTURAL_BAND[0]:g}–{top:.4g} rad/s above 10 ω_n, "
            f"where the simulated structure's own resonance no longer dominates; nothing of that band "
            f"lies above {10 * w_n:g} rad/s; allowed with auto: omega_n <= {top / 10:.4g} rad/s "
            "(another compensation above it)"
        )
    w = np.geomspace(10.0 * w_n, w_hi, n_points)
    L = loop_gain_freq(rig, ctrl, w)
    gm, pm, wpc, wgc = crossover_margins(L, w)
    d = np.abs(1.0 + L)
    i = int(np.argmin(d))
    band = (w >= STRUCTURAL_BAND[0]) & (w <= STRUCTURAL_BAND[1])
    gm_f = _finite(gm)
    return Margins(
        gain_margin=gm_f,
        gain_margin_db=None if gm_f is None else 20.0 * math.log10(gm_f),
        gain_margin_at_rad_s=_finite(wpc),
        phase_margin_deg=_finite(pm),
        phase_margin_at_rad_s=_finite(wgc),
        modulus_margin=float(d[i]),
        modulus_rad_s=float(w[i]),
        structural_max_loop_gain=float(np.abs(L[band]).max()),
        structural_modulus_margin=float(d[band].min()),
    )
