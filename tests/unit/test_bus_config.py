"""The bus's configuration and tools without a bus: the rig file's `[backend]` table, the
emulator's fault syntax, the latency test and its verdict, and the errors a user meets."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import run_cli
from vivrig.bus.emulate import emulator_config, parse_fault
from vivrig.config import read_toml, rig_from_dict
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.latency import LatencyResult
from vivrig.shipped import find


def _bus_rig(**backend):
    d = read_toml(find("vcta-bus/rig.toml"))
    d["backend"] = {**d["backend"], **backend}
    return d


def test_the_twin_is_the_default_backend_and_the_bus_rig_reads_back():
    assert rig_from_dict(read_toml(find("vcta/rig.toml"))).backend.kind == "twin"
    b = rig_from_dict(read_toml(find("vcta-bus/rig.toml"))).backend
    assert (b.kind, b.interface, b.counts_per_m, b.drive.product) == (
        "ethercat",
        "vivrig0",
        2.0e6,
        0x04020009,
    )


def _drive_with_startup(**sdo):
    return {"drive": {"position": 0, "vendor": 1, "product": 2, "startup": [{"index": 0x605A, **sdo}]}}


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"channels": ["lift_a", "lift_a", "drag", "u"]}, "each channel once"),
        ({"channels": ["lift_a", "drag", "u", "drag"]}, "lift_b required"),
        ({"channels": ["lift_a", "lift_b", "drag", "carriage"]}, "carriage"),
        ({"loop_priority": 80}, "loop_priority"),
        ({"volts_per_unit": [0.02, 0.0, 0.02, 2.0]}, "non-zero"),
        ({"counts_per_m": -1.0}, "counts_per_m"),
        ({"watchdog_s": 10.0}, "watchdog_s"),
        ({"kind": "canopen"}, "backend"),
        ({"drive": {"position": 1, "vendor": 1, "product": 2}}, "must differ"),
        ({"speed": 3}, "speed"),
        ({"mode": "cst"}, "mode"),
        ({"velocity_counts_per_m_s": 0.0}, "velocity_counts_per_m_s"),
        (_drive_with_startup(type="u8", value=300), "value 300 does not fit u8; allowed 0 to 255"),
        (_drive_with_startup(type="f32", value=1), "type"),
        (
            {"encoder": "incremental"},
            "backend.homing: an incremental encoder reads 0 wherever the drive powered on",
        ),
        ({"encoder": "optical"}, "encoder"),
        ({"encoder": "incremental", "homing": {"method": 300}}, "method"),
        ({"lead_m_per_rev": 0.005}, "state one of them: counts_per_m"),
        ({"counts_per_m": None}, "backend.counts_per_m, backend.lead_m_per_rev: state one"),
        ({"counts_per_m": None, "lead_m_per_rev": 0.0}, "lead_m_per_rev"),
    ],
)
def test_a_bad_backend_table_names_the_key_and_what_is_allowed(change, named):
    with pytest.raises(ConfigError) as err:
        rig_from_dict(_bus_rig(**change), source="rig.toml")
    assert named in str(err.value) and "rig.toml" in str(err.value)


def test_the_core_gets_each_scale_the_mode_and_the_start_up_sdos_as_the_rig_file_states_them():
    from vivrig.bus.config import EthercatBackend
    from vivrig.runtime.configure import ethercat_backend
    from vivrig.runtime.experiment import RunRequest

    b = rig_from_dict(_bus_rig()).backend
    assert isinstance(b, EthercatBackend) and b.velocity_scale == b.counts_per_m == 2.0e6  # unstated
    startup = [{"index": 0x605A, "sub": 0, "type": "i16", "value": -1}]
    d = _bus_rig(mode="csp", velocity_counts_per_m_s=1.0e5)
    d["backend"]["drive"] = {**d["backend"]["drive"], "startup": startup}
    pluck = find("vcta-bus/pluck.toml")
    L = RunRequest(read_toml(pluck), str(pluck), d, "rig.toml")
    core = ethercat_backend(L).model_dump()
    assert core["mode"] == "csp"
    assert core["scaling"]["counts_per_metre"] == 2.0e6
    assert core["scaling"]["velocity_counts_per_metre_per_second"] == 1.0e5
    assert list(core["drive"]["startup"]) == startup and core["analog"]["startup"] == ()
    # the lead instead: the core's counts are 0 until the drive's feed constant sets them, and
    # the emulator counts in a 17-bit encoder's increments at that lead
    d = _bus_rig(lead_m_per_rev=0.005)
    del d["backend"]["counts_per_m"]
    L = RunRequest(read_toml(pluck), str(pluck), d, "rig.toml")
    core = ethercat_backend(L).model_dump()
    assert core["lead"] == 0.005 and core["scaling"]["counts_per_metre"] == 0.0
    assert core["scaling"]["velocity_counts_per_metre_per_second"] == 0.0
    emu = emulator_config(L)
    assert emu["lead"] == 0.005 and emu["scaling"]["counts_per_metre"] == 2**17 / 0.005


def test_faults_parse_and_a_wrong_one_says_the_syntax():
    assert parse_fault("drive_fault@2:0x2310") == {"kind": "drive_fault", "at": 2.0, "code": 0x2310}
    assert parse_fault("jam@1.5") == {"kind": "jam", "at": 1.5}
    for bad in ("jam", "melt@1", "drop_frames@1", "drop_frames@x:3"):
        with pytest.raises(ConfigError, match="--fault"):
            parse_fault(bad)


def test_the_emulator_runs_the_rig_less_the_bus_cycle_and_refuses_a_twin_rig():
    L = load_experiment(find("vcta-bus/pluck.toml"))
    cfg = emulator_config(L)
    T = L.rig.loop.period
    # delay_substeps of the emulator's twin is the rig's 4.5 ms less one 1 ms period, less T/2
    tw = cfg["run"]["backend"]
    assert tw["kind"] == "twin"
    assert tw["delay_substeps"] / tw["substeps"] * T == pytest.approx(L.rig.loop.delay_s - T - 0.5 * T)
    with pytest.raises(ConfigError, match='kind = "ethercat"'):
        emulator_config(load_experiment(find("vcta/pluck.toml")))


def test_the_emulator_on_a_missing_interface_is_a_message_not_a_traceback():
    r = run_cli("bus", "emulate", "nosuch0", "vcta-bus/pluck.toml")
    assert r.returncode == 2
    assert "no network interface named 'nosuch0'" in " ".join(r.stderr.replace('"', "'").split())
    assert "Traceback" not in r.stderr


def _result(**kw) -> LatencyResult:
    base = dict(period_s=1e-3, count=1000, p50_s=3e-5, p99_s=6e-5, p999_s=8e-5, max_s=9e-5,
                bins=[(0.0, 1e-4, 1000)], sched_fifo=True, priority=80, mlockall=True, tolerance_s=5e-4)  # fmt: skip
    return LatencyResult(**{**base, **kw})


def test_the_latency_verdict_compares_the_tail_with_the_period_and_the_tolerance():
    assert _result().verdict[0] == "good"
    assert _result(max_s=2e-3, p999_s=4e-4).verdict[0] == "usable"
    word, why = _result(max_s=5e-3, p999_s=9e-4, sched_fifo=False).verdict
    assert word == "unsuitable" and "PREEMPT_RT" in why and "CAP_SYS_NICE" in why


def test_the_latency_test_counts_every_wake_up_at_the_rigs_rate():
    r = run_cli("latency", "--seconds", "0.3", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["count"] == 300 and d["period_s"] == 1e-3
    assert sum(b[2] for b in d["bins"]) == 300
    assert d["p50_s"] <= d["p99_s"] <= d["max_s"] * 1.0001 + 1e-12
    assert d["verdict"] in ("good", "usable", "unsuitable")


def test_a_quick_stop_gentler_than_the_supervisors_emergency_braking_is_refused(tmp_path):
    from vivrig.runtime.configure import ethercat_backend

    L = load_experiment(find("vcta-bus/pluck.toml"))
    assert ethercat_backend(L).quick_stop_decel >= L.exp.supervisor.emergency_decel_m_s2
    rig = (
        (find("vcta-bus/rig.toml"))
        .read_text()
        .replace("quick_stop_decel_m_s2 = 60.0", "quick_stop_decel_m_s2 = 20.0")
    )
    (tmp_path / "rig.toml").write_text(rig)
    (tmp_path / "pluck.toml").write_text(find("vcta-bus/pluck.toml").read_text())
    with pytest.raises(ConfigError, match="quick_stop_decel_m_s2 = 20 m/s² is below"):
        ethercat_backend(load_experiment(tmp_path / "pluck.toml"))


def _on_a_bus_rig(tmp_path, old: str, new: str):
    """The shipped bus pluck on its rig file with one text replaced."""
    rig = find("vcta-bus/rig.toml").read_text()
    assert old in rig
    (tmp_path / "rig.toml").write_text(rig.replace(old, new))
    (tmp_path / "pluck.toml").write_text(find("vcta-bus/pluck.toml").read_text())
    return tmp_path / "pluck.toml"


def test_a_drive_whose_watchdog_stop_could_reach_the_end_stops_is_refused_with_a_remedy_that_holds(tmp_path):
    """A MainDevice that dies leaves the stop to the drive: its last command held for the
    watchdog's 0.1 s and a cycle, then the quick stop. At 1.5 m/s that is 151.5 mm + 18.75 mm
    from the soft travel, against 70 mm to the end stops: refused by name, with the velocity
    limit that fits, and that limit is accepted."""
    import re

    from vivrig.runtime.limits import watchdog_coast

    L = load_experiment(find("vcta-bus/pluck.toml"))
    sv, b = L.exp.supervisor, L.rig.backend
    shipped = watchdog_coast(b.max_velocity_m_s, b.watchdog_s, L.rig.loop.period, b.quick_stop_decel_m_s2,
                             sv.max_accel_m_s2)  # fmt: skip
    assert shipped == pytest.approx(0.6 * 0.101 + 0.6**2 / 120.0)
    assert shipped <= sv.hard_travel_m - sv.soft_travel_m
    fast = "max_velocity_m_s = 1.5 "
    exp = _on_a_bus_rig(tmp_path, "max_velocity_m_s = 0.6 ", fast)
    text = exp.with_name("rig.toml").read_text().replace("velocity_m_s = 0.6 ", "velocity_m_s = 1.5 ")
    exp.with_name("rig.toml").write_text(text)
    with pytest.raises(ConfigError) as err:
        load_experiment(exp)
    msg = str(err.value)
    assert msg.startswith("backend.watchdog_s:") and "170.2 mm beyond it" in msg and "70.0 mm" in msg, msg
    v_ok = float(re.search(r"backend.max_velocity_m_s <= ([0-9.]+) m/s", msg).group(1))
    wd_ok = float(re.search(r"backend.watchdog_s <= ([0-9.]+) s", msg).group(1))
    assert 0.6 < v_ok < 0.7 and wd_ok < 0.04
    # the drive's limit and the rig's with it (the supervisor may not exceed the drive's)
    for old, new in (
        ("velocity_m_s = 1.5 ", f"velocity_m_s = {v_ok} "),
        ("watchdog_s = 0.1 ", f"watchdog_s = {wd_ok} "),
    ):
        exp.with_name("rig.toml").write_text(text.replace(old, new))
        assert load_experiment(exp).rig.backend.kind == "ethercat"


@given(
    v=st.floats(0.01, 3.0), watchdog=st.floats(1e-4, 1.0), period=st.floats(1e-4, 1e-2),
    decel=st.floats(1.0, 100.0), quick_stop=st.floats(1.0, 200.0),
)  # fmt: skip
@settings(max_examples=300, deadline=None)
def test_the_watchdog_coast_is_the_worst_end_over_every_speed_the_drive_can_be_left_at(
    v, watchdog, period, decel, quick_stop
):
    """Left at v_p, inside the soft travel at up to v or already (v² − v_p²)/(2·decel) into
    the supervisor's stop: the stated coast is the largest end over every v_p, by brute force."""
    import numpy as np

    from vivrig.runtime.limits import watchdog_coast

    vp = np.linspace(0.0, v, 2001)
    hold = watchdog + period
    ends = (v * v - vp * vp) / (2 * decel) + vp * hold + vp * vp / (2 * quick_stop)
    got = watchdog_coast(v, watchdog, period, quick_stop, decel)
    assert ends.max() <= got * (1 + 1e-9) + 1e-12
    assert got <= ends.max() + (v / 2000) * (hold + v / quick_stop + v / decel)  # one grid step's slope
