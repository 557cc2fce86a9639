"""The digital twin through the fixed-rate loop, against the design's predictions."""

import json
import os
import signal as sig
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import wait_for_samples
from vivrig.analysis import Options, analyze, load_record
from vivrig.analysis.decay import log_decrement
from vivrig.design import design_controller, dominant_poles, from_nondimensional, predict
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"


def run(tmp_path, name, *sets, realtime=False):
    L = load_experiment(EX / f"{name}.toml", list(sets))
    out = tmp_path / f"{name}-{abs(hash(sets))}.h5"
    return L, execute(L, out, realtime=realtime), out


def steady_zeta(tmp_path, *sets):
    """ζ_s (Eq. 7 from C_lv of the software force) of a 160 s frequency-response run, over the
    cycles after the start-up transient (100 s); also returns the loaded experiment."""
    L, _, out = run(tmp_path, "freqresp", "duration_s=160", "forcing.ramp_cycles=10", *sets)
    a = analyze(load_record(out), Options(force_channel="f_ext"))
    return a.cycles["zeta"][a.cycles["t_start"] > 100.0].mean(), L


def decay(t, y):
    zeta, w_d, _ = log_decrement(t, y)
    return zeta, w_d


def channels(path):
    with h5py.File(path, "r") as f:
        return {k: f["channels"][k][...] for k in f["channels"]}, dict(f.attrs)


@pytest.mark.slow
def test_frequency_response_on_the_twin_matches_the_design_prediction(tmp_path):
    """Ideal twin, ω_n = 5, ζ_c = 0.01: measured ζ_s (Eq. 7 from C_lv) within 5e-4 of the
    sampled-loop prediction at 2…8 rad/s, and the paper's pattern: δζ linear in ω_mod."""
    omegas = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    L0 = load_experiment(EX / "freqresp.toml")
    st = from_nondimensional(L0.rig, 4.0, 0.01, 5.0)
    d = design_controller(L0.rig, st)
    pred = predict(L0.rig, d.controller, omegas)
    zs, mags = [], []
    for w in omegas:
        _, res, out = run(
            tmp_path,
            "freqresp",
            f"forcing.omega_rad_s={w}",
            "twin.ideal=true",
            "duration_s=160",
            "forcing.ramp_cycles=10",
        )
        assert res.verdict == "valid"
        a = analyze(load_record(out), Options(force_channel="f_ext"))
        steady = a.cycles["t_start"] > 100.0  # past the start-up transient (1/(ζ ω_n) ≈ 17 s)
        zs.append(a.cycles["zeta"][steady].mean())
        y0 = a.cycles["y0"][steady].mean()
        mags.append(y0 / 0.5 * abs(st.K - st.M * w**2 + 1j * st.B * w))
    zs = np.array(zs)
    np.testing.assert_allclose(zs, pred.zeta_s, atol=5e-4)
    dz = zs - 0.01
    wm = pred.omega_mod
    slope, icpt = np.polyfit(wm, dz, 1)
    assert slope < 0 and np.max(np.abs(dz - (slope * wm + icpt))) < 1e-3
    off = np.abs(np.array(omegas) - 5.0) > 0.5  # magnitude accurate away from resonance
    np.testing.assert_allclose(np.array(mags)[off], 1.0, atol=0.02)


def test_pluck_decay_matches_the_dominant_closed_loop_poles(tmp_path):
    L, res, out = run(tmp_path, "pluck", "twin.ideal=true", "duration_s=40")
    assert res.verdict == "valid"
    ch, _ = channels(out)
    t, y = ch["t"], ch["y"]
    # hold: at rest at the displacement
    hold = (t > 0.5) & (t < 1.9)
    assert np.ptp(y[hold]) < 1e-9 and y[hold].mean() == pytest.approx(0.03, rel=1e-6)
    after = t > 2.5
    zeta_meas, w_d = decay(t[after], y[after])
    st = from_nondimensional(L.rig, 4.0, 0.02, 5.0)
    dom = dominant_poles(L.rig, design_controller(L.rig, st).controller)
    assert zeta_meas == pytest.approx(dom["zeta"], rel=0.02)
    assert w_d == pytest.approx(dom["omega_d"], rel=2e-3)


