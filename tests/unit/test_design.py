"""Controller design: Eq. 29, discretization, margins and predicted fidelity."""

import control
import numpy as np
import pytest
from scipy import signal

from vivrig.config import read_toml, reference_rig_path, rig_from_dict
from vivrig.design import (
    MARGINAL_POLE,
    Compensation,
    ControllerOptions,
    build_controller,
    closed_loop_freq,
    design_controller,
    desired_freq,
    dominant_poles,
    from_mbk,
    from_nondimensional,
    predict,
)
from vivrig.design.closed_loop import continuous_closed_loop
from vivrig.errors import ConfigError, DesignError
from vivrig.model.lti import siso_freqresp
from vivrig.model.plant import sampled_plant_ss


def _rig_with(**loop):
    d = read_toml(reference_rig_path())
    d["loop"] = dict(d["loop"], **loop)
    return rig_from_dict(d)


def test_structure_from_nondimensional_and_mbk_agree(rig):
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    rho_vol = 1000.0 * np.pi * 0.0762**2 * 2.0 / 4
    assert pytest.approx(4 * rho_vol) == st.M
    assert pytest.approx(2 * 0.05 * 5 * st.M) == st.B
    assert pytest.approx(25 * st.M) == st.K
    st2 = from_mbk(rig, st.M, st.B, st.K)
    assert (st2.m_star, st2.zeta_c, st2.omega_n) == pytest.approx((4.0, 0.05, 5.0))
    with pytest.raises(ConfigError, match="m_star"):
        from_nondimensional(rig, 0.0, 0.05, 5.0)
    with pytest.raises(ConfigError, match="zeta_c"):
        from_nondimensional(rig, 4.0, float("nan"), 5.0)


def test_ideal_loop_realises_the_desired_structure_exactly(rig, band):
    """No delay, no rolloff, rigid structure, ideal drive, exact filter model: δζ < 1e-6."""
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    ctrl = build_controller(rig, st, options=ControllerOptions(rolloff=False))
    p = predict(rig, ctrl, band, sampled=False, variant="a", forcing="fluid")
    assert np.max(np.abs(p.delta_zeta)) < 1e-6
    np.testing.assert_allclose(p.magnitude_ratio, 1.0, atol=1e-9)


def test_reference_delay_gives_delta_zeta_linear_in_omega_mod_with_derived_sign(rig, band):
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    p = predict(rig, build_controller(rig, st), band)
    span = p.delta_zeta.max() - p.delta_zeta.min()
    # linear: the fit residual is a tiny fraction of the spread
    assert p.linear_residual < 1e-3 * span
    # sign (PAPER-NOTES): a lag raises the apparent damping below ω_n, lowers it above
    assert p.slope < 0
    assert np.all(p.delta_zeta[band < 4.5] > 0) and np.all(p.delta_zeta[band > 5.5] < 0)
    # magnitude: δζ ≈ −(τ_eff/2) ω_mod + (M_c/M)(τ/2)(ω_mod + ω_n), τ_eff = τ + rolloff lag
    tau = rig.loop.delay_s
    tau_r = sum(2 * r.zeta / (2 * np.pi * r.freq_hz) for r in rig.controller.rolloff)
    mu = rig.inertia_mass / st.M
    assert p.slope == pytest.approx(-(tau + tau_r - mu * tau) / 2, rel=0.05)
    assert p.intercept == pytest.approx(mu * tau / 2 * st.omega_n, rel=0.05)
    # the calibration target: δζ spans roughly 0.02–0.03 over 2–8 rad/s at ω_n = 5
    assert 0.02 <= span <= 0.032


def test_lead_at_w_180_cuts_the_slope_at_least_fivefold(rig, band):
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    none = predict(rig, build_controller(rig, st, Compensation.none), band)
    lead = predict(rig, build_controller(rig, st, Compensation.lead), band)
    assert build_controller(rig, st, Compensation.lead).lead_W == 180.0
    assert abs(none.slope) / abs(lead.slope) >= 5.0


def test_w_180_cancels_the_low_frequency_lag(rig):
    """The residual lag (delay plus rolloff) is what a lead with W ≈ 180 rad/s cancels."""
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    ctrl = build_controller(rig, st)
    w = np.array([0.05, 0.1, 0.2])
    lag = -np.angle(closed_loop_freq(rig, ctrl, w) / desired_freq(st, w))
    tau_total = np.mean(lag / w)
    assert 1.0 / tau_total == pytest.approx(180.0, rel=0.08)


