"""Post-processing: synthetic records with known coefficients, and bad input."""

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import run_cli
from vivrig.analysis import Constants, Options, Record, analyze, load_csv, load_record
from vivrig.errors import DataError

ROOT = Path(__file__).resolve().parents[2]

C = Constants(U=0.25, D=0.0762, L=2.0, rho=1000.0, mass_outside=8.0, m_star=4.0, omega_n=5.0)
PD = C.dynamic_pressure_area
MD = C.rho * C.volume


def synth(
    y0=0.08, w=5.2, C_lv=0.3, C_la=-2.0, fs=400.0, dur=100.0, C_d=1.8, noise=0.0, harm=0.0,
    env=None, seed=0, t0=0.0,
):  # fmt: skip
    """A record whose fluid force has exactly the given coefficients against y = y0 sin ωt,
    as the load cells report it: F_w + F_i with F_i = −M_c ÿ."""
    rng = np.random.default_rng(seed)
    t = t0 + np.arange(0, dur, 1 / fs)
    e = np.ones_like(t) if env is None else env(t)
    y = y0 * e * np.sin(w * t)
    Fw = PD * e * (-C_la * np.sin(w * t) + C_lv * np.cos(w * t)) + PD * harm * np.sin(3 * w * t + 0.4)
    ydd = np.gradient(np.gradient(y, t), t) if env is not None else -y0 * w**2 * np.sin(w * t)
    lift = Fw - C.mass_outside * ydd
    drag = PD * C_d + 0.2 * PD * np.sin(2 * w * t)
    if noise:
        y = y + noise * y0 * rng.normal(size=t.size)
        lift = lift + noise * PD * abs(C_la) * rng.normal(size=t.size)
    return Record(t=t, y=y, lift=lift, drag=drag, lift_a=lift / 2, lift_b=lift / 2, constants=C)


def test_pure_harmonics_recover_every_coefficient():
    w, y0, clv, cla = 5.2, 0.08, 0.3, -2.0
    s = analyze(synth(y0, w, clv, cla)).summary
    tol = 1e-4
    assert s["A_D"][0] == pytest.approx(y0 / C.D, rel=tol)
    assert s["omega"][0] == pytest.approx(w, rel=1e-6)
    assert s["omega_f"][0] == pytest.approx(w, rel=1e-4)
    assert s["C_lv"][0] == pytest.approx(clv, rel=tol)
    assert s["C_la"][0] == pytest.approx(cla, rel=tol)
    assert s["C_l"][0] == pytest.approx(math.hypot(clv, cla), rel=tol)
    assert s["phi_deg"][0] == pytest.approx(math.degrees(math.atan2(clv, -cla)), abs=0.01)
    cm = -2 * cla * C.U**2 / (math.pi * C.D * w**2 * y0)  # Eq. 6
    assert s["C_m"][0] == pytest.approx(cm, rel=tol)
    zeta = C.L * C.D * C.U**2 * clv / (4 * w * y0 * C.omega_n * C.volume * C.m_star)  # Eq. 7
    assert s["zeta"][0] == pytest.approx(zeta, rel=tol)
    assert s["C_d"][0] == pytest.approx(1.8, rel=1e-6)
    assert s["F_c"][0] == pytest.approx(1.0, abs=1e-9)
    assert s["Re"][0] == pytest.approx(0.25 * 0.0762 / 1e-6)
    assert s["V_rn"][0] == pytest.approx(2 * math.pi * 0.25 / (5.0 * 0.0762))
    assert s["V_rm"][0] == pytest.approx(2 * math.pi * 0.25 / (w * 0.0762), rel=1e-6)
    assert s["V_f"][0] == pytest.approx(2 * math.pi * 0.25 / (w * 0.0762), rel=1e-4)
    assert s["omega_a"][0] == pytest.approx(5.0 * math.sqrt(4 / (4 + cm)), rel=tol)