def test_forced_drift_keeps_the_velocity_of_one_sign(tmp_path):
    """A drift under the sine: y_cmd = drift·t + A sin ωt in the steady part, v_cmd never
    reverses, so the backlash stays closed (the slide follows the encoder minus half the gap)."""
    _, res, out = run(tmp_path, "forced", "forcing.omega_rad_s=60", "forcing.amplitude=0.0002",
                      "forcing.drift_m_s=0.02", "duration_s=3", "forcing.ramp_cycles=2")  # fmt: skip
    assert res.verdict == "valid"
    ch, _ = channels(out)
    t, v = ch["t"], ch["v_cmd"]
    steady = (t > 0.5) & (t < 2.5)
    assert v[steady].min() > 0.005  # 0.02 − 60·0.0002 = 0.008 m/s at the slowest
    slope = np.polyfit(t[steady], ch["y_cmd"][steady], 1)[0]
    assert slope == pytest.approx(0.02, rel=0.02)
    with h5py.File(out, "r") as f:
        lag = ch["y"][steady] - f["truth/y"][...][steady]
    assert np.ptp(lag) < 1e-4 and lag.mean() == pytest.approx(5e-4, rel=0.1)  # b/2, steady


def test_forced_motion_reaches_the_commanded_amplitude_and_frequency(tmp_path):
    _, res, out = run(tmp_path, "forced", "duration_s=40", "forcing.ramp_cycles=2")
    assert res.verdict == "valid"
    rec = load_record(out)
    a = analyze(rec)
    steady = (a.cycles["t_start"] > 8) & (a.cycles["t_end"] < 32)
    assert a.cycles["y0"][steady].mean() == pytest.approx(0.05, rel=0.01)
    assert a.cycles["omega"][steady].mean() == pytest.approx(4.0, rel=1e-4)


def test_same_seed_gives_bit_identical_channels_and_another_seed_does_not(tmp_path):
    _, _, a = run(tmp_path, "tow", "duration_s=20", "seed=7")
    _, _, b = run(tmp_path, "tow", "duration_s=20", "seed=7", "twin.adc_noise_N=0.02")
    _, _, c = run(tmp_path, "tow", "duration_s=20", "seed=8")
    ca, cb, cc = channels(a)[0], channels(b)[0], channels(c)[0]
    for k in ca:
        np.testing.assert_array_equal(ca[k], cb[k])
    assert not np.array_equal(ca["lift_a"], cc["lift_a"])


def test_truth_may_differ_from_the_design_model(tmp_path):
    """A twin whose delay is 10 % longer than the design assumed: the measured ζ_s follows
    the truth, not the nominal prediction."""
    z, L = steady_zeta(
        tmp_path,
        "twin.ideal=false",
        "twin.adc_noise_N=0",
        "twin.backlash_m=0",
        "twin.encoder_step_m=0",
        "twin.adc_bits=32",
        "forcing.omega_rad_s=3",
        'twin.truth={"loop.delay_s"=0.004}',
    )
    st = from_nondimensional(L.rig, 4.0, 0.01, 5.0)
    nominal = predict(L.rig, design_controller(L.rig, st).controller, [3.0]).zeta_s[0]
    ctrl = design_controller(L.rig, st).controller
    true_pred = predict(L.truth, ctrl, [3.0]).zeta_s[0]
    assert abs(z - true_pred) < 5e-4
    # ∂δζ/∂τ = −(1 − μ)/2 · ω_mod + μ/2 · ω_n (docs/reference-rig.md), μ = M_c/M
    mu, wm = 8.0 / st.M, 5.0 * (9 / 25 - 1)
    assert z - nominal == pytest.approx(0.5e-3 * (-(1 - mu) / 2 * wm + mu / 2 * 5.0), rel=0.03)


def test_record_has_the_documented_layout(tmp_path):
    _, _, out = run(tmp_path, "freqresp", "duration_s=5")
    with h5py.File(out, "r") as f:
        assert set(f["channels"]) == {
            "t",
            "y",
            "y_cmd",
            "v_cmd",
            "lift_a",
            "lift_b",
            "lift",
            "drag",
            "f_ext",
            "f_ext_filtered",
            "u",
            "state",  # the run's phase per sample (the lifecycle)
            "p_harvest",  # a virtual harvester's power: 0 here (docs/structures.md)
        }
        assert set(f["truth"]) >= {"y", "y_c", "fluid_lift", "fluid_drag"}
        n = len(f["channels/t"])
        assert n == 5 * 400 + 1 and all(len(f["channels"][k]) == n for k in f["channels"])
        for k in (
            "config",
            "mode",
            "sample_rate_hz",
            "control_rate_hz",
            "seed",
            "verdict",
            "abort_reason",
            "timing",
            "software_version",
            "constants",
        ):
            assert k in f.attrs
        cfg = json.loads(f.attrs["config"])
        assert cfg["experiment"]["mode"] == "freqresp"
        assert json.loads(f.attrs["timing"])["compute_s"]["count"] > 0
        np.testing.assert_allclose(np.diff(f["channels/t"][...]), 1 / 400, rtol=1e-9)
        np.testing.assert_allclose(
            f["channels/lift"][...], f["channels/lift_a"][...] + f["channels/lift_b"][...]
        )


