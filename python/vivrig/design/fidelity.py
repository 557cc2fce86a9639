"""Predicted fidelity: how closely the closed loop realises the commanded structure.

For a sinusoidal force F = F0 sin(ωt + φ) and motion y = y0 sin ωt, Eq. 7 gives
ζ = F0 sin φ / (2 y0 ω ω_n ρ∇ m*). With y/F = H(jω), F0 e^{jφ}/y0 = 1/H, so

    ζ_s(ω) = Im(1/H(jω)) / (2 ω ω_n M),   M = m* ρ∇,

which is what a frequency-response test measures from C_lv. This is the model line of
Figs. 7–8. δζ = ζ_s − ζ_c is plotted against ω_mod = ω_n (ω²/ω_n² − 1) (Eq. 31).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize

from vivrig.config import Rig
from vivrig.design.closed_loop import Forcing, closed_loop_freq, desired_freq
from vivrig.design.controller import Controller
from vivrig.model.plant import Variant
from vivrig.physics import zeta_from_response

DEFAULT_BAND = (2.0, 8.0)  # rad/s: the paper's forcing range


def omega_mod(omega: ArrayLike, omega_n: float) -> np.ndarray:
    """ω_mod = ω_n (ω²/ω_n² − 1), the abscissa of Eq. 31 and Fig. 7 (right)."""
    w = np.asarray(omega, dtype=float)
    return omega_n * (w**2 / omega_n**2 - 1.0)


@dataclass(frozen=True)
class Prediction:
    """What a design will achieve over a band of ω: the system damping ζ_s and its error δζ,
    the magnitude ratio to the desired system, the δζ line, and the achieved ω_n."""

    omega: np.ndarray
    zeta_s: np.ndarray
    delta_zeta: np.ndarray
    magnitude_ratio: np.ndarray
    phase_error_deg: np.ndarray
    omega_mod: np.ndarray
    slope: float  # dδζ/dω_mod [s/rad]
    intercept: float  # δζ at ω_mod = 0
    linear_residual: float  # max |δζ − fit|
    natural_frequency: float | None  # ω where Re(1/H) = 0, i.e. stiffness balances mass

    def as_dict(self) -> dict:
        return {
            "omega_rad_s": self.omega.tolist(),
            "zeta_s": self.zeta_s.tolist(),
            "delta_zeta": self.delta_zeta.tolist(),
            "magnitude_ratio": self.magnitude_ratio.tolist(),
            "phase_error_deg": self.phase_error_deg.tolist(),
            "omega_mod": self.omega_mod.tolist(),
            "fit": {
                "slope_s_per_rad": self.slope,
                "intercept": self.intercept,
                "max_residual": self.linear_residual,
            },
            "natural_frequency_rad_s": self.natural_frequency,
        }


def predict(
    rig: Rig,
    ctrl: Controller,
    omega: ArrayLike | None = None,
    *,
    sampled: bool = True,
    variant: Variant | str = Variant.d,
    forcing: Forcing | str = Forcing.software,
) -> Prediction:
    """Predicted ζ_s, δζ, magnitude and phase error over the forcing grid."""
    st = ctrl.structure
    w = np.linspace(*DEFAULT_BAND, 25) if omega is None else np.asarray(omega, dtype=float)

    def H(x):
        return closed_loop_freq(rig, ctrl, x, variant=variant, sampled=sampled, forcing=forcing)

    h = H(w)
    with np.errstate(divide="ignore", invalid="ignore"):  # S is infinite at ω_n when ζ_c = 0
        s = desired_freq(st, w)
    zeta_s = zeta_from_response(h, w, st.omega_n, st.M)
    dz = zeta_s - st.zeta_c
    wm = omega_mod(w, st.omega_n)
    if np.ptp(wm) > 0:
        slope, intercept = np.polyfit(wm, dz, 1)
        resid = float(np.max(np.abs(dz - (slope * wm + intercept))))
    else:  # one forcing frequency: no line to fit
        slope, intercept, resid = float("nan"), float("nan"), float("nan")

    def re_inv(x: float) -> float:
        return float(np.real(1.0 / H(np.array([x])))[0])

    lo, hi = 0.5 * st.omega_n, 1.5 * st.omega_n
    wn = optimize.brentq(re_inv, lo, hi, xtol=1e-12) if re_inv(lo) * re_inv(hi) < 0 else None
    with np.errstate(divide="ignore", invalid="ignore"):
        mag = np.abs(h) / np.abs(s)
        phase = np.degrees(np.angle(h / s))
    return Prediction(
        omega=w,
        zeta_s=zeta_s,
        delta_zeta=dz,
        magnitude_ratio=mag,
        phase_error_deg=phase,
        omega_mod=wm,
        slope=float(slope),
        intercept=float(intercept),
        linear_residual=resid,
        natural_frequency=wn,
    )


def robustness(rig: Rig, ctrl: Controller, omega: ArrayLike | None = None) -> dict[str, dict[str, float]]:
    """Predicted error when the rig's truth differs from the design model: loop delay ±20 %
    and the mass outside the load cells ±10 % (the controller keeps its M̂_c)."""
    from vivrig.config import rig_from_dict

    base = rig.model_dump()
    cases = {
        "delay -20%": ("loop", "delay_s", 0.8),
        "delay +20%": ("loop", "delay_s", 1.2),
        "M_c -10%": ("cylinder", "M_c", 0.9),
        "M_c +10%": ("cylinder", "M_c", 1.1),
    }
    out: dict[str, dict[str, float]] = {}
    w = np.linspace(*DEFAULT_BAND, 25) if omega is None else np.asarray(omega, dtype=float)
    w = w[np.abs(w / ctrl.structure.omega_n - 1) > 1e-3]
    for name, (section, key, factor) in cases.items():
        d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
        d[section][key] = base[section][key] * factor
        if section == "cylinder":
            d["controller"]["inertia_mass"] = rig.inertia_mass  # the controller keeps its model
            d["structure"]["Mc1"] = min(base["structure"]["Mc1"], d["cylinder"]["M_c"])
        truth = rig_from_dict(d, source=f"robustness case {name}")
        p = predict(truth, ctrl, w)
        out[name] = {
            "max_abs_delta_zeta": float(np.max(np.abs(p.delta_zeta))),
            "natural_frequency_error": (
                float(p.natural_frequency / ctrl.structure.omega_n - 1)
                if p.natural_frequency
                else float("nan")
            ),
        }
    return out
