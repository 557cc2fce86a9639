"""The supervisor through a stop, on the twin: the fault matrix, faults on every sensor
channel, the stop inside the hard travel, and limits refused with their numbers
(tests/system/test_safety_long.py has the property, the tow table and the workers)."""

from pathlib import Path

import numpy as np
import pytest

from runs import MODES, supervised_run
from vivrig import _core
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.limits import following_stop_distance, max_velocity_for, stop_lag_s

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"
T1, T2 = 3.0, 4.5  # the faults' times [s] in each DURATION-long run

# each fault kind and the check it exists to test, with how long that check may take to see it
KINDS = {
    "nan": ("non-finite value", 0.002),
    "spike": ("force overload", 0.002),
    "stale": ("stale input", 0.02),
    "deadline": ("missed deadlines", 0.03),
    "travel": ("soft travel limit", 2.0),
    "velocity": ("velocity limit", 0.5),
}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The no-fault run of each mode, for the record-identical-up-to-the-fault check."""
    d = tmp_path_factory.mktemp("ref")
    return {m: supervised_run(d, m, []) for m in MODES}


def assert_safe_stop(L, res, ch, timing, expected, t_fault, window, position_fault=False):
    sv = L.exp.supervisor
    assert res.verdict == "aborted"
    assert res.abort_reason.startswith(expected), res.abort_reason
    t_trip = timing["trip_time"]
    assert t_fault <= t_trip <= t_fault + window, (t_trip, t_fault)
    t, v = ch["t"], np.abs(ch["v_cmd"])
    # inside the hard travel throughout, truly and (unless the encoder itself is the fault) as measured
    assert np.abs(ch["true_y"]).max() <= sv.hard_travel_m
    if not position_fault:
        assert np.abs(ch["y"]).max() <= sv.hard_travel_m
        assert [e["action"] for e in timing["supervisor_events"]] == ["controlled stop"]
        assert timing["supervisor_state"] == "stopped"
    assert timing["supervisor_state"] in ("stopped", "e-stopped")
    # the command only falls after the trip, from no more than it was, and is zero in time
    after = t >= t_trip
    assert np.all(np.diff(v[after]) <= 1e-12)
    assert v[after].max() <= abs(timing["supervisor_events"][0]["v_cmd"]) + 1e-12
    assert np.all(v[t >= t_trip + sv.stop_time_s + 0.0025] == 0.0)
    assert t[-1] >= t_trip + sv.stop_time_s  # the run did not end inside its stop
    return t_trip


@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("n_faults", [1, 2])
def test_fault_matrix(tmp_path, reference, mode, kind, n_faults):
    """Every fault kind × every mode × {one, two faults}: the expected trip, inside the hard
    travel, a falling command, zero by the stop time, and the record identical to the no-fault
    run up to the fault. Two faults are listed latest first: the earlier one must trip."""
    faults = (
        [{"kind": kind, "at_s": T1}]
        if n_faults == 1
        else [{"kind": kind, "at_s": T2}, {"kind": kind, "at_s": T1}]
    )
    L, res, ch, timing = supervised_run(tmp_path, mode, faults)
    expected, window = KINDS[kind]
    if mode == "forced" and kind == "travel":  # a drifting encoder runs away from the command
        expected, window = "following error", 0.06
    assert_safe_stop(
        L, res, ch, timing, expected, T1, window, position_fault=(mode == "forced" and kind == "travel")
    )
    ref = reference[mode][2]
    pre = ch["t"] < T1
    for k in ch:
        np.testing.assert_array_equal(ch[k][pre], ref[k][: pre.sum()], err_msg=k)


@pytest.mark.parametrize(
    ("kind", "channel", "expected", "action"),
    [
        ("nan", "y", "non-finite value", "e-stop"),
        ("nan", "lift_b", "non-finite value", "controlled stop"),
        ("nan", "drag", "non-finite value", "controlled stop"),
        ("nan", "u", "non-finite value", "controlled stop"),
        ("spike", "y", "hard travel limit", "e-stop"),
        ("spike", "lift_b", "force overload", "controlled stop"),
        ("spike", "drag", "force overload", "controlled stop"),
        ("spike", "u", "carriage speed", "controlled stop"),
        ("travel", "y", "following error", "controlled stop"),
        ("travel", "lift_b", "soft travel limit", "controlled stop"),
    ],
)
def test_faults_on_every_sensor_channel(tmp_path, kind, channel, expected, action):
    L, res, ch, timing = supervised_run(tmp_path, "tow", [{"kind": kind, "at_s": T1, "channel": channel}])
    window = KINDS[kind][1]
    assert_safe_stop(L, res, ch, timing, expected, T1, window, position_fault=channel == "y")
    assert timing["supervisor_events"][0]["action"] == action


def test_a_hard_travel_breach_during_a_stop_is_an_e_stop_of_its_own(tmp_path):
    """A force trip, then the encoder reading past the hard limit while the supervisor stops:
    it keeps watching, and the breach is an e-stop with its own reason."""
    faults = [{"kind": "spike", "at_s": 3.2}, {"kind": "spike", "at_s": 3.25, "channel": "y"}]
    _, res, _, timing = supervised_run(tmp_path, "freqresp", faults)
    ev = timing["supervisor_events"]
    assert (ev[0]["cause"], ev[0]["action"]) == ("force overload", "controlled stop")
    assert (ev[-1]["cause"], ev[-1]["action"]) == ("hard travel limit", "e-stop")
    assert ev[-1]["t"] == pytest.approx(3.25, abs=1e-9)
    assert "then e-stop (hard travel limit)" in res.abort_reason


@pytest.mark.parametrize("extra_delay_s", [0.012, 0.032, 0.047, 0.097])
def test_a_truth_slower_than_its_rig_file_is_caught_by_the_following_error_and_stays_inside(
    tmp_path, extra_delay_s
):
    """The rig file says 3.5 ms of delay; the twin's drive lags 12–97 ms more (the last three
    overshot the hard travel before the supervisor watched the following error: 0.3024,
    0.3101 and 0.3440 m). A command drifting faster runs ahead of the slow drive, the
    following error trips before the soft travel, and the stop rests inside the hard travel."""
    L, res, ch, timing = supervised_run(
        tmp_path, "forced", [{"kind": "velocity", "at_s": T1}], f'twin.truth={{"loop.delay_s"={0.0035 + extra_delay_s}}}',
    )  # fmt: skip
    assert res.abort_reason.startswith("following error"), res.abort_reason
    assert "e-stop" not in [e["action"] for e in timing["supervisor_events"]]
    sv = L.exp.supervisor
    assert np.abs(ch["true_y"]).max() <= sv.hard_travel_m
    # the motion in flight at the trip was at most the limit, so the drive rests near the trip
    assert np.abs(ch["true_y"]).max() <= sv.soft_travel_m


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (["supervisor.stop_time_s=100"], "supervisor.stop_time_s.*less than or equal to 2"),
        (["supervisor.stop_time_s=0.02"], r"stop_time_s >= 0\.05"),
        (
            ["supervisor.max_velocity_m_s=3"],
            r"max_velocity_m_s: 3 is beyond the rig's limits\.velocity_m_s = 1\.5",
        ),
        (
            ["supervisor.hard_travel_m=0.31"],
            r"hard_travel_m: 0\.31 is beyond the rig's limits\.hard_travel_m = 0\.3",
        ),
        (["supervisor.max_accel_m_s2=100"], r"beyond the rig's limits\.accel_m_s2 = 30"),
        (["supervisor.max_following_error_m=0.1"], r"beyond the rig's limits\.following_error_m"),
        (
            ["mode=tow", "tow.speed_m_s=0.5", "tow.tank_length_m=1e6"],
            r"tow\.tank_length_m: 1e\+06 is beyond the rig's limits\.tank_length_m = 30",
        ),
        (
            ["supervisor.soft_travel_m=0.23", "supervisor.hard_travel_m=0.26"],
            r"needs 56\.2 mm.*hard_travel_m − soft_travel_m is 30\.0 mm.*or a lower max_velocity_m_s",
        ),
        (
            ["supervisor.soft_travel_m=0.23", "supervisor.hard_travel_m=0.28"],
            r"needs 56\.2 mm.*max_following_error_m <= 0\.00875 m",
        ),
        (
            [
                "supervisor.soft_travel_m=0.23",
                "supervisor.hard_travel_m=0.28",
                "supervisor.max_following_error_m=0.005",
            ],
            r"needs 51\.8 mm at max_accel_m_s2 = 30\.0 m/s² \(with 7\.50 ms.*max_velocity_m_s <= 1\.468",
        ),
        (["supervisor.emergency_decel_m_s2=10"], "emergency_decel_m_s2.*below"),
        (["mode=forced", "forcing.ramp_cycles=1", "forcing.amplitude=1.0"], "forcing.amplitude.*travel"),
        (
            ["mode=forced", "forcing.ramp_cycles=1", "forcing.amplitude=0.2", "forcing.omega_rad_s=10"],
            "forcing.amplitude.*velocity",
        ),
        (["mode=pluck", "pluck.displacement_m=-0.26"], "pluck.displacement_m.*soft travel"),
        (['faults=[{kind="nan", at_s=9.0}]'], r"faults\[0\]\.at_s.*not inside the run"),
        (['faults=[{kind="nan", at_s=1.0}, {kind="nan", at_s=8.0}]'], r"faults\[1\]\.at_s"),
        (
            [
                "mode=forced",
                "forcing.ramp_cycles=1",
                "forcing.amplitude=0.05",
                'faults=[{kind="travel", at_s=1.0, channel="lift_a"}]',
            ],
            "forced mode the controller is bypassed",
        ),
        (['faults=[{kind="travel", at_s=1.0, channel="drag"}]'], "does not move the cylinder"),
        (['faults=[{kind="stale", at_s=1.0, channel="lift_a"}]'], "whole A/D frame"),
        (['faults=[{kind="nan", at_s=1.0, channel="pressure"}]'], "faults.0.channel"),
    ],
)
def test_unsafe_limits_and_pointless_faults_are_refused_with_the_numbers(sets, says):
    with pytest.raises(ConfigError, match=says):
        load_experiment(EX / "freqresp.toml", ["duration_s=8", *sets])


def test_the_default_limits_pass_their_own_rule_with_the_stated_margin():
    L = load_experiment(EX / "freqresp.toml")
    sv, T = L.exp.supervisor, L.rig.loop.period
    lag = stop_lag_s(L.rig)
    assert lag == pytest.approx(
        0.0075, abs=1e-6
    )  # τ 3.5 ms + its 2 ms uncertainty + two periods + the servo's 0.2 µs
    need = _core.stop_distance(sv.max_velocity_m_s, sv.max_accel_m_s2, lag, T)
    assert need == pytest.approx(0.05184, abs=1e-5) and need <= sv.hard_travel_m - sv.soft_travel_m
    need_fe = following_stop_distance(sv.max_velocity_m_s, sv.max_accel_m_s2, sv.max_following_error_m, T)
    assert need_fe == pytest.approx(0.05625, abs=1e-6) and need_fe <= sv.hard_travel_m - sv.soft_travel_m
    assert _core.stop_distance(max_velocity_for(0.05, 30.0, lag, T), 30.0, lag, T) == pytest.approx(0.05)
    assert (sv.soft_travel_m, sv.hard_travel_m, sv.max_following_error_m) == (0.24, 0.30, 0.015)  # the rig's


def test_an_experiment_on_a_rig_with_tighter_limits_takes_them_and_may_only_tighten_further(tmp_path):
    """The limits are the rig's: the same experiment on a rig whose slide is shorter and slower
    gets that rig's travel, velocity and tank without naming them."""
    rig = (EX / "rig.toml").read_text()
    for a, b in (("soft_travel_m = 0.24 ", "soft_travel_m = 0.12 "), ("hard_travel_m = 0.30 ", "hard_travel_m = 0.18 "),
                 ("velocity_m_s = 1.5 ", "velocity_m_s = 1.0 "), ("tank_length_m = 30.0 ", "tank_length_m = 12.0 ")):  # fmt: skip
        assert a in rig
        rig = rig.replace(a, b, 1)
    (tmp_path / "rig.toml").write_text(rig)
    (tmp_path / "pluck.toml").write_text((EX / "pluck.toml").read_text())
    L = load_experiment(tmp_path / "pluck.toml")
    sv = L.exp.supervisor
    assert (sv.soft_travel_m, sv.hard_travel_m, sv.max_velocity_m_s, L.exp.tow.tank_length_m) == (
        0.12,
        0.18,
        1.0,
        12.0,
    )
    assert (
        load_experiment(
            tmp_path / "pluck.toml", ["supervisor.max_velocity_m_s=0.5"]
        ).exp.supervisor.max_velocity_m_s
        == 0.5
    )
    with pytest.raises(
        ConfigError, match=r"supervisor\.max_velocity_m_s: 1\.2 is beyond the rig's limits\.velocity_m_s = 1"
    ):
        load_experiment(tmp_path / "pluck.toml", ["supervisor.max_velocity_m_s=1.2"])