@pytest.mark.slow
def test_record_survives_a_real_kill(tmp_path):
    out = tmp_path / "killed.h5"
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vivrig.cli",
            "run",
            str(EX / "forced.toml"),
            "--out",
            str(out),
            "--realtime",
            "--set",
            "duration_s=30",
            # this test is about data surviving a kill; a loaded CI machine may miss deadlines
            "--set",
            "supervisor.max_missed_deadlines=1000000000",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    n = wait_for_samples(out, 800, p)  # ≥ 2 s of data flushed
    assert p.poll() is None, f"the run ended before it was killed: {p.stderr.read().decode()[-500:]}"
    os.kill(p.pid, sig.SIGKILL)
    p.wait()
    assert n >= 800
    rec = load_record(out)  # intact, readable, and analysable up to the kill
    # every channel is complete up to the last block the writer finished (t, resized first,
    # may already hold part of the next one when the kill lands)
    assert len(rec.t) >= 800 and rec.t[-1] > 1.9
    with h5py.File(out, "r", swmr=True) as f:  # a killed writer leaves the SWMR flag: read as SWMR
        assert f.attrs["verdict"] == "running"  # never finished: the reader can tell


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (["mode=swim"], "mode"),
        (["fluid=honey"], "fluid"),
        (["duration_s=500", "tow.speed_m_s=0.25"], "tank"),
        (["structure.m_star=-1"], "structure.m_star"),
        (["supervisor.hard_travel_m=0.1"], "hard_travel_m"),
        (['twin.truth={"loop.nope"=1}'], "twin.truth.loop.nope"),
        (["forcing"], "key=value"),
        (["mode=forced", "forcing.drift_m_s=0.01"], "forcing.drift_m_s.*soft_travel_m"),
        (["forcing.drift_m_s=0.001"], "forced motion only"),
    ],
)
def test_bad_experiments_are_refused_naming_the_key(sets, says):
    with pytest.raises(ConfigError, match=says):
        L = load_experiment(EX / "freqresp.toml", sets)
        execute(L, "/nonexistent/never.h5")


@pytest.mark.slow
def test_run_and_info_cli(tmp_path):
    out = tmp_path / "cli.h5"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "vivrig.cli",
            "run",
            str(EX / "pluck.toml"),
            "--out",
            str(out),
            "--set",
            "duration_s=10",
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0 and "verdict valid" in p.stdout
    info = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "info", str(out)], capture_output=True, text=True
    )
    assert info.returncode == 0 and "pluck" in info.stdout and "4001" in info.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "run", str(EX / "pluck.toml"), "--set", "mode=x"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "mode" in bad.stderr


@pytest.mark.slow
def test_auto_compensation_measured_on_the_twin(tmp_path):
    """Ideal twin, truth = model: the measured δζ with `auto` stays within 3e-4 over 2–8 rad/s,
    and the ζ_c = 0 pluck decays with almost no damping (the paper's controller: 0.002)."""
    for w in (2.0, 5.0, 8.0):
        z, _ = steady_zeta(
            tmp_path, f"forcing.omega_rad_s={w}", "twin.ideal=true", "design.compensation=auto"
        )
        assert abs(z - 0.01) <= 3e-4, (w, z)
    _, _, out = run(
        tmp_path,
        "pluck",
        "twin.ideal=true",
        "duration_s=40",
        "structure.zeta_c=0",
        "design.compensation=auto",
        "design.allow_unstable_controller=true",
    )
    ch, _ = channels(out)
    t, y = ch["t"], ch["y"]
    zeta_auto, _ = decay(t[t > 2.5], y[t > 2.5])
    assert abs(zeta_auto) < 3e-4


@pytest.mark.slow
def test_papers_correction_and_auto_on_the_twin(tmp_path):
    """Target ζ_s = 0.018 at ω_f = 3 rad/s (the paper reached 0.018 ± 0.003): both reach it
    within 3e-4 on the ideal twin; only `auto` keeps it at 7 rad/s."""
    from vivrig.design.correction import corrected_zeta_c, fit_line

    L0 = load_experiment(EX / "freqresp.toml")
    zc = corrected_zeta_c(fit_line(L0.rig, 4.0, 5.0), 0.018, 3.0, 5.0)
    measured = {}
    for label, sets in (
        ("paper", [f"structure.zeta_c={zc}"]),
        ("auto", ["structure.zeta_c=0.018", "design.compensation=auto"]),
    ):
        for w in (3.0, 7.0):
            measured[label, w], _ = steady_zeta(
                tmp_path, *sets, f"forcing.omega_rad_s={w}", "twin.ideal=true"
            )
    assert abs(measured["paper", 3.0] - 0.018) < 3e-4
    assert abs(measured["paper", 7.0] - 0.018) > 5e-3
    assert abs(measured["auto", 3.0] - 0.018) < 3e-4 and abs(measured["auto", 7.0] - 0.018) < 3e-4
