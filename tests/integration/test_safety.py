"""The supervisor through a stop, on the twin: the fault matrix, the limits as a set (a
property), the tow against the tank, and campaign workers that die with their parent."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vivrig import _core
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.limits import max_velocity_for, stop_lag_s
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"
DURATION, T1, T2 = 8.0, 3.0, 4.5

MODES = {
    "free": ["mode=free"],
    "forced": ["mode=forced", "forcing.amplitude=0.05", "forcing.omega_rad_s=4", "forcing.ramp_cycles=1"],
    "freqresp": ["mode=freqresp"],
    "pluck": ["mode=pluck"],
    "tow": ["mode=tow", "tow.speed_m_s=0.25"],
    "tow-water": ["mode=tow", "tow.speed_m_s=0.25", "fluid=water"],
}
# each fault kind and the check it exists to test, with how long that check may take to see it
KINDS = {
    "nan": ("non-finite value", 0.002),
    "spike": ("force overload", 0.002),
    "stale": ("stale input", 0.02),
    "deadline": ("missed deadlines", 0.03),
    "travel": ("soft travel limit", 2.0),
    "velocity": ("velocity limit", 0.5),
}


def run(tmp_path, mode, faults, *extra):
    sets = [*MODES[mode], f"duration_s={DURATION}", *extra]
    if faults:
        items = ", ".join("{" + ", ".join(f"{k}={json.dumps(v)}" for k, v in f.items()) + "}" for f in faults)
        sets.append(f"faults=[{items}]")
    L = load_experiment(EX / "freqresp.toml", sets)
    out = tmp_path / f"{mode}-{abs(hash(tuple(sets)))}.h5"
    res = execute(L, out)
    with h5py.File(out, "r") as f:
        ch = {k: f["channels"][k][...] for k in f["channels"]}
        ch |= {f"true_{k}": f["truth"][k][...] for k in f["truth"]}
        timing = json.loads(f.attrs["timing"])
    return L, res, ch, timing


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The no-fault run of each mode, for the record-identical-up-to-the-fault check."""
    d = tmp_path_factory.mktemp("ref")
    return {m: run(d, m, []) for m in MODES}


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


@pytest.mark.slow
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
    L, res, ch, timing = run(tmp_path, mode, faults)
    expected, window = KINDS[kind]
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
        ("travel", "y", "soft travel limit", "controlled stop"),
        ("travel", "lift_b", "soft travel limit", "controlled stop"),
    ],
)
def test_faults_on_every_sensor_channel(tmp_path, kind, channel, expected, action):
    L, res, ch, timing = run(tmp_path, "tow", [{"kind": kind, "at_s": T1, "channel": channel}])
    window = KINDS[kind][1]
    assert_safe_stop(L, res, ch, timing, expected, T1, window, position_fault=channel == "y")
    assert timing["supervisor_events"][0]["action"] == action


def test_a_hard_travel_breach_during_a_stop_is_an_e_stop_of_its_own(tmp_path):
    """A force trip, then the encoder drifting past the hard limit while the supervisor stops:
    it keeps watching, and the breach is an e-stop with its own reason."""
    # the encoder drifts at 0.3 m/s from 2.5 s: past the soft limit at 3.33 s, the hard at 3.5 s
    faults = [{"kind": "spike", "at_s": 3.2}, {"kind": "travel", "at_s": 2.5, "channel": "y"}]
    _, res, _, timing = run(tmp_path, "freqresp", faults)
    ev = timing["supervisor_events"]
    assert (ev[0]["cause"], ev[0]["action"]) == ("force overload", "controlled stop")
    assert (ev[-1]["cause"], ev[-1]["action"]) == ("hard travel limit", "e-stop")
    assert "then e-stop (hard travel limit)" in res.abort_reason