def test_a_cycles_force_gives_the_structure_it_sustains():
    """A fluid force F_w = M ÿ + c ẏ + k y (M = m* ρ∇) on y = y0 sin ωt is what drives a
    structure of stiffness k and damping c: k_eff and c_eff recover them, off resonance too,
    and ζ is Eq. 7's c/(2 ω_n M)."""
    M = C.m_star * MD
    for w, k, c in ((5.2, 1.3 * M * 25.0, 0.9), (3.0, 0.7 * M * 25.0, 2.5)):
        t = np.arange(0, 100, 1 / 400.0)
        y, yd, ydd = 0.05 * np.sin(w * t), 0.05 * w * np.cos(w * t), -0.05 * w * w * np.sin(w * t)
        fw = M * ydd + c * yd + k * y
        r = Record(t=t, y=y, lift=fw - C.mass_outside * ydd, constants=C)
        s = analyze(r).summary
        assert s["k_eff"][0] == pytest.approx(k, rel=1e-4)
        assert s["c_eff"][0] == pytest.approx(c, rel=1e-4)
        assert s["zeta"][0] == pytest.approx(c / (2 * C.omega_n * M), rel=1e-4)


def test_noise_and_higher_harmonics_stay_within_one_percent_of_c_l():
    """5 % noise on y and lift, and a third harmonic of 30 % of C_la in the lift."""
    a = analyze(synth(noise=0.05, harm=0.6, seed=3))
    s = a.summary
    cl = math.hypot(0.3, 2.0)
    assert s["C_lv"][0] == pytest.approx(0.3, abs=0.01 * cl)
    assert s["C_la"][0] == pytest.approx(-2.0, abs=0.01 * cl)
    assert s["A_D"][0] == pytest.approx(0.08 / C.D, rel=0.01)
    assert a.n_cycles > 60


def test_slowly_varying_amplitude_is_tracked_cycle_by_cycle():
    def env(t):
        return 1.0 + 0.1 * np.sin(2 * np.pi * t / 100.0)

    a = analyze(synth(env=env))
    mid = 0.5 * (a.cycles["t_start"] + a.cycles["t_end"])
    np.testing.assert_allclose(a.cycles["A_D"], 0.08 / C.D * env(mid), rtol=2e-3)
    np.testing.assert_allclose(a.cycles["C_lv"] / env(mid), 0.3, rtol=5e-3)


@pytest.mark.parametrize("phi", [-179.0, -150.0, -90.0, -30.0, 0.0, 30.0, 90.0, 150.0, 179.0])
def test_lift_at_any_phase_including_sign_flips(phi):
    cl = 1.5
    clv, cla = cl * math.sin(math.radians(phi)), -cl * math.cos(math.radians(phi))
    s = analyze(synth(C_lv=clv, C_la=cla)).summary
    assert s["C_lv"][0] == pytest.approx(clv, abs=2e-4)
    assert s["C_la"][0] == pytest.approx(cla, abs=2e-4)
    d = (s["phi_deg"][0] - phi + 180) % 360 - 180
    assert abs(d) < 0.02


def test_drag_mean_is_recovered():
    assert analyze(synth(C_d=1.234)).summary["C_d"][0] == pytest.approx(1.234, rel=1e-6)


@settings(max_examples=25, deadline=None)
@given(
    y0=st.floats(0.005, 0.15),
    w=st.floats(2.0, 9.0),
    phi=st.floats(-179.0, 179.0),
    cl=st.floats(0.05, 4.0),
)
def test_property_random_amplitude_frequency_phase(y0, w, phi, cl):
    clv, cla = cl * math.sin(math.radians(phi)), -cl * math.cos(math.radians(phi))
    s = analyze(synth(y0=y0, w=w, C_lv=clv, C_la=cla, dur=60.0)).summary
    assert s["A_D"][0] == pytest.approx(y0 / C.D, rel=1e-3)
    assert s["omega"][0] == pytest.approx(w, rel=1e-5)
    assert s["C_lv"][0] == pytest.approx(clv, abs=1e-3 * cl + 1e-4)
    assert s["C_la"][0] == pytest.approx(cla, abs=1e-3 * cl + 1e-4)


def test_inertial_correction_removes_the_known_mass_term_exactly():
    r = synth(C_lv=0.0, C_la=0.0, C_d=0.0)  # the load cells see only F_i = −M_c ÿ
    s = analyze(r).summary
    assert abs(s["C_lv"][0]) < 1e-6 and abs(s["C_la"][0]) < 1e-4
    # ignoring the mass would report the cylinder's own inertia as added mass
    r.constants = C.model_copy(update={"mass_outside": 0.0})
    cm = analyze(r).summary["C_m"][0]
    assert cm == pytest.approx(C.mass_outside / MD, rel=1e-3)


