"""Two-axis virtual structures (docs/structures.md, "Two axes"): each axis's pluck against its
own structure, the forced figure-eight and crescent, the supervisor on both axes, the orbit
analysis on exact signals, the refusals, and free vibration in water with f_x = 2 f_y."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import run_cli
from vivrig.analysis.orbit import analyze_orbit, inline_view
from vivrig.analysis.record import Constants, Record, load_record
from vivrig.errors import ConfigError, DataError
from vivrig.experiments import two_axis
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

D = 0.0762


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("two_axis")


def test_a_one_axis_pluck_is_unchanged_by_an_in_line_axis_at_rest(folder):
    """The cross-flow axis of a two-axis run with its in-line axis at rest is the one-axis run:
    the loop and the twin step the axes independently, and only the A/D noise draws differ."""
    sets = ["structure.m_star=8", "design.compensation=auto", "duration_s=10", "twin.ideal=true"]
    one = execute(load_experiment(find("vcta/pluck.toml"), sets), folder / "one.h5")
    two = execute(
        load_experiment(find("vcta/pluck.toml"), [*sets, "structure.inline={frequency_ratio=2.0}"]),
        folder / "two.h5",
    )
    assert one.verdict == two.verdict == "valid"
    with h5py.File(folder / "one.h5") as a, h5py.File(folder / "two.h5") as b:
        assert "x" not in a["channels"] and "x" in b["channels"]
        assert np.abs(a["channels/y"][...] - b["channels/y"][...]).max() < 1e-12
        assert np.abs(b["channels/x"][...]).max() < 1e-12


@pytest.mark.parametrize(("phase", "shape"), [(0.0, "figure-eight"), (90.0, "crescent")])
def test_forced_motion_at_2w_and_w_draws_the_orbit_the_analysis_names(folder, phase, shape):
    o = two_axis.forced_orbit(folder, phase)
    assert o["shape"] == shape
    assert o["f_x_over_f_y"] == pytest.approx(2.0, abs=1e-3)
    assert abs(o["phase_deg"] - phase) < 2.0
    assert o["A_x_D"] == pytest.approx(o["set_A_x_D"], rel=0.01)
    assert o["A_y_D"] == pytest.approx(o["set_A_y_D"], rel=0.01)


def _record(y, x, t) -> Record:
    c = Constants(U=0.25, D=D, L=2.0, rho=1000.0, mass_outside=8.0, m_star=4.0, omega_n=5.0)
    return Record(t=t, y=y, x=x, lift=np.zeros_like(t), drag=np.zeros_like(t), constants=c)


@pytest.mark.parametrize(
    ("x_of", "shape", "theta"),
    [
        (lambda w, t: 0.1 * D * np.sin(2 * w * t + math.radians(30)), "figure-eight", 30.0),
        (lambda w, t: 0.1 * D * np.sin(2 * w * t - math.radians(170)), "figure-eight", -170.0),
        (lambda w, t: 0.1 * D * np.sin(2 * w * t + math.radians(75)), "crescent", 75.0),
        (lambda w, t: 0.2 * D * np.sin(w * t + math.radians(60)), "ellipse", None),
        (lambda w, t: 0.2 * D * np.sin(w * t + math.radians(178)), "line", None),
        (lambda w, t: 0.005 * D * np.sin(2 * w * t), "cross-flow only", None),
    ],
)
def test_the_orbit_analysis_names_exact_orbits(x_of, shape, theta):
    w = 3.0
    t = np.arange(0.0, 120.0, 1 / 400)
    y = 0.8 * D * np.sin(w * t + 0.4)
    # the phase is against the cross-flow motion's own: shift x with it
    x = x_of(w, t + 0.4 / w) + 0.05 * D
    o = analyze_orbit(_record(y, x, t))
    assert o.shape == shape
    assert o.A_y_D == pytest.approx(0.8, rel=1e-3)
    assert o.x_mean_D == pytest.approx(0.05, abs=1e-3)
    if theta is not None:
        assert o.phase_deg == pytest.approx(theta, abs=0.2)
        assert o.frequency_ratio == pytest.approx(2.0, rel=2e-3)


def test_the_orbit_analysis_needs_an_in_line_channel():
    t = np.arange(0.0, 10.0, 1 / 400)
    r = Record(t=t, y=np.sin(t), lift=np.zeros_like(t), constants=_record(t, t, t).constants)
    with pytest.raises(DataError, match="not a two-axis record"):
        analyze_orbit(r)
    with pytest.raises(DataError, match="not a two-axis record"):
        inline_view(r)


def test_an_in_line_runaway_stops_both_axes_inside_their_hard_travel(folder):
    """A drifting in-line encoder: it runs away from the in-line command, so the in-line
    following error trips, the cross-flow axis stops with it (`the other axis stopped`), and
    neither true position passes its hard travel."""
    L = load_experiment(find("vcta/tow.toml"), [
        "fluid=water", "structure.omega_n=3.44", "design.compensation=auto",
        "structure.inline={frequency_ratio=2.0}", "duration_s=40",
        'faults=[{kind="travel", at_s=20.0, channel="x"}]',
    ])  # fmt: skip
    res = execute(L, folder / "runaway.h5")
    assert res.verdict == "aborted" and res.abort_reason.startswith("following error")
    events = res.timing["supervisor_events"]
    assert [(e["axis"], e["cause"]) for e in events[:2]] == [
        ("x", "following error"),
        ("y", "the other axis stopped"),
    ]
    assert events[1]["t"] - events[0]["t"] <= 1e-3 + 1e-12
    sv = L.exp.supervisor
    with h5py.File(folder / "runaway.h5") as f:
        t, x, y = (f[k][...] for k in ("channels/t", "truth/x", "truth/y"))
        v, vx = f["channels/v_cmd"][...], f["channels/vx_cmd"][...]
    assert np.abs(x).max() <= sv.inline_hard_travel_m and np.abs(y).max() <= sv.hard_travel_m
    done = t >= res.timing["trip_time"] + sv.stop_time_s + 0.0025
    assert done.any() and np.all(v[done] == 0.0) and np.all(vx[done] == 0.0)


def _rig_without_inline(tmp_path: Path) -> Path:
    text = find("vcta/rig.toml").read_text()
    start = text.index("[inline]")
    end = text.index("[load_cells]")
    (tmp_path / "rig.toml").write_text(text[:start] + text[end:])
    exp = find("vcta/pluck.toml").read_text()
    (tmp_path / "pluck.toml").write_text(exp)
    return tmp_path / "pluck.toml"


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (["forcing.inline_amplitude_m=0.01", "mode=forced"], "forcing.inline_amplitude_m"),
        (["pluck.inline_displacement_m=0.01"], "pluck.inline_displacement_m: an in-line pluck needs"),
        (["structure.inline={}", "pluck.inline_displacement_m=0.12"], "supervisor.inline_soft_travel_m"),
        (
            ["structure.inline={}", "supervisor.inline_hard_travel_m=0.12"],
            "inline_hard_travel_m − inline_soft",
        ),
        (
            ["structure.inline={}", "supervisor.inline_hard_travel_m=0.09"],
            "must exceed supervisor.inline_soft",
        ),
        (
            [
                "structure.inline={}",
                "mode=forced",
                "forcing.amplitude=0.02",
                "forcing.inline_amplitude_m=0.12",
            ],
            "forcing.inline_amplitude_m: forced motion of 0.12 m",
        ),
        (["structure.inline={}", "mode=free", "twin.rig_free=true"], "a rig-free run is cross-flow only"),
        (["structure.inline={frequency_ratio=0}"], "structure.inline.frequency_ratio"),
        (['faults=[{kind="nan", at_s=1.0, channel="x"}]'], "no [structure.inline]"),
    ],
)
def test_impossible_two_axis_requests_are_refused_by_name(sets, says):
    with pytest.raises(ConfigError) as err:
        load_experiment(find("vcta/pluck.toml"), sets)
    assert says in str(err.value)


def test_a_rig_without_an_in_line_axis_and_a_bus_refuse_two_axes(tmp_path):
    with pytest.raises(ConfigError, match=r"has no \[inline\] table"):
        load_experiment(_rig_without_inline(tmp_path), ["structure.inline={}"])
    with pytest.raises(ConfigError, match="the EtherCAT backend drives one axis"):
        load_experiment(find("vcta-bus/freqresp.toml"), ["structure.inline={}"])


@pytest.mark.parametrize("m_star", [4.0, 8.0])
def test_free_vibration_in_water_with_f_x_twice_f_y_draws_a_figure_eight(folder, m_star):
    """At V_rn ≈ 6 with ζ_c = 0.005: the in-line axis follows the wake's drag at twice the
    cross-flow frequency in a figure-eight, the cross-flow response is the one-axis one, and
    A_x is what the model's fluctuating drag drives against the in-line structure and the
    flow's damping, to first order."""
    o = two_axis.water_orbit(folder, m_star)
    assert o["shape"] == "figure-eight"
    assert o["f_x_over_f_y"] == pytest.approx(2.0, abs=0.01)
    assert o["A_y_D"] == pytest.approx(o["one_axis_A_y_D"], rel=0.01)
    assert 0.9 < o["A_y_D"] < 1.3
    assert o["A_x_D"] == pytest.approx(o["predicted_A_x_D"], rel=0.15)
    assert o["x_mean_D"] > 0  # the mean drag pushes downstream


