"""The drive's backlash on the twin (vivrig.twin.backlash, docs/experiments.md "Backlash"): the
lost motion δ between the encoder and the slide stays within the gap, rests on the flank a
hold pushes toward, closes at the rate the drive train's damping across it sets, and leaves
the load cells as quiet as a rig without backlash, as the paper found its own."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal

import vivrig
from vivrig.config import reference_rig
from vivrig.twin import backlash_rest_state, build_twin_plant, with_backlash

GAP = 1.0e-3  # the reference rig's drive.backlash [m]
C_G = reference_rig().drive.backlash_damping  # and the damping across it [N s/m]
STEP = 0.5e-6  # its encoder count, 1/kenc [m]


def _lag(r: vivrig.api.RunData) -> np.ndarray:
    """Encoder less slide, δ plus the count's rounding [m]."""
    return r["channels/y"] - r["truth/y"]


def test_the_open_mode_passes_the_motors_force_through_the_gaps_damping():
    """δ̇ = F_m / c_g open, 0 engaged; the engaged mode is the rigid plant with the encoder δ
    ahead of the slide (the plant's encoder-error column)."""
    plant = build_twin_plant(reference_rig())
    bp = with_backlash(plant, GAP, C_G)
    n = plant.n
    assert np.all(bp.engaged_A[n] == 0) and np.all(bp.B_engaged[n] == 0)
    np.testing.assert_array_equal(bp.engaged_A[:n, n], plant.B[:, 1])
    np.testing.assert_allclose(bp.open_A[n, :n], plant.C_m / C_G)
    # the open mode's slowest pole: the support spring creeping the slide across the gap, K0/c_g
    slow = np.sort(np.abs(np.linalg.eigvals(bp.open_A).real))[1]
    assert slow == pytest.approx(reference_rig().structure.K0 / C_G, rel=0.02)


@pytest.mark.parametrize("y_d", [0.05, -0.05])
def test_a_hold_rests_on_the_flank_it_pushes_toward(y_d):
    """Held off centre, the support spring pulls back and the motor pushes out: the slide
    rests b/2 behind the encoder, on the far side from the centre."""
    plant = build_twin_plant(reference_rig())
    bp = with_backlash(plant, GAP, C_G)
    x = backlash_rest_state(plant, bp, y_d)
    assert x[-1] == pytest.approx(np.sign(y_d) * GAP / 2)
    assert np.max(np.abs(bp.engaged_A @ x)) < 1e-6  # at rest: every rate below 1 µm/s (or its kin)
    assert np.sign(bp.rate_x @ x) == np.sign(y_d)  # the force keeps it engaged


def test_a_pluck_holds_the_slide_half_the_gap_behind_the_encoder():
    r = vivrig.run("vcta/pluck.toml", duration_s=3.0)
    hold = (r["channels/t"] > 0.5) & (r["channels/t"] < 1.9)
    lag = _lag(r)[hold]
    assert np.ptp(lag) <= 2 * STEP and lag.mean() == pytest.approx(GAP / 2, abs=STEP)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    omega=st.floats(3.0, 40.0),
    amplitude=st.floats(0.002, 0.04),
    damping=st.sampled_from([3e3, 3e4, 2e5, 1e6, 1e7]),
)
def test_the_slide_never_leaves_the_gap(omega, amplitude, damping):
    """Any forced motion, any damping across the gap: |encoder − slide| ≤ b/2 and half a count."""
    amplitude = min(amplitude, 0.5 / omega, 12.0 / omega**2)  # inside the drive limits, ramp included
    r = vivrig.run("vcta/forced.toml", duration_s=max(4.0, 6 * np.pi / omega), updates={
        "forcing.omega_rad_s": omega, "forcing.amplitude": amplitude, "forcing.ramp_cycles": 1,
        "twin.truth": {"drive.backlash_damping": damping}})  # fmt: skip
    assert r.verdict == "valid", r.reason
    assert np.max(np.abs(_lag(r))) <= GAP / 2 + STEP / 2 + 1e-12


def _lift_spikes(updates: dict) -> float:
    """A free run in water: the largest lift above 5 Hz over its second half [N] (the wake's
    own lift lies below 2 Hz; a reversal's knock lies above)."""
    r = vivrig.run("vcta/free.toml", duration_s=60.0, updates=updates)
    assert r.verdict == "valid", r.reason
    t, lift = r["channels/t"], r["channels/lift"]
    high = lift - signal.sosfiltfilt(signal.butter(4, 5.0, fs=400.0, output="sos"), lift)
    return float(np.max(np.abs(high[t > 30.0])))


def test_reversals_leave_the_lift_as_quiet_as_a_rig_without_backlash():
    """The shipped twin's lift above 5 Hz within 20 % of the same twin without backlash (1.8
    against 1.8 N on a 14 N lift); with 1e3 N·s/m across the gap, near a free play, the slide
    is thrown across it at every reversal and the knocks read 25 N."""
    shipped, none = _lift_spikes({}), _lift_spikes({"twin.backlash_m": 0.0})
    free_play = _lift_spikes({"twin.truth": {"drive.backlash_damping": 1.0e3}})
    assert shipped < 1.2 * none, (shipped, none)
    assert free_play > 5 * none, (free_play, none)
