"""The supervisor as a property and at scale: random limits either refused or every stop inside
the hard travel, the tow against the tank's length, and campaign workers that die with their
parent."""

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
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from runs import DURATION
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.limits import required_margin, stop_lag_s
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]


EX = ROOT / "examples" / "vcta"


T1, T2 = 3.0, 4.5  # the faults' times [s] in each DURATION-long run


_RIG = load_experiment(EX / "freqresp.toml").rig


LAG, PERIOD = stop_lag_s(_RIG), _RIG.loop.period


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    soft=st.floats(0.05, 0.2),
    v_max=st.floats(0.2, 1.5),
    a_max=st.floats(5.0, 30.0),
    following=st.floats(0.002, 0.015),
    margin_factor=st.floats(0.9, 2.0),
    stop_factor=st.floats(0.9, 20.0),
    emergency=st.floats(1.0, 2.0),
    extra_periods=st.integers(0, 100),
    kind=st.sampled_from(["velocity", "travel", "spike", "nan"]),
    at=st.floats(0.0, 5.0),
    amp_factor=st.floats(0.01, 1.0),
    omega_factor=st.floats(0.1, 1.1),
    forced=st.booleans(),
)
def test_property_refused_or_the_stop_stays_inside_the_hard_travel(
    tmp_path, soft, v_max, a_max, following, margin_factor, stop_factor, emergency, extra_periods, kind, at,
    amp_factor, omega_factor, forced,
):  # fmt: skip
    """Random limits inside the rig's, motions and faults, drawn around the edge of what the
    rules allow (the margin from 0.9 to 2 times the larger of the two stop rules, the stop time
    from 0.9 to 20 times the shortest the drive can make, forced motion up to 1.1 times the
    limits), on a twin whose drive lags 0 to 100 ms (up to 29 times τ) more than its rig file says: either the
    configuration is refused, or no true or measured position passes the hard limit and the
    command is zero by the stop time."""
    margin = margin_factor * required_margin(v_max, a_max, LAG, PERIOD, following)
    stop_time = min(stop_factor * v_max / a_max, 2.0)
    sets = [
        f"supervisor.soft_travel_m={soft}", f"supervisor.hard_travel_m={soft + margin}",
        f"supervisor.max_velocity_m_s={v_max}", f"supervisor.max_accel_m_s2={a_max}",
        f"supervisor.max_following_error_m={following}",
        f"supervisor.stop_time_s={stop_time}", f"supervisor.emergency_decel_m_s2={a_max * emergency}",
        f"duration_s={DURATION}", f'faults=[{{kind="{kind}", at_s={at}}}]',
        f'twin.truth={{"loop.delay_s"={_RIG.loop.delay_s + extra_periods * PERIOD}}}',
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
            margin_factor < 1.0 + 1e-9
            or stop_factor < 1.0 + 1e-9
            or forced
            or soft + margin > _RIG.limits.hard_travel_m
        )  # at the edge (rounding decides), or beyond the rig's own travel
        event("refused")
        return
    event("ran")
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
