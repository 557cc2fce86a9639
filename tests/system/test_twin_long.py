"""The digital twin's long runs against the design's predictions: the frequency response, auto
compensation and the paper's damping correction measured, and a record that survives a real
kill."""

import os
import signal as sig
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import wait_for_samples
from runs import channels, decay, steady_zeta, twin_run
from vivrig.analysis import Options, analyze, load_record
from vivrig.design import design_controller, from_nondimensional, predict
from vivrig.runtime.experiment import load_experiment

ROOT = Path(__file__).resolve().parents[2]


EX = ROOT / "examples" / "vcta"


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
        _, res, out = twin_run(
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


@pytest.mark.realtime  # a real-time run, killed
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


def test_auto_compensation_measured_on_the_twin(tmp_path):
    """Ideal twin, truth = model: the measured δζ with `auto` stays within 3e-4 over 2–8 rad/s,
    and the ζ_c = 0 pluck decays with almost no damping (the paper's controller: 0.002)."""
    for w in (2.0, 5.0, 8.0):
        z, _ = steady_zeta(
            tmp_path, f"forcing.omega_rad_s={w}", "twin.ideal=true", "design.compensation=auto"
        )
        assert abs(z - 0.01) <= 3e-4, (w, z)
    _, _, out = twin_run(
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