def test_filter_cutoff_compensation_uses_23_5_hz_and_reduces_the_slope(rig, band):
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    c = build_controller(rig, st, Compensation.filter_cutoff)
    assert c.filter_model_hz == 23.5
    none = predict(rig, build_controller(rig, st), band)
    fc = predict(rig, c, band)
    assert abs(fc.slope) < 0.5 * abs(none.slope)


def test_controller_factors_equal_eq_29(rig):
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    c = build_controller(rig, st)
    w = np.geomspace(0.5, 3000, 200)
    s = 1j * w
    wc = 2 * np.pi * 33.0
    f0, f1, f2, f3 = 1 / wc**3, 2 / wc**2, 2 / wc, 1.0  # PAPER-NOTES, Eq. 20
    r = [
        (s / (2 * np.pi * 100)) ** 2 + 2 * 0.5 * s / (2 * np.pi * 100) + 1,
        (s / (2 * np.pi * 120)) ** 2 + 2 * 0.3 * s / (2 * np.pi * 120) + 1,
    ]
    eq29 = (f0 * s**4 + f1 * s**3 + f2 * s**2 + f3 * s) / (
        (st.M * s**2 + st.B * s + st.K) * r[0] * r[1] - rig.inertia_mass * s**2
    )
    np.testing.assert_allclose(c.continuous_freq(w), eq29, rtol=1e-9)
    # the zpk form (roots from state space) and the python-control export agree with it
    np.testing.assert_allclose(signal.freqs_zpk(c.zeros, c.poles, c.gain, w)[1], eq29, rtol=1e-8)
    css = c.continuous_ss()
    np.testing.assert_allclose(np.array([css(x) for x in s]).ravel(), eq29, rtol=1e-8)


def test_discrete_export_is_python_control_and_matches_sos(rig):
    c = build_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    dss = c.discrete_ss()
    assert isinstance(dss, control.StateSpace) and dss.dt == pytest.approx(1e-3)
    w = np.geomspace(0.5, 3000, 50)
    got = np.array([dss(np.exp(1j * x * dss.dt)) for x in w]).ravel()
    np.testing.assert_allclose(got, c.discrete_freq(w), rtol=1e-9)
    assert c.sos.shape[1] == 6
    assert np.all(np.abs(c.discrete_poles()) < 1.0)


@pytest.mark.parametrize(("rate", "delay", "f_max_hz"), [(1000.0, 0.0035, 35.0), (5000.0, 0.0035, 100.0)])
def test_discrete_response_matches_continuous(rate, delay, f_max_hz):
    """Tustin (pre-warped at ω_n) within 1 %: through 35 Hz at 1 kHz, and below 100 Hz at
    5 kHz. At 1 kHz, 100 Hz is ωT = 0.63 and Tustin's two zeros at z = −1 alone cost
    cos²(ωT/2) = 9.5 % there (docs/design.md)."""
    rig = _rig_with(control_rate_hz=rate, delay_s=delay)
    c = build_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    assert c.prewarp == 5.0
    w = np.geomspace(0.1, 2 * np.pi * f_max_hz, 500)
    err = np.abs(c.discrete_freq(w) / c.continuous_freq(w) - 1)
    assert err.max() < 0.01
    assert err[w < 10].max() < 2e-5  # the measured band is essentially exact


def test_state_space_route_reproduces_the_block_by_block_response(rig):
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    ctrl = build_controller(rig, st)
    cl = continuous_closed_loop(rig, ctrl, "d")
    assert cl.nstates >= 15
    w = np.geomspace(0.5, 2000, 200)
    np.testing.assert_allclose(
        siso_freqresp(cl, w),
        closed_loop_freq(rig, ctrl, w, sampled=False, forcing="fluid"),
        rtol=1e-6,
    )


def test_polynomial_products_lose_the_sampled_loop(rig):
    """The sampled loop (order 20: the paper's 15 plus rolloff and drive detail) multiplied
    out as z-polynomials, as a polynomial-form implementation would: its roots invent an
    unstable pole and lose the simulated structure, which the state-space route keeps."""
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    ctrl = build_controller(rig, st)
    T = ctrl.dt
    plant = control.c2d(sampled_plant_ss(rig)[1, 0], T, "zoh")  # v -> F_fi
    tp = control.ss2tf(plant)
    n_p, d_p = np.asarray(tp.num[0][0]), np.asarray(tp.den[0][0])
    b_c, a_c = signal.sos2tf(ctrl.sos)
    shift = np.concatenate([[1.0], np.zeros(rig.loop.delay_samples)])  # z^n for z^-n
    char = np.polysub(np.polymul(np.polymul(a_c, d_p), shift), np.polymul(b_c, n_p))
    assert len(char) - 1 >= 15
    roots = np.roots(char)

    d = design_controller(rig, st)
    assert d.closed_loop_radius < 1.0
    assert np.abs(roots).max() > 1.001  # the polynomial route reports a spurious instability
    s_poly = np.log(roots.astype(complex)) / T
    dom = dominant_poles(rig, ctrl)
    nearest = s_poly[np.argmin(np.abs(s_poly - complex(-dom["zeta"] * dom["omega"], dom["omega_d"])))]
    assert abs(nearest - complex(-dom["zeta"] * dom["omega"], dom["omega_d"])) > 0.1 * dom["omega"]