def _vivrig(*args: str):
    return run_cli(*args)


def test_analyze_reports_the_orbit_and_the_in_line_axis(folder):
    path = folder / "water_two_4.h5"
    if not path.exists():
        two_axis.water_orbit(folder, 4.0)
    res = _vivrig("analyze", str(path), "--json")
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert got["orbit"]["shape"] == "figure-eight"
    res = _vivrig("analyze", str(path), "--axis", "x", "--json")
    assert res.returncode == 0, res.stderr
    x = json.loads(res.stdout)["summary"]
    # the in-line axis's cycles are at twice the cross-flow frequency
    assert x["omega"]["mean"] == pytest.approx(4 * math.pi * got["orbit"]["f_y_hz"], rel=0.02)
    assert x["A_D"]["mean"] == pytest.approx(got["orbit"]["A_x_D"], rel=0.1)
    assert load_record(path).extra["inline"]["frequency_ratio"] == 2.0
    res = _vivrig("analyze", str(path), "--axis", "z")
    assert res.returncode == 2 and "allowed: y (cross-flow) or x (in-line)" in res.stderr
    assert "Traceback" not in res.stderr


def test_design_reports_the_in_line_axis_design_beside_the_cross_flow_one():
    """`vivrig design EXPERIMENT` with [structure.inline]: the in-line axis's own design, for its
    structure on the rig's in-line axis, stable, with its δζ where `auto` puts it (< 1e-3)."""
    res = _vivrig("design", str(find("vcta/pluck.toml")), "--json", "--set", "structure.m_star=8",
                  "--set", "design.compensation=auto", "--set", "structure.inline={frequency_ratio=2.0}")  # fmt: skip
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    x = got["inline"]
    assert x["stable"] and x["structure"]["omega_n"] == pytest.approx(10.0)
    assert x["structure"]["M"] == pytest.approx(got["structure"]["M"])
    assert max(abs(v) for v in x["prediction"]["delta_zeta"]) < 1e-3
    # the in-line rig's heavier slide: its design is its own, not the cross-flow one's copied
    assert x["controller"] != got["controller"]


LAG = 0.0075  # the stop lag of both axes on the reference rig, with its 2 ms of delay uncertainty (docs/runtime.md)


def test_both_axes_of_the_reference_rig_plan_their_stops_with_the_same_lag():
    from vivrig.config import inline_rig, load_rig
    from vivrig.runtime.limits import stop_lag_s

    rig = load_rig(find("vcta/rig.toml"))
    assert stop_lag_s(rig) == pytest.approx(LAG, abs=1e-6)
    assert stop_lag_s(inline_rig(rig)) == pytest.approx(LAG, abs=1e-6)
