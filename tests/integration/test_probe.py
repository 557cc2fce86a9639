"""The reliability probe's inputs that once failed, kept as regression cases: each is now a
named error (exit 2, no traceback, the key or the problem in the message) where it was a
traceback, a silent wrong result or a destroyed input (docs/runtime.md, "The probe"). Then a
hypothesis fuzz of `--set` values, lab CSVs and record attributes: vivrig's own error or a
correct result, never anything else."""

import json
import math
import shutil

import h5py
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import run_cli
from vivrig.analysis.record import load_record
from vivrig.errors import VivrigError
from vivrig.runtime.experiment import load_experiment
from vivrig.shipped import example

PLUCK = example("vcta/pluck.toml")
SIDECAR = 'U = 0.25\nD = 0.0762\nL = 2.0\nrho = 1000.0\nmass_outside = 8.0\nm_star = 4.0\nomega_n = 5.0\namplifier = "none"\n'


def _csv(folder, t_scale=1.0, y_scale=1.0, sidecar=SIDECAR):
    """A lab CSV of 2 s of 0.3 D motion at 5 rad/s, 400 Hz, with its sidecar."""
    t = np.arange(800) / 400.0
    y = 0.3 * 0.0762 * np.sin(5.0 * t)
    lift = 2.0 * np.cos(5.0 * t)
    csv = folder / "d.csv"
    csv.write_text(
        "t,y,lift\n"
        + "".join(f"{a * t_scale},{b * y_scale},{c}\n" for a, b, c in zip(t, y, lift, strict=True))
    )
    (folder / "d.toml").write_text(sidecar)
    return csv


def _record_with(folder, record, key, value):
    p = folder / f"{key}.h5"
    shutil.copy(record, p)
    with h5py.File(p, "r+") as f:
        f.attrs[key] = value
    return p


# (what the probe did, before: how it failed, the arguments, what the message must say)
def cases(tmp, record):
    long = "a" * 300
    bus_rig = tmp / "bus-rig.toml"
    bus_rig.write_text(
        example("vcta-bus/rig.toml")
        .read_text()
        .replace("max_velocity_m_s = 0.6", "max_velocity_m_s = 0.5", 1)
    )
    bus_exp = tmp / "bus-pluck.toml"
    bus_exp.write_text(
        example("vcta-bus/pluck.toml").read_text().replace('rig = "rig.toml"', 'rig = "bus-rig.toml"')
    )
    return [
        ("analyze X --cycles X (HDF5)", "destroyed", ["analyze", record, "--cycles", record], "own input"),
        ("analyze X --cycles X (CSV)", "destroyed", ["analyze", _csv(tmp), "--cycles", tmp / "d.csv"], "own input"),
        ("--cycles .", "traceback", ["analyze", record, "--cycles", "."], "is a directory"),
        ("constants JSON that is a list", "traceback",
         ["analyze", _record_with(tmp, record, "constants", "[1, 2]")], "'constants' is JSON of type list"),
        ("timing JSON that is a list", "traceback",
         ["info", _record_with(tmp, record, "timing", "[1, 2]")], "'timing' is JSON of type list"),
        ("campaign run base.toml --out base.toml", "traceback",
         ["campaign", "run", _campaign(tmp), "--out", tmp / "base.toml"], "is a file, not a campaign folder"),
        ("a 300-character file name to analyze", "traceback", ["analyze", f"{long}.h5"], "longer than 255 bytes"),
        ("a 300-character experiment name", "traceback", ["run", f"{long}.toml"], "longer than 255 bytes"),
        ("a NUL byte in a rig path", "traceback", ["run", _nul_rig(tmp)], "cannot hold a NUL"),
        ("a CSV with t in ms", "silent wrong (ω = 0.004, C_m = 874 932)",
         ["analyze", _csv(_fresh(tmp, "ms"), t_scale=1e3)], "t looks like ms"),
        ("a CSV with y in mm", "silent wrong (A/D = 654)",
         ["analyze", _csv(_fresh(tmp, "mm"), y_scale=1e3)], "y looks like mm"),
        ("a sidecar with m_star = 1e308", "silent wrong",
         ["analyze", _csv(_fresh(tmp, "big"), sidecar=SIDECAR.replace("m_star = 4.0", "m_star = 1e308"))],
         "m_star: Input should be less than or equal to 10000"),
        ("duration_s = 1e300", "746 MB in 20 s", ["run", PLUCK, "--set", "duration_s=1e300"], "duration_s"),
        ("duration_s = 1e-9", "a 1-sample record marked valid", ["run", PLUCK, "--set", "duration_s=1e-9"],
         "duration_s"),
        ("soft 9.9 m, hard 10 m, a 5 m pluck", "accepted",
         ["run", PLUCK, "--set", "supervisor.soft_travel_m=9.9", "--set", "supervisor.hard_travel_m=10",
          "--set", "pluck.displacement_m=5"], "beyond the rig's limits"),
        ("a drive acceleration of 100 m/s²", "accepted",
         ["run", PLUCK, "--set", "supervisor.max_accel_m_s2=100"], "beyond the rig's limits.accel_m_s2"),
        ("a 1e6 m tank", "accepted", ["run", example("vcta/tow.toml"), "--set", "tow.tank_length_m=1e6"],
         "beyond the rig's limits.tank_length_m"),
        ("a supervisor velocity above the bus drive's limit", "accepted",
         ["run", bus_exp, "--set", "supervisor.max_velocity_m_s=0.55"], "the drive's written limit"),
        ("--compensation auto at ω_n = 35 rad/s", "traceback",
         ["design", example("vcta/rig.toml"), "--m-star", "4", "--zeta", "0.02", "--omega-n", "35",
          "--compensation", "auto"], "allowed with auto: omega_n <= 30"),
    ]  # fmt: skip


