"""Runs that several test files make: a shipped experiment on the twin with its record, the
supervisor's fault runs, a campaign's jobs, a rig-free run. Shared here so that a test moved
between tiers (tests/{unit,integration,system}) keeps the one definition."""

import json
from pathlib import Path

import h5py

from vivrig.analysis import Options, analyze, load_h5, load_record
from vivrig.analysis.decay import log_decrement
from vivrig.campaign import Job
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples" / "vcta"
FR = str(EX / "freqresp.toml")
FREE = EX / "free.toml"


def twin_run(tmp_path, name, *sets, realtime=False):
    """The shipped experiment `name` with `sets`, recorded: (request, result, record path)."""
    L = load_experiment(EX / f"{name}.toml", list(sets))
    out = tmp_path / f"{name}-{abs(hash(sets))}.h5"
    return L, execute(L, out, realtime=realtime), out


def steady_zeta(tmp_path, *sets):
    """ζ_s (Eq. 7 from C_lv of the software force) of a 160 s frequency-response run, over the
    cycles after the start-up transient (100 s); also returns the loaded experiment."""
    L, _, out = twin_run(tmp_path, "freqresp", "duration_s=160", "forcing.ramp_cycles=10", *sets)
    a = analyze(load_record(out), Options(force_channel="f_ext"))
    return a.cycles["zeta"][a.cycles["t_start"] > 100.0].mean(), L


def decay(t, y):
    """ζ and ω_d of a free decay, by the logarithmic decrement."""
    zeta, w_d, _ = log_decrement(t, y)
    return zeta, w_d


def channels(path):
    """A record's channels and its attributes."""
    with h5py.File(path, "r") as f:
        return {k: f["channels"][k][...] for k in f["channels"]}, dict(f.attrs)


# the supervisor's runs: every mode, DURATION long, with faults injected
DURATION = 8.0
MODES = {
    "free": ["mode=free"],
    "forced": ["mode=forced", "forcing.amplitude=0.05", "forcing.omega_rad_s=4", "forcing.ramp_cycles=1"],
    "freqresp": ["mode=freqresp"],
    "pluck": ["mode=pluck"],
    "tow": ["mode=tow", "tow.speed_m_s=0.25"],
    "tow-water": ["mode=tow", "tow.speed_m_s=0.25", "fluid=water"],
}


def supervised_run(tmp_path, mode, faults, *extra):
    """A run in `mode` with `faults` (dicts of the `faults` key): (request, result, measured
    and true channels, timing)."""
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


ANALYSIS = {"force_channel": "f_ext", "skip_s": 8.0}


def freqresp_jobs(omegas=(3.0, 4.0, 7.0)):
    """A campaign's jobs: 30 s frequency-response runs at each ω."""
    return [
        Job(f"w={w}", FR, ("duration_s=30", f"forcing.omega_rad_s={w}", "forcing.amplitude=10"), ANALYSIS)
        for w in omegas
    ]


def summaries(rows):
    """Per run, its summary as text: NaN (C_lv in still air) compares equal to itself."""
    return json.dumps({r["name"]: r["summary"] for r in rows}, sort_keys=True)


def rig_free(tmp_path: Path, name: str, *sets: str):
    """A rig-free run of the shipped free-vibration experiment: (record, path)."""
    out = tmp_path / f"{name}.h5"
    res = execute(load_experiment(FREE, ["twin.rig_free=true", *sets]), out)
    assert res.verdict == "valid"
    return load_h5(out), out


def vivrig(*args, check=True):
    """`vivrig ARGS` from the project's root, in this process; with `check`, it must succeed."""
    from conftest import run_cli

    p = run_cli(*args, cwd=ROOT)
    if check:
        assert p.returncode == 0, p.stderr
    return p