def test_zeta_zero_needs_explicit_consent_and_then_decays_like_the_pluck(rig):
    st = from_nondimensional(rig, 4.0, 0.0, 5.0)
    with pytest.raises(DesignError, match="not strictly inside the unit circle"):
        design_controller(rig, st)
    d = design_controller(rig, st, allow_unstable_controller=True)
    assert d.closed_loop_radius < 1.0
    dom = dominant_poles(rig, d.controller)
    # paper: pluck at ζ_c = 0 decays with ζ ≈ 0.002
    assert 0.0015 < dom["zeta"] < 0.0025
    assert dom["zeta"] == pytest.approx(d.prediction.intercept, rel=0.05)


@pytest.mark.parametrize("omega_n", [3.0, 5.0, 7.0])
def test_zeta_zero_has_one_rule_at_every_natural_frequency(rig, omega_n):
    """ζ_c = 0 puts auto's structure poles on the unit circle by construction: accepted as
    marginal at every ω_n (rounding once refused 3 and 7 rad/s and accepted 5). The paper's
    compensation moves them outside by far more than rounding: refused at every ω_n."""
    st = from_nondimensional(rig, 4.0, 0.0, omega_n)
    d = design_controller(rig, st, Compensation.auto)
    assert abs(d.controller_radius - 1.0) <= MARGINAL_POLE and d.stable
    with pytest.raises(DesignError, match="allow-unstable-controller") as err:
        design_controller(rig, st)
    radius = float(str(err.value).split("|z| = ")[1].split()[0])
    assert radius - 1.0 > 1e3 * MARGINAL_POLE  # Re s = +ε M̂_c ω_n/(2M): 4e-6 and more


def test_unstable_closed_loop_is_rejected_with_the_reason(rig):
    with pytest.raises(DesignError, match="rig mode"):
        design_controller(rig, from_nondimensional(rig, 1.5, 0.05, 5.0))
    with pytest.raises(DesignError, match="simulated structure itself"):
        design_controller(
            rig,
            from_nondimensional(rig, 4.0, 0.0, 5.0),
            Compensation.lead,
            allow_unstable_controller=True,
        )


def test_margins_from_frequency_response(rig):
    d = design_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    m = d.margins
    assert m.gain_margin_db is not None and m.gain_margin_db > 6.0
    assert 50 < m.gain_margin_at_rad_s < 300  # the structural region limits the gain
    assert 0.3 < m.structural_modulus_margin <= 1.0
    assert m.structural_max_loop_gain < 1.0
    fc = design_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0), Compensation.filter_cutoff)
    assert fc.margins.gain_margin_db < m.gain_margin_db  # paper: 23.5 Hz erodes stability near the modes


@pytest.mark.parametrize("omega_n", [3.0, 5.0, 7.0])
@pytest.mark.parametrize("zeta_c", [0.0, 0.01, 0.05])
def test_auto_compensation_meets_the_fidelity_targets_in_prediction(rig, omega_n, zeta_c):
    """|ζ_s − ζ_c| ≤ 3e-4 over 2–8 rad/s, natural frequency within 0.2 %, magnitude within
    0.5 % away from the resonance peak, gain margin ≥ 6 dB (m* = 4)."""
    st = from_nondimensional(rig, 4.0, zeta_c, omega_n)
    d = design_controller(rig, st, Compensation.auto, allow_unstable_controller=zeta_c == 0.0)
    w = np.linspace(2.0, 8.0, 24)
    p = predict(rig, d.controller, w)
    assert np.max(np.abs(p.delta_zeta)) <= 3e-4
    assert abs(p.natural_frequency / omega_n - 1) <= 2e-3
    away = np.abs(w / omega_n - 1) > 0.1
    assert np.max(np.abs(p.magnitude_ratio[away] - 1)) <= 5e-3
    assert d.margins.gain_margin_db >= 6.0
    paper = predict(rig, build_controller(rig, st), w)
    assert np.max(np.abs(p.delta_zeta)) < 0.05 * np.max(np.abs(paper.delta_zeta))