def test_pure_damping_force_gives_negative_clv():
    """Sign convention: a force −c ẏ takes energy out, so C_lv < 0 and ζ = −c/(2 ω_n M)."""
    t = np.arange(0, 80, 1 / 400)
    w, y0, c = 5.0, 0.05, 30.0
    y = y0 * np.sin(w * t)
    F = -c * y0 * w * np.cos(w * t)
    lift = F + C.mass_outside * y0 * w**2 * np.sin(w * t)
    s = analyze(Record(t=t, y=y, lift=lift, constants=C)).summary
    assert s["C_lv"][0] < 0
    assert s["zeta"][0] == pytest.approx(-c / (2 * C.omega_n * C.m_star * MD), rel=1e-3)


def test_end_force_correlation_is_not_inflated_by_inertia():
    rng = np.random.default_rng(7)
    r = synth()
    n = r.t.size
    common = np.cos(5.2 * r.t) * 2.0
    ind_a, ind_b = rng.normal(size=n), rng.normal(size=n)
    from scipy import signal

    b = signal.butter(2, 1.5, fs=400, output="sos")
    ind_a, ind_b = signal.sosfilt(b, ind_a) * 40, signal.sosfilt(b, ind_b) * 40
    inertia = -0.5 * C.mass_outside * (-0.08 * 5.2**2 * np.sin(5.2 * r.t))
    r.lift_a = common + ind_a + inertia
    r.lift_b = common + ind_b + inertia
    a = analyze(r)
    sel = (r.t >= a.steady_window_s[0]) & (r.t <= a.steady_window_s[1])
    want = np.corrcoef((common + ind_a)[sel], (common + ind_b)[sel])[0, 1]
    assert a.summary["F_c"][0] == pytest.approx(want, abs=0.05)
    assert a.summary["F_c"][0] < 0.9


def test_start_up_ramp_and_carriage_acceleration_are_skipped():
    def env(t):
        return np.clip(t / 20.0, 0.0, 1.0)

    r = synth(env=env, dur=100.0)
    a = analyze(r)
    assert a.steady_window_s[0] > 17.0  # the first cycles below 90 % of the steady amplitude
    r2 = synth()
    r2.u = np.interp(r2.t, [0, 10, 90, 100], [0.0, 0.25, 0.25, 0.0])
    a2 = analyze(r2)
    assert a2.steady_window_s[0] >= 9.8 and a2.steady_window_s[1] <= 90.2


def test_too_few_steady_cycles_is_refused():
    with pytest.raises(DataError, match="cycles"):
        analyze(synth(dur=4.0))
    with pytest.raises(DataError, match="steady cycles"):
        analyze(synth(dur=30.0, env=lambda t: np.clip(t / 25.0, 0.0, 1.0)), Options(min_cycles=20))


def _rec(**kw):
    t = np.arange(0, 30, 1 / 400)
    base = dict(t=t, y=0.05 * np.sin(5 * t), lift=np.cos(5 * t), constants=C)
    base.update(kw)
    return Record(**base)


@pytest.mark.parametrize(
    ("kw", "says"),
    [
        (
            {"y": np.where(np.arange(12000) == 77, np.nan, 0.05 * np.sin(5 * np.arange(12000) / 400))},
            "non-finite",
        ),
        (
            {"t": np.concatenate([np.arange(0, 10, 1 / 400), 12 + np.arange(0, 20, 1 / 400)])},
            "uneven sampling",
        ),
        ({"t": np.arange(0, 30, 1 / 400)[::-1]}, "times must increase"),
        ({"t": np.arange(0, 0.1, 1 / 400), "y": np.zeros(40), "lift": np.zeros(40)}, "too short"),
        ({"lift": np.ones(11)}, "samples, expected"),
    ],
)
def test_bad_arrays_are_refused_with_the_problem_named(kw, says):
    with pytest.raises(DataError, match=says):
        _rec(**kw)


def test_records_that_do_not_oscillate_are_refused():
    t = np.arange(0, 30, 1 / 400)
    with pytest.raises(DataError, match="does not oscillate"):
        analyze(Record(t=t, y=np.zeros_like(t), lift=np.zeros_like(t), constants=C))
    noise = np.random.default_rng(0).normal(size=t.size)
    with pytest.raises(DataError, match="does not oscillate"):
        analyze(Record(t=t, y=noise, lift=noise, constants=C))