def test_a_truth_slower_than_the_design_brakes_harder_and_stays_inside(tmp_path):
    """The rig file says 3.5 ms of delay; the twin's drive lags 12 ms more, so at the soft
    limit more motion is in flight than the model allows for. The planner sees it in the
    following error, brakes beyond the drive's limit (recorded as emergency braking) and still
    rests inside the hard travel."""
    L, res, ch, timing = run(
        tmp_path, "forced", [{"kind": "velocity", "at_s": T1}],
        'twin.truth={"loop.delay_s"=0.0155}', "supervisor.soft_travel_m=0.07", "supervisor.hard_travel_m=0.12",
    )  # fmt: skip
    actions = [e["action"] for e in timing["supervisor_events"]]
    assert res.abort_reason.startswith("soft travel limit")
    assert "emergency braking" in actions and "e-stop" not in actions
    assert np.abs(ch["true_y"]).max() <= L.exp.supervisor.hard_travel_m


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (["supervisor.stop_time_s=100"], "supervisor.stop_time_s.*less than or equal to 2"),
        (["supervisor.stop_time_s=0.02"], r"stop_time_s >= 0\.05"),
        (["supervisor.max_velocity_m_s=3"], r"needs 171\.5 mm.*max_velocity_m_s <= 1\.5"),
        (["supervisor.soft_travel_m=0.27"], r"hard_travel_m − soft_travel_m is 30\.0 mm"),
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
    assert lag == pytest.approx(0.0055, abs=1e-6)  # τ 3.5 ms + two periods + the servo's 0.2 µs
    need = _core.stop_distance(sv.max_velocity_m_s, sv.max_accel_m_s2, lag, T)
    assert need == pytest.approx(0.04845, abs=1e-5) and need <= sv.hard_travel_m - sv.soft_travel_m
    assert _core.stop_distance(max_velocity_for(0.05, 30.0, lag, T), 30.0, lag, T) == pytest.approx(0.05)


_RIG = load_experiment(EX / "freqresp.toml").rig
LAG, PERIOD = stop_lag_s(_RIG), _RIG.loop.period


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    soft=st.floats(0.05, 0.28),
    v_max=st.floats(0.2, 3.0),
    a_max=st.floats(5.0, 120.0),
    margin_factor=st.floats(0.9, 2.0),
    stop_factor=st.floats(0.9, 20.0),
    emergency=st.floats(1.0, 3.0),
    kind=st.sampled_from(["velocity", "travel", "spike", "nan"]),
    at=st.floats(0.0, 5.0),
    amp_factor=st.floats(0.01, 1.0),
    omega_factor=st.floats(0.1, 1.1),
    forced=st.booleans(),
)
@pytest.mark.slow
def test_property_refused_or_the_stop_stays_inside_the_hard_travel(
    tmp_path,
    soft,
    v_max,
    a_max,
    margin_factor,
    stop_factor,
    emergency,
    kind,
    at,
    amp_factor,
    omega_factor,
    forced,
):
    """Random limits, motions and faults, drawn around the edge of what the rules allow (the
    margin from 0.9 to 2 times a stop from the velocity limit, the stop time from 0.9 to 20
    times the shortest the drive can make, forced motion up to 1.1 times the limits): either
    the configuration is refused, or no true or measured position passes the hard limit and
    the command is zero by the stop time."""
    margin = margin_factor * _core.stop_distance(v_max, a_max, LAG, PERIOD)
    stop_time = min(stop_factor * v_max / a_max, 2.0)
    sets = [
        f"supervisor.soft_travel_m={soft}", f"supervisor.hard_travel_m={soft + margin}",
        f"supervisor.max_velocity_m_s={v_max}", f"supervisor.max_accel_m_s2={a_max}",
        f"supervisor.stop_time_s={stop_time}", f"supervisor.emergency_decel_m_s2={a_max * emergency}",
        f"duration_s={DURATION}", f'faults=[{{kind="{kind}", at_s={at}}}]',
    ]  # fmt: skip
    if forced:
        amp = amp_factor * soft
        omega = max(omega_factor * min(v_max / amp, math.sqrt(a_max / amp)), 1.5)
        sets += [
            "mode=forced",
            f"forcing.amplitude={amp}",
            f"forcing.omega_rad_s={omega}",
            "forcing.ramp_cycles=1",
        ]
    try:
        L = load_experiment(EX / "freqresp.toml", sets)
    except ConfigError:
        assert (
            margin_factor < 1.0 + 1e-9 or stop_factor < 1.0 + 1e-9 or forced
        )  # at the edge, rounding decides
        return
    out = tmp_path / "prop.h5"
    res = execute(L, out)
    with h5py.File(out, "r") as f:
        y, y_true, v, t = (f[k][...] for k in ("channels/y", "truth/y", "channels/v_cmd", "channels/t"))
        timing = json.loads(f.attrs["timing"])
    hard = L.exp.supervisor.hard_travel_m
    assert np.abs(y_true).max() <= hard
    if not (forced and kind == "travel"):
        assert np.abs(y).max() <= hard
    if res.verdict == "aborted":
        assert np.all(v[t >= timing["trip_time"] + stop_time + 0.0025] == 0.0)


