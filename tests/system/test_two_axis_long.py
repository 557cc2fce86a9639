"""Two axes at length: each axis's pluck against its own structure, the shipped two-axis
campaign's orbits, and the supervisor on both axes as a property (docs/structures.md, "Two
axes")."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from vivrig.errors import ConfigError
from vivrig.experiments import two_axis
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.limits import required_margin
from vivrig.runtime.run import execute
from vivrig.shipped import find

D = 0.0762


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("two_axis")


@pytest.mark.parametrize("ratio", [1.0, 2.0])
def test_plucks_on_each_axis_decay_at_their_own_frequency_and_damping_without_cross_talk(folder, ratio):
    """On the ideal twin each axis rings at its own ω_n and decays at its own ζ_c, to what
    `auto` gives a one-axis structure (|δζ| < 5e-4); on the realistic twin (backlash, encoder,
    A/D noise) the axis not plucked moves by under 1 % of the plucked one's amplitude."""
    ideal = two_axis.axis_plucks(folder, ratio, ideal=True)
    for axis, w_n in (("y", 5.0), ("x", 5.0 * ratio)):
        got = ideal[axis]
        assert got["omega_n"] == pytest.approx(w_n)
        assert got["omega_d"] == pytest.approx(w_n * math.sqrt(1 - 0.01**2), rel=3e-3), axis
        assert abs(got["zeta"] - 0.01) < 5e-4, (axis, got)
        assert got["cycles"] >= 20
    real = two_axis.axis_plucks(folder, ratio)
    for axis in ("y", "x"):
        assert real[axis]["cross_talk"] < 0.01, (axis, real[axis])
        assert real[axis]["omega_d"] == pytest.approx(ideal[axis]["omega_d"], rel=0.01)
    if ratio == 1.0:  # the same structure on the two drives: the same decay
        assert real["x"]["zeta"] == pytest.approx(real["y"]["zeta"], abs=2e-4)


def test_the_shipped_two_axis_campaign_gives_each_runs_orbit(tmp_path):
    """`examples/vcta/two-axis-campaign.toml` through the campaign engine (m* = 4 and 8): every
    tow done, each row with its orbit; where the wake locks, the in-line motion at twice the
    cross-flow frequency and the mean in-line deflection the mean drag gives, F̄_D/K_x with
    C_D = C_d0 (1 + 1.043 (√2 A*)^0.65) as the water model amplifies it; the cross-flow peak
    where the one-axis campaign has it (ω_n 3.8–4.2 at m* = 4)."""
    import vivrig
    from vivrig.runtime.experiment import WaterSpec

    df = vivrig.run_campaign("vcta/two-axis-campaign.toml", tmp_path / "c", workers=2)
    assert len(df) == 14 and set(df["status"]) == {"done"}
    locked = df[df["A_D"] > 0.5]
    assert len(locked) >= 10
    assert np.allclose(locked["f_x_over_f_y"], 2.0, atol=0.03), locked[["A_D", "f_x_over_f_y"]]
    assert (locked["A_x_D"] > 0).all()
    rho, u, d, span = 1000.0, 0.25, D, 2.0
    steady = locked[locked["A_D_std"] < 0.05 * locked["A_D"]]  # the drag follows the amplitude
    assert len(steady) >= 8
    for _, row in steady.iterrows():
        m_x = row["structure.m_star"] * rho * math.pi * d**2 / 4 * span
        k_x = m_x * (2.0 * row["structure.omega_n"]) ** 2
        cd = WaterSpec().cd0 * (1 + 1.043 * (math.sqrt(2) * row["A_D"]) ** 0.65)
        predicted = 0.5 * rho * u**2 * d * span * cd / k_x / d
        assert row["x_mean_D"] == pytest.approx(predicted, rel=0.03), row.to_dict()
    four = df[df["structure.m_star"] == 4.0]
    assert four.loc[four["A_D"].idxmax(), "structure.omega_n"] in (3.8, 4.2)


LAG = 0.0075  # the stop lag of both axes on the reference rig, with its 2 ms of delay uncertainty (docs/runtime.md)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    soft_x=st.floats(0.03, 0.09),
    margin_factor=st.floats(0.9, 2.0),
    v_max=st.floats(0.3, 1.5),
    a_max=st.floats(10.0, 30.0),
    channel=st.sampled_from(["x", "y"]),
    kind=st.sampled_from(["travel", "spike", "nan"]),
    at=st.floats(0.5, 4.0),
    forced=st.booleans(),
)
def test_property_two_axes_refused_or_both_stop_inside_their_hard_travel(
    tmp_path, soft_x, margin_factor, v_max, a_max, channel, kind, at, forced
):
    """Random in-line travel around the edge the stop rules allow, random limits inside the
    rig's, a fault on either axis's encoder, free or forced two-axis motion: either the
    configuration is refused, or neither axis's true position passes its hard travel and both
    commands are zero by the stop time after the trip."""
    need = required_margin(v_max, a_max, LAG, 1e-3, 0.015)
    margin = margin_factor * need
    sets = [
        "supervisor.soft_travel_m=0.15",
        f"supervisor.hard_travel_m={0.15 + 1.1 * need}",  # the cross-flow margin sound: the in-line one at the edge
        "structure.inline={frequency_ratio=2.0}", "duration_s=6", f"supervisor.max_velocity_m_s={v_max}",
        f"supervisor.max_accel_m_s2={a_max}", f"supervisor.emergency_decel_m_s2={2 * a_max}",
        f"supervisor.inline_max_velocity_m_s={v_max}", f"supervisor.inline_max_accel_m_s2={a_max}",
        f"supervisor.stop_time_s={min(4 * v_max / a_max, 2.0)}",
        f"supervisor.inline_soft_travel_m={soft_x}", f"supervisor.inline_hard_travel_m={soft_x + margin}",
        f'faults=[{{kind="{kind}", at_s={at}, channel="{channel}"}}]',
    ]  # fmt: skip
    if forced:
        amp_x = 0.5 * soft_x
        w = min(0.5 * v_max / (2 * amp_x), math.sqrt(0.3 * a_max / amp_x) / 2, 4.0)
        sets += ["mode=forced", "forcing.amplitude=0.02", f"forcing.omega_rad_s={max(w, 1.5)}",
                 f"forcing.inline_amplitude_m={amp_x}", "forcing.ramp_cycles=1"]  # fmt: skip
    try:
        L = load_experiment(find("vcta/pluck.toml"), sets)
    except ConfigError:
        # at the edge, a trajectory past a limit, or beyond the rig's own in-line travel
        assert margin_factor < 1.0 + 1e-9 or forced or soft_x + margin > 0.15
        event("refused")
        return
    event("ran")
    out = tmp_path / "p.h5"
    res = execute(L, out)
    sv = L.exp.supervisor
    with h5py.File(out) as f:
        t, x, y = (f[k][...] for k in ("channels/t", "truth/x", "truth/y"))
        v, vx = f["channels/v_cmd"][...], f["channels/vx_cmd"][...]
    assert np.abs(x).max() <= sv.inline_hard_travel_m and np.abs(y).max() <= sv.hard_travel_m
    assert res.verdict == "aborted", res.abort_reason  # every fault here trips something
    done = t >= res.timing["trip_time"] + sv.stop_time_s + 0.0025
    assert np.all(v[done] == 0.0) and np.all(vx[done] == 0.0)