def _write_csv(tmp_path: Path, r: Record, cols=("t", "y", "lift", "lift_a", "lift_b", "drag")) -> Path:
    p = tmp_path / "DATA.csv"
    np.savetxt(
        p,
        np.column_stack([getattr(r, c) for c in cols]),
        delimiter=",",
        header=",".join(cols),
        comments="",
    )
    return p


def test_csv_with_sidecar_and_cli_overrides(tmp_path):
    r = synth(dur=40.0)
    p = _write_csv(tmp_path, r)
    sidecar = "U = 0.25\nD = 0.0762\nL = 2.0\nrho = 1000.0\nmass_outside = 8.0\nm_star = 4.0\nomega_n = 5.0\n"
    (tmp_path / "DATA.toml").write_text(sidecar)
    # the synthetic forces went through no amplifier, and a CSV must say so
    with pytest.raises(DataError, match="say how the load-cell forces were filtered"):
        load_csv(p)
    assert load_csv(p, {"amplifier": "none"}).constants.amplifier == "none"
    flagged = run_cli("analyze", str(p), "--json", "--amplifier", "none")  # fmt: skip
    assert flagged.returncode == 0 and json.loads(flagged.stdout)["n_cycles"] > 20
    (tmp_path / "DATA.toml").write_text(sidecar + 'amplifier = "none"\n')
    rec = load_csv(p)
    assert rec.constants.U == 0.25
    assert load_csv(p, {"U": 0.3}).constants.U == 0.3
    cyc = tmp_path / "cycles.csv"
    out = run_cli("analyze", str(p), "--json", "--cycles", str(cyc), "--omega-n", "6", check=True)  # fmt: skip
    j = json.loads(out.stdout)
    keys = {"A_D", "omega", "omega_f", "C_lv", "C_la", "C_l", "phi_deg", "C_m", "zeta", "C_d",
            "F_c", "Re", "V_rn", "V_rm", "V_f", "omega_a", "k_eff", "c_eff", "P_harvest"}  # fmt: skip
    assert set(j["summary"]) == keys and j["n_cycles"] > 20
    assert j["summary"]["V_rn"]["mean"] == pytest.approx(2 * math.pi * 0.25 / (6.0 * 0.0762))
    assert j["summary"]["C_lv"]["mean"] == pytest.approx(0.3, rel=1e-3)
    table = np.loadtxt(cyc, delimiter=",", skiprows=1)
    assert table.shape[0] == j["n_cycles"]
    human = run_cli("analyze", str(p))
    assert human.returncode == 0 and "C_lv" in human.stdout


@pytest.mark.parametrize(
    ("content", "sidecar", "says"),
    [
        ("t,y\n0,1\n", None, "missing column"),
        ("time_h,y,lift\n0,1,2\n", '[columns]\nt = {name = "time_h", unit = "h"}\n', "unit 'h' is not a time unit"),
        ("t,y,lift\n0,1,2\n", '[columns]\ny = "y_mm"\n', "names column 'y_mm', which the header lacks"),
        ("a,b,lift\n0,1,2\n", '[columns]\nt = "a"\ny = "a"\n', "a is mapped to more than one channel"),
        ("t,y,lift\n0,1,2\n", '[columns]\nz = "a"\n', "columns.z: Extra inputs"),
        ("t,y,lift\n0,1,x\n", None, "malformed CSV"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)), "U = 0.25\n", "D: missing"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = 0.25\nD = -1\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\n", "D: Input should be greater than or equal to 0.001"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = 0.25\nD = 0.0762\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\namplifier_cutoff_hz = 33\n",
         "amplifier_cutoff_hz and amplifier_order go together"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = 0.25\nD = 0.0762\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\n", "say how the load-cell forces were filtered"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = 0.25\nD = 0.0762\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\namplifier = \"none\"\namplifier_cutoff_hz = 33\namplifier_order = 3\n",
         "contradicts amplifier_cutoff_hz"),
        ("t,y,lift,lift\n0,1,2,3\n", None, "lift appear more than once"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = 0.25\nD = true\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\namplifier = \"none\"\n", "D: Input should be a valid number"),
        ("t,y,lift\n" + "".join(f"{i / 400},{math.sin(i / 80)},{math.cos(i / 80)}\n" for i in range(400)),
         "U = \"0.25\"\nD = 0.0762\nL = 2\nrho = 1000\nmass_outside = 8\nm_star = 4\nomega_n = 5\namplifier = \"none\"\n", "U: Input should be a valid number"),
    ],
)  # fmt: skip
def test_bad_csv_is_a_clear_message_without_traceback(tmp_path, content, sidecar, says):
    p = tmp_path / "DATA.csv"
    p.write_text(content)
    if sidecar is not None:
        (tmp_path / "DATA.toml").write_text(sidecar)
    with pytest.raises(DataError, match=says):
        load_csv(p)
    out = run_cli("analyze", str(p))
    assert out.returncode == 2 and "Traceback" not in out.stderr and says.split(":")[0] in out.stderr