SPEEDS = [0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 7.5, 10.0]
ACCELS = [0.1, 0.5, 1.0, 2.0, 5.0]


@pytest.mark.slow
def test_tow_check_table(tmp_path):
    """Speeds 0.1–10 m/s × accelerations: each is refused, or its carriage reaches the speed
    asked for and stays inside the 30 m tank; the record's U is that speed."""
    refused = {}
    for u in SPEEDS:
        for a in ACCELS:
            need = u * u / a  # accelerate and brake
            dur = min(30.0 / u + u / a, 400.0)
            sets = ["mode=tow", f"tow.speed_m_s={u}", f"tow.accel_m_s2={a}", f"duration_s={dur}"]
            try:
                L = load_experiment(EX / "tow.toml", sets)
            except ConfigError as err:
                refused[u, a] = str(err)
                assert need > 30.0, (u, a, str(err))
                assert f"speed_m_s <= {math.sqrt(a * 30.0):.4g}" in str(err)
                continue
            assert need <= 30.0
            out = tmp_path / f"tow-{u}-{a}.h5"
            res = execute(L, out)
            assert res.verdict == "valid", res.abort_reason
            with h5py.File(out, "r") as f:
                t, speed = f["channels/t"][...], f["channels/u"][...]
                consts = json.loads(f.attrs["constants"])
                profile = json.loads(f.attrs["carriage"])
            dist = np.trapezoid(speed, t)
            assert dist <= 30.0 + 0.01 and speed.max() == pytest.approx(u, rel=1e-9)
            assert consts["U"] == pytest.approx(speed.max(), rel=1e-9)
            assert profile["distance_m"] == pytest.approx(dist, abs=0.01)
    assert (10.0, 0.5) in refused and (0.25, 0.5) not in refused
    assert len(refused) == sum(u * u / a > 30.0 for u in SPEEDS for a in ACCELS)


CAMPAIGN = """
name = "orphans"
experiment = "{exp}"
set = ["duration_s=300", "twin.ideal=true"]
repeats = 3
[matrix]
"structure.omega_n" = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5]
"""


def descendants(pid):
    out = subprocess.run(["ps", "-e", "-o", "pid=,ppid="], capture_output=True, text=True).stdout
    children = {}
    for line in out.splitlines():
        p, pp = (int(x) for x in line.split())
        children.setdefault(pp, []).append(p)
    found, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            found.append(c)
            todo.append(c)
    return found


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split(") ")[1][0] != "Z"


@pytest.mark.slow
@pytest.mark.parametrize(("executor", "min_workers"), [("serial", 0), ("processes", 2), ("dask", 2)])
def test_campaign_workers_die_with_their_parent(tmp_path, executor, min_workers):
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN.format(exp=EX / "freqresp.toml"))
    p = subprocess.Popen(
        [sys.executable, "-m", "vivrig.cli", "campaign", "run", str(camp), "--executor", executor, "--workers", "2"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline, kids = time.time() + 60, []
    while time.time() < deadline and p.poll() is None:
        kids = descendants(p.pid)
        runs = list((tmp_path / "c" / "runs").glob("*.h5")) if (tmp_path / "c" / "runs").is_dir() else []
        if len(kids) >= min_workers and runs:  # working: records are being written
            break
        time.sleep(0.2)
    assert p.poll() is None, "the campaign ended before it could be killed"
    kids = descendants(p.pid)
    assert len(kids) >= min_workers
    p.send_signal(signal.SIGKILL)
    p.wait()
    t_kill = time.time()
    while time.time() < t_kill + 5.0 and any(alive(k) for k in kids):
        time.sleep(0.1)
    left = [k for k in kids if alive(k)]
    for k in left:  # leave no orphan behind even when the test fails
        os.kill(k, signal.SIGKILL)
    assert not left, f"{executor}: {len(left)} of {len(kids)} worker processes outlived their parent by 5 s"
