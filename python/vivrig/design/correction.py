"""The paper's damping-ratio correction, kept as the baseline that `auto` is measured against.

The paper ran constant-ζ_c series, fitted δζ = ζ_s − ζ_c as a straight line in ω_mod, and for
a run with a known forcing frequency ω_f commanded ζ_c = ζ_s,target − δζ(ω_mod(ω_f)). The
correction is exact only at ω_f: the response to the rest of a broadband force keeps the
line's slope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vivrig.config import Rig
from vivrig.design.build import build_controller
from vivrig.design.controller import Compensation
from vivrig.design.fidelity import DEFAULT_BAND, omega_mod, predict
from vivrig.design.structure import from_nondimensional
from vivrig.errors import DesignError


@dataclass(frozen=True)
class DeltaZetaLine:
    """The δζ line δζ = slope·ω_mod + intercept (slope [s/rad]) the paper's correction uses."""

    slope: float  # dδζ/dω_mod [s/rad]
    intercept: float

    def at(self, omega: float, omega_n: float) -> float:
        return self.slope * float(omega_mod(omega, omega_n)) + self.intercept


def fit_line(rig: Rig, m_star: float, omega_n: float, zeta_c: float = 0.01) -> DeltaZetaLine:
    """The δζ line of a constant-ζ_c series, here from the sampled-loop prediction (the
    paper fitted it to measured runs; `vivrig.analysis` gives those)."""
    st = from_nondimensional(rig, m_star, zeta_c, omega_n)
    p = predict(rig, build_controller(rig, st, Compensation.none), np.linspace(*DEFAULT_BAND, 25))
    return DeltaZetaLine(p.slope, p.intercept)


def corrected_zeta_c(line: DeltaZetaLine, zeta_target: float, omega_f: float, omega_n: float) -> float:
    """ζ_c that gives ζ_s = zeta_target at the forcing frequency ω_f (the paper's method)."""
    z = zeta_target - line.at(omega_f, omega_n)
    if z < 0:
        raise DesignError(
            f"the paper's correction asks for ζ_c = {z:.4g} < 0 to reach ζ_s = {zeta_target} at "
            f"{omega_f} rad/s; the lag adds more damping than the target"
        )
    return z


def compare(rig: Rig, m_star: float, omega_n: float, zeta_target: float, omega_f: float) -> dict[str, float]:
    """Largest |ζ_s − target| over 2–8 rad/s: paper correction (tuned at ω_f) against `auto`."""
    w = np.linspace(*DEFAULT_BAND, 25)
    w = w[np.abs(w / omega_n - 1) > 1e-3]
    line = fit_line(rig, m_star, omega_n)
    zc = corrected_zeta_c(line, zeta_target, omega_f, omega_n)
    paper = predict(rig, build_controller(rig, from_nondimensional(rig, m_star, zc, omega_n)), w)
    auto_st = from_nondimensional(rig, m_star, zeta_target, omega_n)
    auto = predict(rig, build_controller(rig, auto_st, Compensation.auto), w)
    at_f = predict(rig, build_controller(rig, from_nondimensional(rig, m_star, zc, omega_n)), [omega_f])
    return {
        "paper_zeta_c": zc,
        "paper_error_at_omega_f": float(abs(at_f.zeta_s[0] - zeta_target)),
        "paper_max_error_band": float(np.max(np.abs(paper.zeta_s - zeta_target))),
        "auto_max_error_band": float(np.max(np.abs(auto.zeta_s - zeta_target))),
    }
