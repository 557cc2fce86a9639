"""The plant model against the facts PAPER-NOTES.md lists under 'Model and controller'."""

import numpy as np
import pytest

from vivrig.model import (
    Variant,
    drive_structure,
    force_filter,
    held_structure,
    pade_delay,
    plant_freq,
    plant_ss,
    structural_modes,
    structure,
    undamped_modes,
)
from vivrig.model.lti import freqresp, siso_freqresp


def test_structural_modes_are_the_papers_4_158_226_333(rig):
    m = undamped_modes(rig)
    free, held = m["free"], m["held"]
    # the rig on its spring: the 4 and 333 rad/s modes (plus one between the held modes)
    assert free[0] == pytest.approx(4.0, rel=0.01)
    assert free[2] == pytest.approx(333.0, rel=0.01)
    assert held[0] < free[1] < held[1]  # interlacing: the middle free mode is hidden between
    # the rig with y held by the servo: the two modes the load cells see
    assert held == pytest.approx([158.0, 226.0], rel=0.01)


def test_4_and_333_are_well_damped(rig):
    free = structural_modes(rig)["free"]
    by_freq = {round(w): z for w, z in free}
    low = min(free)[1]
    high = [z for w, z in free if 250 < w < 400]
    assert low > 0.5
    assert high and high[0] > 0.5
    assert len(by_freq) >= 3


def test_filter_loses_270_degrees_centred_at_33_hz(rig):
    wc = 2 * np.pi * 33.0
    assert wc == pytest.approx(207.3, abs=0.1)
    Q = force_filter(rig)
    h = siso_freqresp(Q, [1e-3, wc, 1e6])
    ph = np.degrees(np.unwrap(np.angle(h)))
    assert ph[0] == pytest.approx(0.0, abs=0.01)
    assert ph[1] == pytest.approx(-135.0, abs=1e-6)  # the midpoint of the 270° loss
    assert ph[2] == pytest.approx(-270.0, abs=0.1)
    assert abs(h[1]) == pytest.approx(1 / np.sqrt(2), rel=1e-9)
    assert abs(h[0]) == pytest.approx(1.0, rel=1e-9)


def test_drive_is_flat_to_4000_rad_s_and_not_beyond(rig):
    w = np.geomspace(0.1, 4000.0, 2000)
    h = freqresp(drive_structure(rig), w)[0, 0]  # y / y_d
    assert np.max(np.abs(20 * np.log10(np.abs(h)))) < 1.0
    assert np.max(np.abs(np.degrees(np.angle(h)))) < 5.0
    hi = freqresp(drive_structure(rig), np.geomspace(8000, 30000, 200))[0, 0]
    assert np.max(np.abs(20 * np.log10(np.abs(hi)))) > 1.0  # 'c' branches off above 4000


def test_delay_adds_phase_but_not_magnitude(rig):
    w = np.geomspace(1, 300, 200)
    c, d = plant_freq(rig, "c", w), plant_freq(rig, "d", w)
    np.testing.assert_allclose(np.abs(d), np.abs(c), rtol=1e-9)
    lag = np.angle(d / c)
    assert np.all(lag < 0)
    tau = rig.loop.delay_s
    np.testing.assert_allclose(lag[w * tau < 0.5], -(w * tau)[w * tau < 0.5], atol=1e-4)


def test_pade_sign_fixed_and_agrees_with_exact_delay_below_omega_tau_1(rig):
    tau = rig.loop.delay_s
    P = pade_delay(tau)
    assert np.all(np.real(np.linalg.eigvals(np.asarray(P.A))) < 0)  # stable, unlike Eq. 9 as printed
    x = np.linspace(0.01, 1.0, 100)
    h = siso_freqresp(P, x / tau)
    np.testing.assert_allclose(np.abs(h), 1.0, rtol=1e-12)
    assert np.max(np.abs(np.unwrap(np.angle(h)) + x)) < 2e-3
    # and the sampled form (ZOH half period + whole samples) is the same total delay
    T = rig.loop.period
    assert 0.5 * T + rig.loop.delay_samples * T + rig.loop.delay_remainder_s == pytest.approx(tau)


def _eq10_12(rig, w):
    s_ = rig.structure
    s = 1j * w
    a1 = s_.M0 * s**2 + (s_.B0 + 2 * s_.Bb1) * s + (s_.K0 + 2 * s_.Kb1)
    a2 = 2 * s_.Mb1 * s**2 + (2 * s_.Bb1 + s_.Bc1) * s + (2 * s_.Kb1 + s_.Kc1)
    a3 = s_.Mc1 * s**2 + s_.Bc1 * s + s_.Kc1
    b1 = 2 * s_.Kb1 + 2 * s_.Bb1 * s
    b2 = s_.Kc1 + s_.Bc1 * s
    den = a1 * a2 * a3 - a1 * b2**2 - a3 * b1**2
    return a2, a3, b1, b2, den


def test_structure_state_space_equals_eqs_10_to_12(rig):
    w = np.geomspace(1, 3000, 300)
    a2, a3, b1, b2, den = _eq10_12(rig, w)
    H = freqresp(structure(rig), w)
    np.testing.assert_allclose(H[0, 0], (a2 * a3 - b2**2) / den, rtol=1e-8)
    np.testing.assert_allclose(H[1, 0], b1 * a3 / den, rtol=1e-8)
    np.testing.assert_allclose(H[2, 0], b1 * b2 / den, rtol=1e-8)


def test_inertial_pickup_equals_eq_19_and_rigid_limit(rig):
    w = np.geomspace(1, 3000, 300)
    a2, a3, b1, b2, _ = _eq10_12(rig, w)
    s = 1j * w
    mc, mcp = rig.cylinder.M_c, rig.structure.Mc1_prime
    eq19 = -(s**2) * ((mc - mcp) * b1 * a3 + mcp * b1 * b2) / (a2 * a3 - b2**2)
    fi_over_v = siso_freqresp(held_structure(rig), w, out=1)
    np.testing.assert_allclose(fi_over_v * s, eq19, rtol=1e-8)
    # far below the modes the structure is rigid: F_i/y → −M_c s²
    lo = siso_freqresp(held_structure(rig), [0.5], out=1) * 0.5j
    assert lo[0] == pytest.approx(-mc * (0.5j) ** 2, rel=1e-4)


@pytest.mark.parametrize("variant", list(Variant))
def test_plant_state_space_matches_block_by_block_response(rig, variant):
    w = np.geomspace(1, 1e4, 200)
    np.testing.assert_allclose(
        siso_freqresp(plant_ss(rig, variant), w), plant_freq(rig, variant, w), rtol=1e-7
    )


def test_structure_changes_plant_only_around_its_modes(rig):
    w = np.geomspace(1, 30, 50)  # well below the modes the structure is invisible
    ratio = plant_freq(rig, "b", w) / plant_freq(rig, "a", w)
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=0.05)
    w2 = np.geomspace(100, 300, 50)
    assert np.max(np.abs(20 * np.log10(np.abs(plant_freq(rig, "b", w2) / plant_freq(rig, "a", w2))))) > 1.0