def test_auto_is_robust_to_a_wrong_delay_and_mass(rig):
    from vivrig.design import robustness

    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    auto = robustness(rig, design_controller(rig, st, Compensation.auto).controller)
    paper = robustness(rig, design_controller(rig, st).controller)
    for case in ("delay -20%", "delay +20%", "M_c -10%", "M_c +10%"):
        assert auto[case]["max_abs_delta_zeta"] < 0.2 * paper[case]["max_abs_delta_zeta"]
    assert auto["M_c +10%"]["max_abs_delta_zeta"] < 3e-4
    assert auto["delay +20%"]["max_abs_delta_zeta"] < 3e-3


def test_auto_refuses_a_structure_lighter_than_the_inertia_compensation(rig):
    with pytest.raises(DesignError, match="exceed the inertia"):
        design_controller(rig, from_nondimensional(rig, 0.8, 0.05, 5.0), Compensation.auto)


def test_papers_damping_correction_is_exact_only_at_the_forcing_frequency(rig):
    """Baseline: the paper's correction for ζ_s = 0.018 (its own target) hits it at ω_f and
    misses it elsewhere in 2–8 rad/s by about the δζ line's slope; `auto` holds it across."""
    from vivrig.design.correction import compare

    for wf in (3.0, 7.0):
        c = compare(rig, 4.0, 5.0, 0.018, wf)
        assert c["paper_error_at_omega_f"] < 1e-4
        assert c["paper_max_error_band"] > 0.01
        assert c["auto_max_error_band"] < 3e-4


def test_a_long_delay_is_built_sparse_and_its_poles_are_all_found():
    """10 kHz with a 60 ms delay: 599 states of shift register, assembled with O(n) entries,
    not a dense delay block; the design's stability check then sees every pole."""
    from vivrig.design.closed_loop import _sampled_closed_loop_sparse, closed_loop_poles

    d = read_toml(reference_rig_path())
    d["loop"].update(control_rate_hz=1e4, delay_s=0.06)
    rig = rig_from_dict(d)
    assert rig.loop.delay_samples == 599
    ctrl = build_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    A, *_ = _sampled_closed_loop_sparse(rig, ctrl)
    assert A.shape[0] > 599 and A.nnz < 3 * A.shape[0] + 1000
    z = closed_loop_poles(rig, ctrl)
    assert len(z) == A.shape[0]
    # the simulated structure is there, slowed by the delay's phase as Eq. 31 says it damps
    near = np.exp(complex(-0.05 * 5.0, 5.0) * 1e-4)
    dom = z[np.argmin(np.abs(z - near))]
    assert abs(np.log(dom) / 1e-4) == pytest.approx(5.0, rel=0.05)


@pytest.mark.parametrize(
    ("m_star", "zeta_c", "omega_n", "comp"),
    [(4, 0.01, 5, "auto"), (4, 0.05, 5, "none"), (2, 0.0, 6, "lead"), (4, 0.02, 7, "filter-cutoff")],
)
def test_the_margins_read_off_the_grid_are_python_controls(rig, m_star, zeta_c, omega_n, comp):
    """The crossovers read off the dense response (design/margins.py) against python-control's
    `stability_margins` on the same data, which fits a spline and root-finds on it."""
    import math

    import control

    from vivrig.design.closed_loop import loop_gain_freq
    from vivrig.design.margins import crossover_margins

    ctrl = build_controller(rig, from_nondimensional(rig, m_star, zeta_c, omega_n), comp)
    w = np.geomspace(10 * omega_n, 0.999 * math.pi / ctrl.dt, 4000)
    L = loop_gain_freq(rig, ctrl, w)
    gm, pm, wpc, wgc = crossover_margins(L, w)
    gm_c, pm_c, _, wpc_c, wgc_c, _ = control.stability_margins(control.FrequencyResponseData(L, w))
    assert 20 * math.log10(gm) == pytest.approx(20 * math.log10(gm_c), abs=0.01)
    assert wpc == pytest.approx(wpc_c, rel=1e-4)
    if math.isfinite(pm_c):
        assert pm == pytest.approx(pm_c, abs=0.01) and wgc == pytest.approx(wgc_c, rel=1e-4)
    else:
        assert math.isinf(pm) and math.isnan(wgc)