def test_hdf5_run_record_is_read_as_documented(tmp_path):
    r = synth(dur=40.0)
    p = tmp_path / "RUN.h5"
    with h5py.File(p, "w") as f:
        g = f.create_group("channels")
        for name in ("t", "y", "lift", "lift_a", "lift_b", "drag"):
            g[name] = getattr(r, name)
        f.attrs["constants"] = json.dumps(C.model_dump())
        f.attrs["mode"] = "free"
    rec = load_record(p)
    assert rec.extra["mode"] == "free"
    assert analyze(rec).summary["C_lv"][0] == pytest.approx(0.3, rel=1e-3)


def test_corrupt_or_incomplete_hdf5_is_refused(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5 at all" * 10)
    with pytest.raises(DataError, match="not a readable HDF5"):
        load_record(bad)
    p = tmp_path / "nochan.h5"
    with h5py.File(p, "w") as f:
        f.create_group("channels")["t"] = np.arange(100.0)
    with pytest.raises(DataError, match="channels/y"):
        load_record(p)
    with pytest.raises(DataError, match="unknown file type"):
        load_record(tmp_path / "x.txt")


def test_skip_s_drops_a_known_start_up_transient():
    a = analyze(synth(), Options(skip_s=30.0))
    assert a.cycles["t_start"].min() >= 30.0
    assert a.n_cycles < analyze(synth()).n_cycles
    assert a.summary["C_lv"][0] == pytest.approx(0.3, rel=1e-3)


def _twin_record(tmp_path, name, *sets):
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    out = tmp_path / f"{name}.h5"
    execute(load_experiment(ROOT / "examples" / "vcta" / f"{name}.toml", list(sets)), out)
    return out


def test_the_analysis_follows_the_records_mode(tmp_path):
    """A frequency-response record is analysed on its software force by default, and 'lift'
    is refused with the reason (it read ζ = 1.9e-5, φ = 180°); a free record has no f_ext; a
    pluck record gets its logarithmic decrement and backbone instead of Eq. 7."""
    fr = _twin_record(tmp_path, "freqresp", "duration_s=60", "twin.ideal=true")
    default = analyze(load_record(fr))
    explicit = analyze(load_record(fr), Options(force_channel="f_ext"))
    assert default.summary["zeta"] == explicit.summary["zeta"]
    assert default.summary["zeta"][0] == pytest.approx(0.02, abs=2e-3)  # ζ_c 0.01 + the line's δζ at 3 rad/s
    with pytest.raises(DataError, match="driven by its software force"):
        analyze(load_record(fr), Options(force_channel="lift"))
    tow = _twin_record(tmp_path, "tow", "duration_s=20")
    with pytest.raises(DataError, match="tow record has no software force"):
        analyze(load_record(tow), Options(force_channel="f_ext"))
    pl = _twin_record(tmp_path, "pluck", "duration_s=30", "twin.ideal=true")
    with pytest.raises(DataError, match="logarithmic decrement"):
        analyze(load_record(pl))
    out = run_cli("analyze", str(pl), "--json")
    j = json.loads(out.stdout)
    assert j["mode"] == "pluck" and j["cycles"] > 10
    from vivrig.design import design_controller, dominant_poles, from_nondimensional
    from vivrig.runtime.experiment import load_experiment

    rig = load_experiment(ROOT / "examples" / "vcta" / "pluck.toml").rig
    dom = dominant_poles(rig, design_controller(rig, from_nondimensional(rig, 4.0, 0.02, 5.0)).controller)
    assert j["zeta"] == pytest.approx(dom["zeta"], rel=0.02)
    backbone = np.array([b["omega_rad_s"] for b in j["backbone"]])
    assert np.ptp(backbone) / backbone.mean() < 2e-3  # linear structure: a flat backbone


def test_a_csv_and_the_hdf5_record_of_one_run_give_the_same_coefficients(tmp_path):
    """A free-vibration run in water, exported as CSV with its amplifier stated in the sidecar,
    analyses as its HDF5 record does (within 1 %). Stated as "none", the 33 Hz amplifier's lag
    is left in, and C_lv moves by far more: the bias the sidecar rule exists to stop."""
    rec_path = _twin_record(tmp_path, "free", "duration_s=90")
    with h5py.File(rec_path, "r") as f:
        cols = ("t", "y", "lift", "lift_a", "lift_b", "drag", "u")
        data = np.column_stack([f["channels"][c][...] for c in cols])
        consts = json.loads(f.attrs["constants"])
    csv = tmp_path / "RUN.csv"
    np.savetxt(csv, data, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
    sidecar = "".join(f"{k} = {v!r}\n" for k, v in consts.items())
    (tmp_path / "RUN.toml").write_text(sidecar)
    opts = Options(skip_s=30.0)
    h5 = analyze(load_record(rec_path), opts).summary
    from_csv = analyze(load_record(csv), opts).summary
    for k in ("A_D", "C_lv", "C_la", "zeta", "C_d", "F_c"):
        assert from_csv[k][0] == pytest.approx(h5[k][0], rel=0.01), k
    unstated = {k: v for k, v in consts.items() if not k.startswith("amplifier")}
    (tmp_path / "RUN.toml").write_text(
        "".join(f"{k} = {v!r}\n" for k, v in unstated.items()) + 'amplifier = "none"\n'
    )
    biased = analyze(load_record(csv), opts).summary
    assert abs(biased["C_lv"][0] - h5["C_lv"][0]) > 0.2 * abs(h5["C_lv"][0])


def test_a_labs_csv_with_its_own_names_and_units(tmp_path):
    """time_s, y_mm, lift_kN and a column of the lab's own: mapped by the sidecar's [columns]
    (or the CLI's --column), converted to SI, and analysed exactly as the SI file; the lab's
    column is averaged per cycle into the output where asked."""
    r = synth(dur=40.0)
    si = _write_csv(tmp_path, r)
    sidecar = 'U = 0.25\nD = 0.0762\nL = 2.0\nrho = 1000.0\nmass_outside = 8.0\nm_star = 4.0\nomega_n = 5.0\namplifier = "none"\n'
    (tmp_path / "DATA.toml").write_text(sidecar)
    lab = tmp_path / "lab" / "RUN.csv"
    lab.parent.mkdir()
    temp = 18.0 + 0.01 * r.t
    cols = np.column_stack([r.t, r.y * 1e3, r.lift / 1e3, temp, np.zeros_like(r.t)])
    np.savetxt(lab, cols, delimiter=",", header="time_s,y_mm,lift_kN,water_temp_C,spare", comments="")
    mapping = '[columns]\nt = "time_s"\ny = {name = "y_mm", unit = "mm"}\nlift = {name = "lift_kN", unit = "kN"}\ncarry = ["water_temp_C"]\n'
    (lab.parent / "RUN.toml").write_text(sidecar + mapping)
    ref = analyze(load_csv(si)).summary
    got = analyze(load_csv(lab))
    for k in ("A_D", "C_lv", "C_la", "zeta"):
        assert got.summary[k][0] == pytest.approx(ref[k][0], rel=1e-9), k
    mids = 0.5 * (got.cycles["t_start"] + got.cycles["t_end"])
    np.testing.assert_allclose(got.cycles["mean_water_temp_C"], 18.0 + 0.01 * mids, atol=1e-3)
    (lab.parent / "RUN.toml").write_text(sidecar)  # the same mapping from the command line
    cyc = tmp_path / "cycles.csv"
    p = run_cli("analyze", str(lab), "--json", "--cycles", str(cyc),
         "--column", "t=time_s", "--column", "y=y_mm:mm", "--column", "lift=lift_kN:kN", "--carry", "water_temp_C")  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["summary"]["C_lv"]["mean"] == pytest.approx(ref["C_lv"][0], rel=1e-9)
    assert "mean_water_temp_C" in cyc.read_text().splitlines()[0]
