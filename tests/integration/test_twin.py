"""The digital twin through the fixed-rate loop, against the design's predictions."""

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import run_cli
from runs import channels, decay, steady_zeta, twin_run
from vivrig.analysis import analyze, load_record
from vivrig.design import design_controller, dominant_poles, from_nondimensional, predict
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"


def test_pluck_decay_matches_the_dominant_closed_loop_poles(tmp_path):
    L, res, out = twin_run(tmp_path, "pluck", "twin.ideal=true", "duration_s=40")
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
    """A drift under the sine: y_cmd = drift·t + A sin ωt in the steady part, and v_cmd never
    reverses. (The backlash follows the drive's force, not its velocity: at 60 rad/s the
    sine's inertial force reverses it, and the slide stays within the gap of the encoder.)"""
    _, res, out = twin_run(tmp_path, "forced", "forcing.omega_rad_s=60", "forcing.amplitude=0.0002",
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
    assert np.max(np.abs(lag)) <= 5e-4 + 5e-7  # b/2 and half an encoder count


def test_forced_motion_reaches_the_commanded_amplitude_and_frequency(tmp_path):
    _, res, out = twin_run(tmp_path, "forced", "duration_s=40", "forcing.ramp_cycles=2")
    assert res.verdict == "valid"
    rec = load_record(out)
    a = analyze(rec)
    steady = (a.cycles["t_start"] > 8) & (a.cycles["t_end"] < 32)
    assert a.cycles["y0"][steady].mean() == pytest.approx(0.05, rel=0.01)
    assert a.cycles["omega"][steady].mean() == pytest.approx(4.0, rel=1e-4)


def test_same_seed_gives_bit_identical_channels_and_another_seed_does_not(tmp_path):
    _, _, a = twin_run(tmp_path, "tow", "duration_s=20", "seed=7")
    _, _, b = twin_run(tmp_path, "tow", "duration_s=20", "seed=7", "twin.adc_noise_N=0.02")
    _, _, c = twin_run(tmp_path, "tow", "duration_s=20", "seed=8")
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
    _, _, out = twin_run(tmp_path, "freqresp", "duration_s=5")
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


def test_run_and_info_cli(tmp_path):
    out = tmp_path / "cli.h5"
    p = run_cli("run", EX / "pluck.toml", "--out", out, "--set", "duration_s=10")
    assert p.returncode == 0 and "verdict valid" in p.stdout
    info = run_cli("info", str(out))
    assert info.returncode == 0 and "pluck" in info.stdout and "4001" in info.stdout
    bad = run_cli("run", str(EX / "pluck.toml"), "--set", "mode=x")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "mode" in bad.stderr


def test_a_tripped_run_exits_with_its_own_code_and_keeps_its_record(tmp_path):
    """Exit codes (docs/runtime.md): 0 a run to its end, 3 a supervisor's trip; before, a
    tripped run exited 0 like a good one."""
    from vivrig import exit_codes
    from vivrig.analysis.record import being_written

    out = tmp_path / "trip.h5"
    p = run_cli("run", EX / "pluck.toml", "--out", out, "--set", "duration_s=4",
                "--set", 'faults=[{kind="nan", at_s=3.0}]')  # fmt: skip
    assert p.returncode == exit_codes.TRIPPED and "verdict aborted" in p.stdout, p.stdout + p.stderr
    assert "non-finite value at t = 3.0" in p.stdout
    assert out.is_file() and not being_written(out)


def test_a_truth_key_may_be_set_as_a_dotted_path_or_a_quoted_key():
    """`twin.truth.drive.backlash_damping=…` sets that key of the truth's drive, as the quoted
    form does, even where the rig file leaves it at its default; the rest of the drive and the
    nominal rig keep theirs, and a key the rig does not have is named."""
    dotted = load_experiment(EX / "freqresp.toml", ["twin.truth.drive.backlash_damping=1e4"])
    quoted = load_experiment(EX / "freqresp.toml", ['twin.truth={"drive.backlash_damping"=1e4}'])
    for L in (dotted, quoted):
        assert L.truth.drive.backlash_damping == 1e4
        assert L.rig.drive.backlash_damping == pytest.approx(1e6)  # the design's rig: its default
        assert L.truth.drive.Kp == L.rig.drive.Kp
    with pytest.raises(ConfigError, match=r"twin.truth.drive.backlash_dampng: the rig has no key"):
        load_experiment(EX / "freqresp.toml", ["twin.truth.drive.backlash_dampng=1e4"])
