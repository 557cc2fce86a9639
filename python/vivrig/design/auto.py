"""`--compensation auto`: match the closed loop to the commanded structure across a band.

Method (docs/design.md): the controller takes the `shaped_controller` form

    C(s) = s Q̂⁻¹(s) Λ(s) / {[(M − M̂_c) s² + B s + K] r₁(s) r₂(s)},  Λ = 1 + λ₁ s + λ₂ s²,

in which, for a rigid rig and an exact filter model, y/F_w = DΛ / ((P − M_c s²) r + M_c s² DΛ):
when DΛ equals the rolloff product r the loop is exactly the desired 1/P, inertia path and
all. e^{sτ} cannot be realised, so Λ inverts the delay's (and the rolloffs') phase within the
band only:

- λ₂ is the second-order Taylor coefficient of r(s) e^{sτ}: τ²/2 + τ τ_r + Σ1/ω_ri² +
  4ζ_r1ζ_r2/(ω_r1 ω_r2), with τ the loop delay (ZOH included) and τ_r = Σ 2ζ_ri/ω_ri;
- λ₁ (first order: τ + τ_r) is then refined by least squares on the predicted δζ of the full
  sampled loop (filter, delay, ZOH, Tustin, structure, drive) over the band.

The band is 0.3–3 ω_n, widened to cover at least 2–8 rad/s. The design must keep a gain
margin of at least MIN_GAIN_MARGIN_DB.
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from vivrig.config import Rig
from vivrig.design.closed_loop import closed_loop_freq
from vivrig.design.controller import Controller, shaped_controller
from vivrig.design.structure import SimulatedStructure
from vivrig.errors import DesignError
from vivrig.physics import zeta_from_response

MIN_GAIN_MARGIN_DB = 6.0


def default_band(omega_n: float) -> tuple[float, float]:
    """The band [rad/s] `auto` matches the desired structure over: 0.3–3 ω_n, at least
    2–8 rad/s (the paper's forcing range)."""
    return min(0.3 * omega_n, 2.0), max(3.0 * omega_n, 8.0)


def taylor_lambdas(rig: Rig) -> tuple[float, float]:
    """(λ₁, λ₂) of r(s) e^{sτ} to second order."""
    tau = rig.loop.delay_s
    ro = [(2 * np.pi * r.freq_hz, r.zeta) for r in rig.controller.rolloff]
    tau_r = sum(2 * z / w for w, z in ro)
    second = sum(1 / w**2 for w, _ in ro)
    cross = sum(
        4 * ro[i][1] * ro[j][1] / (ro[i][0] * ro[j][0]) for i in range(len(ro)) for j in range(i + 1, len(ro))
    )
    return tau + tau_r, tau**2 / 2 + tau * tau_r + second + cross


def tune_auto(
    rig: Rig,
    structure: SimulatedStructure,
    band: tuple[float, float] | None = None,
    prewarp: float | None = None,
) -> Controller:
    """The `auto` controller for `structure` on `rig`: the delay-matched inertia compensation
    and the amplifier's filter inverted in band (docs/design.md), fitted over `band` [rad/s]."""
    lo, hi = band or default_band(structure.omega_n)
    if not (0 < lo < hi):
        raise DesignError(f"compensation band ({lo}, {hi}) rad/s must satisfy 0 < low < high")
    w = np.geomspace(lo, hi, 40)
    w = w[np.abs(w / structure.omega_n - 1) > 1e-3]  # S is singular at ω_n when ζ_c = 0
    l1_0, l2 = taylor_lambdas(rig)
    st = structure

    def dz(l1: float) -> np.ndarray:
        c = shaped_controller(rig, st, l1, l2, prewarp)
        H = closed_loop_freq(rig, c, w)
        return zeta_from_response(H, w, st.omega_n, st.M) - st.zeta_c

    res = optimize.minimize_scalar(lambda x: float(np.sum(dz(x) ** 2)), bounds=(0.5 * l1_0, 1.5 * l1_0),
                                   method="bounded", options={"xatol": 1e-10})  # fmt: skip
    return shaped_controller(rig, st, float(res.x), l2, prewarp)