def _campaign(tmp):
    p = tmp / "base.toml"
    p.write_text(f'name = "b"\nexperiment = "{PLUCK.as_posix()}"\n[matrix]\n"structure.zeta_c" = [0.01]\n')
    return p


def _fresh(tmp, name):
    d = tmp / name
    d.mkdir()
    return d


def _nul_rig(tmp):
    p = tmp / "nul.toml"
    p.write_text('rig = "ri\\u0000g.toml"\nmode = "pluck"\n')
    return p


def test_every_input_that_once_failed_is_now_a_named_error(tmp_path, record):
    before = {p: p.read_bytes() for p in (record, PLUCK)}
    table = []
    for what, was, args, says in cases(tmp_path, record):
        p = run_cli(*args)
        ok = (
            p.returncode == 2
            and "Traceback" not in p.stderr + p.stdout
            and says in " ".join(p.stderr.split())
        )
        table.append((what, was, "named error" if ok else f"exit {p.returncode}: {p.stderr[-300:]}"))
    failed = [row for row in table if row[2] != "named error"]
    assert not failed, failed
    assert all(p.read_bytes() == b for p, b in before.items())  # no input was touched
    assert (tmp_path / "d.csv").read_text().startswith("t,y,lift\n")


KEYS = ["duration_s", "seed", "structure.m_star", "structure.zeta_c", "structure.omega_n", "pluck.displacement_m",
        "pluck.hold_s", "supervisor.soft_travel_m", "supervisor.max_velocity_m_s", "supervisor.stop_time_s",
        "twin.adc_bits", "fluid", "mode", "design.compensation", "tow.speed_m_s", "forcing.amplitude"]  # fmt: skip
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(lambda v: repr(v) if math.isfinite(v) else str(v)),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(
        ["true", "[]", "[1, 2]", "{}", '"x"', "water", "air", "-0", "1e308", "1e-320", "nan", "inf"]
    ),
    st.text(max_size=8),
)


@settings(max_examples=150, deadline=None)
@given(sets=st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=3))
def test_fuzz_set_values_are_refused_by_name_or_accepted_and_checked(sets):
    """Random `--set` values on the pluck: a VivrigError, or a request whose every limit passed
    its checks (a run of it is what the other tests make)."""
    try:
        L = load_experiment(PLUCK, [f"{k}={v}" for k, v in sets])
    except VivrigError:
        return
    sv = L.exp.supervisor
    assert 1.0 <= L.exp.duration_s <= 86_400.0
    assert sv.soft_travel_m < sv.hard_travel_m <= L.rig.limits.hard_travel_m
    assert abs(L.exp.pluck.displacement_m) < sv.soft_travel_m


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    t_scale=st.sampled_from([1.0, 1e3, 1e-3, -1.0, 0.0]),
    y_scale=st.sampled_from([1.0, 1e3, 1e2, 1e-6, np.nan]),
    rows=st.integers(0, 900),
)
def test_fuzz_lab_csvs_are_refused_by_name_or_read_in_si(tmp_path, t_scale, y_scale, rows):
    csv = _csv(tmp_path, t_scale, y_scale)
    lines = csv.read_text().splitlines()[: rows + 1]
    csv.write_text("\n".join(lines) + "\n")
    try:
        rec = load_record(csv)
    except VivrigError:
        return
    step = np.median(np.diff(rec.t)) if len(rec.t) > 1 else 0.0025
    assert 1e-5 <= step <= 0.2  # what is read is seconds
    assert np.nanmax(np.abs(rec.y - np.nanmean(rec.y))) <= 5 * rec.constants.D  # and metres


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    key=st.sampled_from(["constants", "timing", "inline", "config", "mode"]),
    value=st.one_of(
        st.sampled_from(["[1]", "3", "null", '"x"', "{", "", "{}", '{"U": "fast"}', '{"D": -1}']),
        st.dictionaries(st.text(max_size=5), st.floats(allow_nan=False), max_size=3).map(json.dumps),
    ),
)
def test_fuzz_record_attributes_are_refused_by_name_or_read(tmp_path, record, key, value):
    p = _record_with(tmp_path, record, key, value)
    for verb in ("analyze", "info"):
        got = run_cli(verb, p)
        assert got.returncode in (0, 2) and "Traceback" not in got.stderr + got.stdout, (verb, got.stderr)
