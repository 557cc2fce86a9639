"""Benchmarks (not timed tests). Run: `.venv/bin/python benchmarks/run.py [analysis|twin|realtime]`
(or `make bench` for all).

twin      simulated-time throughput of a 600 s free-vibration run with the full twin (noise,
          quantization, backlash), in simulated seconds per wall second, against
          scipy.signal.dlsim on the identical sampled closed-loop LTI system in the same process.
record    the whole user path: `vivrig run` of a 3 600 s free-vibration record written to HDF5
          (chunked, shuffled, deflated channels), in simulated seconds per wall second, beside
          the same run drained without recording in the same process; the record's size.
water     a 100 s free-vibration tow in water (wake model, added mass) against the same run
          in air in the same process: throughput in simulated seconds per wall second, and
          the fluid model's cost per control tick.
calibration  the water model's peak free-vibration A/D (m* = 4, auto compensation, peak over
          ω_n = 3.5–4.25 rad/s) against Govardhan & Williamson (2006) over ζ = 0.002–0.2 and
          Re = 3 000–30 000 (tests/system/test_water.py asserts these within 10 %).
realtime  the loop at 1 kHz for 60 s on the wall clock: period jitter and compute per tick.
demo      the full `vivrig demo` as a user types it, into a fresh folder: wall time and the folder's
          size (targets 60 s on 2 cores and 100 MB), beside the bare twin's 600 s run in the same
          process for the machine's speed that day.
monitor   the live monitor: its server's CPU at 1 kHz with 12 channels and 5 clients (clients in
          another process; the same feed without clients as the baseline), the display
          latency in Chromium from the run's time stamp to the drawn frame during a real-time
          twin run, and the loop's compute per tick with the monitor on against off.
bus       plucks over the emulated EtherCAT bus (a veth pair in a network namespace, the
          emulator in its own process, the loop on ethercrab) against the same pluck on the
          in-process twin: ζ and ω_d of each, their spread over the runs, and the bus's round
          trips and folded exchanges. Needs root (docs/bus.md).
bus-bringup
          100 bring-ups in a row (`vivrig bus commission`, half on each emulated drive) with
          both cores kept busy: failures and PDU retries counted. Needs root (docs/bus.md).
veth      raw-socket round trips over the veth pair the bus tests use (an echo in the namespace,
          5 000 frames at 1.25 kHz), with the sender at ordinary priority, at SCHED_FIFO 80,
          and at SCHED_FIFO 80 with the kernel's ksoftirqd threads raised to SCHED_FIFO 95: what
          real-time priority does to a frame on this kernel (docs/bus.md, Timing). Needs root.
structures  the nonlinear virtual structures (cubic, piecewise, quadratic + Coulomb + harvester)
          in the twin benchmark's run: throughput against the linear structure's in the same
          process (target >= 80 %), and the accuracy checks of docs/structures.md.
water-features  the water model against published free-vibration features: the end of
          synchronization against m*, the lower branch, the paper's V_r = 5.5 and 6.25 forced zero
          crossings (docs/fluid-models.md, "Against published measurements");
          `--set water.KEY=VALUE` runs it with other model parameters.
wake-oscillator  the candidate the water model was chosen against: Facchinetti et al.'s (2004) wake
          oscillator on the same ideal structure, with its published γ = 0.8 and refitted γ = 0.3,
          swept at m* = 4 and 10 and over mass–damping (docs/fluid-models.md).
soak      a real-time run for 30 minutes (VIVRIG_SOAK_MINUTES) with the monitor open in Chromium
          and three more WebSocket clients: the run process's RSS growth (goal: none beyond 1 %),
          its CPU, and the loop's overruns and missed deadlines over time.
margins   a design's gain and phase margins read off its frequency grid against python-control's
          `stability_margins` on the same response, in the same process.
adaptive  adaptive campaigns (a GP choosing each next run) against a uniform grid and a Sobol
          design of the same sizes, all fitted with the same GP, on the twin: the forced map
          C_lv(A*, V_r) against a 195-run reference (RMS error, C_lv = 0 contour error in A*), and
          the free response A*(V_rn) at two ζ_c against a 62-run reference; runs each design needs
          to reach 0.05, over 5 seeds (VIVRIG_ADAPTIVE_SEEDS). benchmarks/adaptive.py.
fidelity-card  the water model's fidelity card measured anew (rig-free tows at m* = 1, 2.4, 4, 20,
          a forced point and a two-axis tow; 6 s here, printed as wall_s) beside the shipped card;
          `--write` replaces the shipped card (python/vivrig/experiments/fidelity_card.json).
cli       start-up of `vivrig --version` and `vivrig --help` as a user types them (a new Python
          process each), beside a bare `python -c pass` in the same run: target under 0.3 s.

analysis  cycles analysed per second on a 100 000-cycle record, and the time for a whole
          campaign's records (200 runs × 100 s at 400 Hz) on one core, with a baseline in
          the same process: scipy.signal.sosfiltfilt of the same samples (the unavoidable
          cost of zero-phase filtering), so the figure is a ratio robust to machine noise.
"""

from __future__ import annotations

import os

# one BLAS thread: the benchmarks pin one core, where idle OpenBLAS threads spinning after a
# numpy call would take ~6 % of it from the loop being measured
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import signal

from vivrig.analysis import Constants, Record, analyze

C = Constants(U=0.25, D=0.0762, L=2.0, rho=1000.0, mass_outside=8.0, m_star=4.0, omega_n=5.0)


def synth(n_samples: int, w: float, fs: float = 400.0, seed: int = 0) -> Record:
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) / fs
    y = 0.08 * np.sin(w * t) + 1e-4 * rng.normal(size=n_samples)
    lift = 0.5 * np.sin(w * t + 0.3) + 8.0 * 0.08 * w**2 * np.sin(w * t)
    return Record(
        t=t,
        y=y,
        lift=lift,
        lift_a=lift / 2,
        lift_b=lift / 2,
        drag=np.full(n_samples, 2.0),
        constants=C,
    )


def best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_analysis() -> dict:
    fs = 400.0
    w = 2 * math.pi * 8.0  # 8 Hz: 100 000 cycles in 12 500 s = 5e6 samples
    big = synth(int(100_000 / 8.0 * fs), w)
    t_big = best_of(lambda: analyze(big), 2)
    n_cyc = analyze(big).n_cycles_total
    base_sos = signal.butter(4, 20.0, fs=fs, output="sos")
    t_base = best_of(lambda: [signal.sosfiltfilt(base_sos, big.y) for _ in range(5)], 2)

    run = synth(int(100 * fs), 2 * math.pi * 0.8)
    t_run = best_of(lambda: analyze(run), 5)
    return {
        "cycles_per_s_100k_record": n_cyc / t_big,
        "record_100k_cycles_s": t_big,
        "baseline_sosfiltfilt_5ch_s": t_base,
        "ratio_to_filter_baseline": t_big / t_base,
        "one_run_100s_400Hz_s": t_run,
        "campaign_200_runs_s": 200 * t_run,
        "target_campaign_s": 5.0,
    }


def bench_twin(duration: float = 600.0) -> dict:
    """The full twin (noise, quantization, backlash) at its default internal rate (the
    reference rig's 3.5 ms delay needs one step per control period: the rate dlsim steps the
    closed loop at), and at two steps per period, against dlsim on the 24-state sampled closed
    loop, all in this process."""
    from vivrig.design import design_controller, from_nondimensional, sampled_closed_loop
    from vivrig.runtime.experiment import load_experiment

    sets = [f"duration_s={duration}", "mode=free"]
    L1 = load_experiment("examples/vcta/pluck.toml", sets)
    L2 = load_experiment("examples/vcta/pluck.toml", [*sets, "twin.substeps=2"])
    st = from_nondimensional(L1.rig, 4.0, 0.02, 5.0)
    cl = sampled_closed_loop(L1.rig, design_controller(L1.rig, st).controller)
    n = round(duration / L1.rig.loop.period)
    u = np.random.default_rng(0).normal(size=(n, 2)) * 0.01
    sys_d = (np.asarray(cl.A), np.asarray(cl.B), np.asarray(cl.C), np.asarray(cl.D), cl.dt)
    # interleaved, so that the machine's slow spells fall on both sides of the ratio alike
    t1s, t2s, tds = [], [], []
    for _ in range(5):
        t1s.append(_sim_wall(L1))
        t2s.append(_sim_wall(L2))
        tds.append(best_of(lambda: signal.dlsim(sys_d, u), 1))
    t1, t2, t_dlsim = min(t1s), min(t2s), min(tds)
    pair_ratios = sorted(d / a for d, a in zip(tds, t1s, strict=True))
    return {
        "sim_seconds": duration,
        "twin_wall_s": t1,
        "twin_x_realtime": duration / t1,
        "twin_speedup_over_dlsim": t_dlsim / t1,
        "twin_speedup_over_dlsim_per_pair": pair_ratios,
        "twin_2_steps_per_period_x_realtime": duration / t2,
        "twin_2_steps_per_period_speedup_over_dlsim": t_dlsim / t2,
        "dlsim_wall_s": t_dlsim,
        "dlsim_x_realtime": duration / t_dlsim,
        "closed_loop_states_dlsim": int(np.asarray(cl.A).shape[0]),
        "targets": {"x_realtime": 5000, "speedup_over_dlsim": 50},
    }


STRUCTURE_VARIANTS = {
    "cubic": ["structure.spring.kind=cubic", "structure.spring.k3_over_k1_per_m2=100"],
    "piecewise": ["structure.spring.kind=piecewise", "structure.spring.breaks_m=[-0.02, 0.02]",
                  "structure.spring.stiffness_ratios=[4.0, 1.0, 4.0]"],
    "damping laws": ["structure.damper.quadratic_N_s2_m2=2", "structure.damper.coulomb_N=0.1",
                     "structure.damper.zeta_harvester=0.01"],
}  # fmt: skip


def bench_structures(duration: float = 600.0) -> dict:
    """The nonlinear structures' throughput in the twin benchmark's 600 s free-vibration run,
    against the linear structure's in the same process (interleaved, best of 5), and every
    accuracy check of docs/structures.md (`vivrig.experiments.structures.run_all`)."""
    from vivrig.experiments.structures import run_all
    from vivrig.runtime.experiment import load_experiment

    sets = [f"duration_s={duration}", "mode=free"]
    exp = "examples/vcta/pluck.toml"
    linear = load_experiment(exp, sets)
    variants = {k: load_experiment(exp, [*sets, *v]) for k, v in STRUCTURE_VARIANTS.items()}
    walls: dict[str, list[float]] = {"linear": [], **{k: [] for k in variants}}
    for _ in range(5):
        walls["linear"].append(_sim_wall(linear))
        for k, L in variants.items():
            walls[k].append(_sim_wall(L))
    t_lin = min(walls["linear"])
    checks = run_all()
    two = checks["two_axis"]
    for o in (two["figure_eight"], two["crescent"], *two["water"]):
        o.pop("path")  # the report's orbit figure draws these; a benchmark prints numbers
    return {
        "sim_seconds": duration,
        "linear_x_realtime": duration / t_lin,
        "throughput_against_linear": {k: t_lin / min(walls[k]) for k in variants},
        "target_throughput_against_linear": 0.8,
        "checks": checks,
    }


WATER_SETS: list[str] = []  # `water-features|calibration --set water.KEY=VALUE …`: other model parameters


def bench_wake_oscillator() -> dict:
    """Facchinetti et al.'s wake oscillator (`vivrig.experiments.wake_oscillator`) through the
    water-features sweeps at m* = 4 and 10, and its peak A* against mass–damping at m* = 4."""
    from vivrig.experiments import wake_oscillator as wo

    t0 = time.perf_counter()
    out: dict = {}
    for gamma in (wo.GAMMA, 0.3):
        out[f"gamma={gamma:g}"] = {
            "sweeps": {
                "4": wo.sweep(4.0, (5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 14.0), gamma=gamma),
                "10": wo.sweep(10.0, (4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 8.0, 9.0, 10.0, 11.0), gamma=gamma),
            },
            "griffin": wo.peak_against_mass_damping((0.002, 0.01, 0.05, 0.1, 0.2), gamma=gamma),
        }
    out["wall_s"] = time.perf_counter() - t0
    return out


def bench_water_features() -> dict:
    """The water model against published features: rig-free sweeps at
    m* = 1, 2.4, 4 and 10 (the end of synchronization, the lower branch's response and
    frequency) and the forced map's zero crossings at the paper's V_r = 5.5 and 6.25
    (`vivrig.experiments.water_features.run_all`), and the six features of docs/fluid-models.md
    beside the literature, from rest and displaced over two seeds
    (`vivrig.experiments.literature_features.measure`)."""
    from vivrig.experiments.literature_features import measure
    from vivrig.experiments.water_features import run_all

    t0 = time.perf_counter()
    out = run_all(sets=tuple(WATER_SETS))
    with tempfile.TemporaryDirectory() as tmp:
        out["literature_features"] = measure(Path(tmp), sets=tuple(WATER_SETS))
    out["sets"] = WATER_SETS
    out["wall_s"] = time.perf_counter() - t0
    return out


def bench_fidelity_card(write: bool = False) -> dict:
    """The water model's fidelity card measured anew (`vivrig.experiments.fidelity_card`), beside
    the shipped card's values; with `--write`, the shipped card replaced by these."""
    import tempfile
    from datetime import date
    from pathlib import Path

    from vivrig import __version__
    from vivrig.experiments import fidelity_card as fc

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        twin = fc.measure(Path(d))
    out = {"measured_on": date.today().isoformat(), "version": __version__,
           "command": "benchmarks/run.py fidelity-card --write", "twin": twin}  # fmt: skip
    if write:
        path = Path(fc.__file__).with_name(fc.CARD_FILE)
        path.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return out | {"shipped": fc.measured()["twin"], "wall_s": time.perf_counter() - t0}


def _drain_all(runner, chunk: int) -> None:
    """Drain a started runner to its end, as `execute` does, into nowhere."""
    while not runner.is_done():
        while runner.drain(chunk).shape[0]:
            pass
    while runner.drain(chunk).shape[0]:
        pass


def _sim_wall(L) -> float:
    from vivrig.runtime.configure import CHUNK
    from vivrig.runtime.run import runner_for

    runner, _ = runner_for(L)
    t0 = time.perf_counter()
    runner.start()
    _drain_all(runner, CHUNK)
    return time.perf_counter() - t0


def bench_record(duration: float = 3600.0) -> dict:
    """The whole user path, `vivrig run` of a free-vibration record written to HDF5, against
    the same run drained without recording, interleaved in this process; and the same
    command as a user types it, process start-up included."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    sets = [f"duration_s={duration}", "mode=free"]
    L = load_experiment("examples/vcta/pluck.toml", sets)
    recs, bares = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        for _ in range(3):
            bares.append(_sim_wall(L))
            t0 = time.perf_counter()
            execute(L, out)
            recs.append(time.perf_counter() - t0)
        size = out.stat().st_size
        cli = [sys.executable, "-m", "vivrig.cli", "run", "examples/vcta/pluck.toml", "--out", str(out)]
        cli += [a for s in sets for a in ("--set", s)]
        t0 = time.perf_counter()
        subprocess.run(cli, check=True, capture_output=True)
        t_cli = time.perf_counter() - t0
    t_rec, t_bare = min(recs), min(bares)
    return {
        "sim_seconds": duration,
        "record_x_realtime": duration / t_rec,
        "bare_twin_x_realtime": duration / t_bare,
        "record_over_bare_wall": t_rec / t_bare,
        "cli_x_realtime": duration / t_cli,
        "record_mb_per_1000_s": size / 1e6 / duration * 1000.0,
        "target_record_x_realtime": 5000,
    }


def bench_water(duration: float = 100.0) -> dict:
    from vivrig.runtime.experiment import load_experiment

    sets = [f"duration_s={duration}", "structure.omega_n=4.0"]
    water = load_experiment("examples/vcta/free.toml", sets)
    air = load_experiment("examples/vcta/free.toml", [*sets, "fluid=air"])
    t_w = min(_sim_wall(water) for _ in range(5))
    t_a = min(_sim_wall(air) for _ in range(5))
    ticks = duration / water.rig.loop.period
    return {
        "sim_seconds": duration,
        "water_wall_s": t_w,
        "water_x_realtime": duration / t_w,
        "air_x_realtime": duration / t_a,
        "water_cost_per_tick_ns": (t_w - t_a) / ticks * 1e9,
        "target_x_realtime": 2000,
    }


def bench_calibration() -> dict:
    import tempfile
    from pathlib import Path

    from vivrig.campaign import Job, run_jobs

    cases = [(0.002, 1e-6), (0.01, 1e-6), (0.05, 1e-6), (0.1, 1e-6), (0.2, 1e-6), (0.01, 6.35e-6),
             (0.01, 0.635e-6)]  # fmt: skip
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for zeta, nu in cases:
            truth = [f"twin.truth={{'cylinder.nu' = {nu}}}"] if nu != 1e-6 else []
            jobs = [Job(f"wn{wn}", "examples/vcta/free.toml",
                        ("duration_s=120", f"structure.zeta_c={zeta}", f"structure.omega_n={wn}", *truth,
                         *WATER_SETS),
                        {"skip_s": 30.0}) for wn in (3.5, 3.75, 4.0, 4.25)]  # fmt: skip
            rows = run_jobs(jobs, Path(tmp) / f"{zeta}_{nu}")
            peak = max((r["summary"]["A_D"][0] for r in rows if r["status"] == "done"), default=float("nan"))
            re = 0.25 * 0.0762 / nu
            a = 5.0 * zeta  # (m* + C_A) ζ
            gw = (1 - 1.12 * a + 0.30 * a * a) * math.log10(0.41 * re**0.36)
            out.append({"zeta": zeta, "Re": round(re), "peak_A_D": peak, "govardhan_williamson": gw,
                        "ratio": peak / gw})  # fmt: skip
    return {"cases": out, "target_ratio": [0.9, 1.1], "sets": WATER_SETS}


def bench_realtime(duration: float = 60.0) -> dict:
    from vivrig.runtime.configure import CHUNK
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import runner_for

    L = load_experiment("examples/vcta/forced.toml", [f"duration_s={duration}", "forcing.ramp_cycles=1"])
    runner, _ = runner_for(L, realtime=True)
    runner.start()
    while not runner.is_done():
        time.sleep(0.05)
        while runner.drain(CHUNK).shape[0]:
            pass
    o = runner.outcome()
    return {
        "ticks": o["ticks"],
        "compute_us": {k: o["compute_s"][k] * 1e6 for k in ("p50", "p99", "p999", "max")},
        "period_jitter_us": {k: o["period_jitter_s"][k] * 1e6 for k in ("p50", "p99", "p999", "max")},
        "lateness_us": {k: o["lateness_s"][k] * 1e6 for k in ("p50", "p99", "p999", "max")},
        "overruns": o["overruns"],
        "missed_deadlines": o["missed_deadlines"],
        "sched_fifo": o.get("sched_fifo"),
        "mlockall": o.get("mlockall"),
        "target_compute_p99_us": 10.0,
    }


def bench_demo() -> dict:
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from vivrig.runtime.experiment import load_experiment

    twin = load_experiment("examples/vcta/pluck.toml", ["duration_s=600", "mode=free"])
    t_twin = min(_sim_wall(twin) for _ in range(3))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vivrig.cli", "demo", "--out", str(out)], check=True,
                       capture_output=True)  # fmt: skip
        wall = time.perf_counter() - t0
        size = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    return {
        "demo_wall_s": wall,
        "demo_output_mb": size / 1e6,
        "bare_twin_600s_wall_s": t_twin,
        "demo_over_bare_twin": wall / t_twin,
        "targets": {"wall_s": 60.0, "output_mb": 100.0},
    }


_CLIENTS = """
import asyncio, sys, aiohttp
async def one(url):
    async with aiohttp.ClientSession() as s, s.ws_connect(url) as ws:
        async for _ in ws:
            pass
async def main():
    await asyncio.gather(*(one(sys.argv[1]) for _ in range(int(sys.argv[2]))))
asyncio.run(main())
"""


def _server_cpu(clients: int, seconds: float = 8.0) -> float:
    """CPU of this process (the server's thread and a 1 kHz feed of 12 channels) as a share
    of one core, with `clients` reading from another process."""
    import subprocess
    import sys

    from vivrig.monitor.server import MonitorServer
    from vivrig.monitor.store import RunStore

    names = ["t", *(f"c{i}" for i in range(11))]
    store = RunStore()
    store.start(names, dict.fromkeys(names, "1"), "benchmark")
    server = MonitorServer(store, "127.0.0.1", 0).start()
    proc = None
    if clients:
        proc = subprocess.Popen([sys.executable, "-c", _CLIENTS, server.url.replace("http", "ws") + "ws",
                                 str(clients)])  # fmt: skip
        time.sleep(2.0)
    k, c0, w0 = 0, time.process_time(), time.perf_counter()
    while time.perf_counter() - w0 < seconds:  # blocks of 50 samples, 20 times a second: 1 kHz
        t = (k + np.arange(50)) / 1000.0
        block = np.column_stack([t, *(np.sin(2 * np.pi * (i + 1) * t) for i in range(11))])
        store.append(block)
        k += 50
        time.sleep(max(0.0, w0 + k / 1000.0 - time.perf_counter()))
    share = (time.process_time() - c0) / (time.perf_counter() - w0)
    if proc is not None:
        proc.kill()
    server.stop()
    return share


def _compute_per_tick(monitor: bool, duration: float = 15.0) -> dict:
    from vivrig.monitor.serve import start_monitor
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    L = load_experiment("examples/vcta/free.toml", [f"duration_s={duration}"])
    sinks, server = [], None
    if monitor:
        sink, server = start_monitor(L, "127.0.0.1:0", False)
        sinks = [sink]
    res = execute(L, sinks=sinks, realtime=True)
    if server is not None:
        server.stop()
    return {k: res.timing["compute_s"][k] * 1e6 for k in ("p50", "p99")}


def _display_latency(duration: float = 15.0) -> dict:
    import shutil
    import subprocess
    import sys

    from playwright.sync_api import sync_playwright

    cmd = [sys.executable, "-m", "vivrig.cli", "run", "examples/vcta/free.toml", "--realtime",
           "--set", f"duration_s={duration}", "--monitor", "--monitor-at", "127.0.0.1:8797",
           "--linger", "5"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(3.0)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
        page = browser.new_page()
        page.goto("http://127.0.0.1:8797/")
        page.wait_for_timeout(duration * 1000 - 5000)
        lat = page.evaluate("window.vivrig.latency")
        browser.close()
    proc.wait(60)
    return {"frames": len(lat), "p50_ms": float(np.percentile(lat, 50) * 1e3),
            "p95_ms": float(np.percentile(lat, 95) * 1e3)}  # fmt: skip


def _rss_and_cpu(pid: int) -> tuple[float, float]:
    """The process's resident memory [MB] and its CPU time so far [s], from /proc."""
    with open(f"/proc/{pid}/status") as fh:
        rss = next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:")) / 1024.0
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return rss, (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _soak_samples(run, port: int, minutes: float, every_s: float) -> list[dict]:
    """The run's RSS, CPU and loop counters every `every_s`, with its live page open in Chromium."""
    import shutil

    from playwright.sync_api import sync_playwright

    samples = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
        page = browser.new_page()
        page.goto(f"http://127.0.0.1:{port}/")
        t0 = time.monotonic()
        while time.monotonic() - t0 < minutes * 60 and run.poll() is None:
            rss, cpu = _rss_and_cpu(run.pid)
            tm = page.evaluate("(window.vivrig.header && window.vivrig.header.timing) || {}")
            samples.append(
                {
                    "t_s": time.monotonic() - t0,
                    "rss_mb": rss,
                    "cpu_s": cpu,
                    "frames": page.evaluate("window.vivrig.frames"),
                    **{k: tm.get(k) for k in ("ticks", "overruns", "missed_deadlines")},
                }
            )
            time.sleep(every_s)
        browser.close()
    return samples


def bench_soak(minutes: float | None = None, every_s: float = 30.0) -> dict:
    """A real-time forced run for `minutes` (VIVRIG_SOAK_MINUTES, 30 by default) with its
    monitor open in Chromium and three more WebSocket clients: the run process's RSS and CPU
    over time, and the loop's ticks, overruns and missed deadlines as the page shows them.
    RSS growth is measured from the later of the first tenth (start-up: imports, first buffers)
    and the monitor store's full-rate window (RECENT_S + 60 s), which fills by design."""
    import shutil
    import subprocess
    import sys

    if shutil.which("chromium") is None:
        raise SystemExit("soak: Debian's chromium is missing (`make system-deps` installs it)")
    minutes = float(os.environ.get("VIVRIG_SOAK_MINUTES", "30")) if minutes is None else minutes
    port = 8798
    cmd = [sys.executable, "-m", "vivrig.cli", "run", "examples/vcta/forced.toml", "--realtime",
           "--set", f"duration_s={minutes * 60 + 20}", "--set", "supervisor.max_missed_deadlines=100000000",
           "--set", "supervisor.deadline_tolerance_periods=1000", "--out", "/tmp/vivrig-soak.h5", "--force",
           "--monitor", "--monitor-at", f"127.0.0.1:{port}", "--linger", "0"]  # fmt: skip
    run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(5.0)
    if run.poll() is not None:
        raise SystemExit(f"soak: the run ended at once: {run.stderr.read()[-1000:] if run.stderr else ''}")
    clients = subprocess.Popen([sys.executable, "-c", _CLIENTS, f"ws://127.0.0.1:{port}/ws", "3"])
    try:
        samples = _soak_samples(run, port, minutes, every_s)
    finally:  # never leave the run going: a controlled stop through the supervisor (SIGTERM)
        clients.kill()
        run.terminate()
        run.wait(60)
    # settled: past the first tenth and past the monitor store's full-rate window (every sample
    # of the last RECENT_S run seconds is kept by design), whichever is later
    from vivrig.monitor.store import RECENT_S

    settle_s = max(samples[-1]["t_s"] / 10, RECENT_S + 60.0)
    settled = next((x for x in samples if x["t_s"] >= settle_s), samples[-1])
    last = samples[-1]
    dt = last["t_s"] - samples[0]["t_s"]
    return {
        "minutes": dt / 60.0,
        "rss_mb_start": samples[0]["rss_mb"], "settled_at_s": settled["t_s"],
        "rss_mb_settled": settled["rss_mb"],
        "rss_mb_end": last["rss_mb"],
        "rss_growth_after_settling": last["rss_mb"] / settled["rss_mb"] - 1.0,
        "cpu_core_share": (last["cpu_s"] - samples[0]["cpu_s"]) / dt if dt > 0 else None,
        "ticks": last["ticks"], "overruns": last["overruns"], "missed_deadlines": last["missed_deadlines"],
        "page_frames": last["frames"], "run_exit_code": run.returncode,
        "samples": samples, "target": {"rss_growth": 0.01},
    }  # fmt: skip


def bench_monitor() -> dict:
    base, five = _server_cpu(0), _server_cpu(5)
    off, on = _compute_per_tick(False), _compute_per_tick(True)
    return {
        "feed_only_core_share": base,
        "server_5_clients_core_share": five,
        "server_cost_core_share": five - base,
        "display_latency": _display_latency(),
        "compute_per_tick_us_monitor_off": off,
        "compute_per_tick_us_monitor_on": on,
        "compute_p50_on_over_off": on["p50"] / off["p50"],
        "targets": {"server_core_share": 0.05, "latency_p95_ms": 150.0, "compute_ratio": 1.05},
    }


def bench_margins(repeats: int = 5) -> dict:
    """Gain and phase margins of one design's loop, read off its 4 000-point response
    (`design.margins.crossover_margins`) against python-control's `stability_margins` on the
    same data, interleaved in this process."""
    import control

    from vivrig.config import reference_rig
    from vivrig.design import Compensation, build_controller, from_nondimensional
    from vivrig.design.closed_loop import loop_gain_freq
    from vivrig.design.margins import crossover_margins

    rig = reference_rig()
    ctrl = build_controller(rig, from_nondimensional(rig, 4, 0.01, 5), Compensation.auto)
    w = np.geomspace(50.0, 0.999 * math.pi / ctrl.dt, 4000)
    L = loop_gain_freq(rig, ctrl, w)
    grid, pc = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        gm, pm, _, _ = crossover_margins(L, w)
        grid.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        gm_c, pm_c, *_ = control.stability_margins(control.FrequencyResponseData(L, w))
        pc.append(time.perf_counter() - t0)
    return {
        "grid_ms": min(grid) * 1e3,
        "python_control_ms": min(pc) * 1e3,
        "speedup": min(pc) / min(grid),
        "gain_margin_db": [20 * math.log10(gm), 20 * math.log10(gm_c)],
        "phase_margin_deg": [pm, pm_c],
    }


def bench_cli(repeats: int = 7) -> dict:
    import subprocess
    import sys

    def start(*args: str) -> float:
        return best_of(lambda: subprocess.run([*args], check=True, capture_output=True), repeats)

    vivrig = [sys.executable, "-m", "vivrig.cli"]
    bare = start(sys.executable, "-c", "pass")
    version, help_ = start(*vivrig, "--version"), start(*vivrig, "--help")
    return {
        "python_bare_s": bare,
        "version_s": version,
        "help_s": help_,
        "version_over_bare_python": version / bare,
        "target_s": 0.3,
    }


def _bus_variant(folder, exchange: str):
    """The shipped bus pluck, its rig set to `exchange`, written into `folder`."""
    from vivrig.shipped import find

    pluck = find("vcta-bus/pluck.toml")
    rig = (pluck.parent / "rig.toml").read_text()
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "rig.toml").write_text(rig.replace('exchange = "lockstep"', f'exchange = "{exchange}"'))
    (folder / "pluck.toml").write_text(pluck.read_text())
    return folder / "pluck.toml"


def bench_bus(runs: int = 5, duration: float = 14.0) -> dict:
    import signal
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    import h5py

    from vivrig.analysis import analyze_decay, load_record
    from vivrig.api import experiment, run
    from vivrig.bus.emulate import twin_counterpart
    from vivrig.bus.vlink import VirtualLink
    from vivrig.shipped import find

    vivrig = str(Path(sys.executable).parent / "vivrig")
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp, VirtualLink("vivrig") as link:
        folder = Path(tmp)
        twin_exp = twin_counterpart(find("vcta-bus/pluck.toml"), folder)
        run(experiment(twin_exp, duration_s=duration), folder / "twin.h5")
        trec = load_record(folder / "twin.h5")
        d_twin = analyze_decay(trec, after_s=trec.extra["release_s"])
        out["twin"] = {"zeta": d_twin.zeta, "omega_d": d_twin.omega_d}
        for exchange in ("lockstep", "async"):
            pluck = _bus_variant(folder / exchange, exchange)
            rows = []
            for i in range(runs):
                argv = ["nice", "-n", "-15", vivrig, "bus", "emulate", link.sub_end, str(pluck)]
                quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
                emu = subprocess.Popen(link.in_namespace(argv), **quiet)
                time.sleep(4.0)  # the emulator's start: imports and the twin's design
                rec_path = folder / exchange / f"bus{i}.h5"
                cmd = [vivrig, "run", str(pluck), "--out", str(rec_path), "--set", f"duration_s={duration}"]
                subprocess.run(cmd, capture_output=True, text=True, timeout=300)
                emu.send_signal(signal.SIGTERM)
                emu.wait(30)
                with h5py.File(rec_path, "r") as f:
                    timing = json.loads(f.attrs["timing"])
                    verdict = str(f.attrs["verdict"])
                rec = load_record(rec_path)
                d = analyze_decay(rec, after_s=rec.extra["release_s"]) if verdict != "aborted" else None
                b = timing["bus"]
                rows.append({
                    "verdict": verdict, "zeta": d.zeta if d else None, "omega_d": d.omega_d if d else None,
                    "round_trip_p50_ms": b["round_trip_s"]["p50"] * 1e3,
                    "round_trip_p99_ms": b["round_trip_s"]["p99"] * 1e3,
                    "folded_fraction": b["requests_coalesced"]
                    / max(b["frames"] + b["requests_coalesced"], 1),
                    "frames_lost": b["frames_lost"], "wkc_errors": b["wkc_errors"],
                })  # fmt: skip
            ok = [r for r in rows if r["zeta"] is not None]
            dz = [r["zeta"] - d_twin.zeta for r in ok]
            dw = [abs(r["omega_d"] / d_twin.omega_d - 1.0) for r in ok]
            out[exchange] = {
                "runs": rows, "completed": len(ok),
                "delta_zeta_min": min(dz, default=None), "delta_zeta_max": max(dz, default=None),
                "omega_d_ratio_error_max": max(dw, default=None),
            }  # fmt: skip
    return out


def bench_bus_bringup(count: int | None = None) -> dict:
    """Bring-ups in a row on the emulated bus while two busy processes keep both cores loaded:
    each a `vivrig bus commission` of its own process (the bus brought up, the drive mapped,
    its mode polled, enabled, moved 2 mm and back, brought down), on each emulated drive in
    turn. Counts the ones that failed and the PDU timeouts retried (VIVRIG_BRINGUPS, 100 by
    default)."""
    import subprocess
    import sys
    from pathlib import Path

    from vivrig.bus.vlink import VirtualLink
    from vivrig.shipped import find

    count = count or int(os.environ.get("VIVRIG_BRINGUPS", "100"))
    vivrig = str(Path(sys.executable).parent / "vivrig")
    burn = [sys.executable, "-c", "while True: pass"]
    hogs = [subprocess.Popen(burn) for _ in range(os.cpu_count() or 2)]
    failures: list[str] = []
    retries = polls = 0
    t0 = time.perf_counter()
    try:
        with VirtualLink("vivrig") as link:
            for drive in ("remappable", "fixed-pdo"):
                argv = [vivrig, "bus", "emulate", link.sub_end, str(find("vcta-bus/pluck.toml")),
                        "--drive", drive]  # fmt: skip
                emu = subprocess.Popen(link.in_namespace(["nice", "-n", "-15", *argv]),
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
                time.sleep(4.0)
                try:
                    for _ in range(count // 2):
                        cmd = [vivrig, "bus", "commission", link.main_end, "--counts-per-m", "2e6",
                               "--move-m", "0.002", "--json"]  # fmt: skip
                        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
                        if r.returncode != 0:
                            failures.append(f"{drive}: {(r.stdout + r.stderr).strip()[-300:]}")
                            continue
                        rep = json.loads(r.stdout)
                        retries += rep["pdu_retries"]
                        polls += rep["mode_polls"]
                finally:
                    emu.terminate()
                    emu.wait(30)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    return {
        "bring_ups": 2 * (count // 2), "failed": len(failures), "failures": failures[:5],
        "pdu_retries": retries, "mode_polls": polls, "wall_s": time.perf_counter() - t0,
        "load": f"{len(hogs)} busy processes",
    }  # fmt: skip


def bench_bus_identify(repeats: int = 3) -> dict:
    """`vivrig calibrate` over the emulated bus on a rig whose truth differs from its file
    (delay 3.75 + 1 ms, M_c 7.8 kg, 30 Hz; no backlash), then `auto` from the identified rig in
    frequency-response runs at 2.5 and 8 rad/s (ζ_c = 0.1, m* = 8) over the bus: what each
    repeat identified and reached, and the spread (docs/bus.md)."""
    import csv
    import signal
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from vivrig.bus.vlink import VirtualLink
    from vivrig.config import load_rig
    from vivrig.shipped import find

    vivrig = str(Path(sys.executable).parent / "vivrig")
    truth = [
        "twin.substeps=4",
        "twin.backlash_m=0",
        'twin.truth={"loop.delay_s"=0.00475,"cylinder.M_c"=7.8,"load_cells.filter_cutoff_hz"=30.0}',
    ]
    lenient = ["supervisor.deadline_tolerance_periods=50", "supervisor.max_missed_deadlines=2000",
               "supervisor.max_stale_ticks=400"]  # fmt: skip
    rows = []
    with tempfile.TemporaryDirectory() as tmp, VirtualLink("vivrig") as link:
        for i in range(repeats):
            folder = Path(tmp) / str(i)
            folder.mkdir()
            argv = [
                "nice",
                "-n",
                "-15",
                vivrig,
                "bus",
                "emulate",
                link.sub_end,
                str(find("vcta-bus/freqresp.toml")),
            ]
            emu = subprocess.Popen(link.in_namespace(argv + [a for t in truth for a in ("--set", t)]),
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
            time.sleep(4.0)
            try:
                ident = folder / "identified.toml"
                t0 = time.perf_counter()
                sets = [a for t in lenient for a in ("--set", t)]
                cal = [vivrig, "calibrate", str(find("vcta-bus/rig.toml")), "--out", str(ident),
                       "--omega-min", "10", "--points", "8", *sets]  # fmt: skip
                r = subprocess.run(cal, capture_output=True, text=True, timeout=600)
                cal_s = time.perf_counter() - t0
                if r.returncode != 0:
                    rows.append({"error": (r.stdout + r.stderr).strip()[-300:]})
                    continue
                rig = load_rig(ident)
                exp = folder / "freqresp.toml"
                exp.write_text(find("vcta-bus/freqresp.toml").read_text()
                               .replace('rig = "rig.toml"', 'rig = "identified.toml"')
                               .replace('compensation = "none"', 'compensation = "auto"'))  # fmt: skip
                series = [vivrig, "freqresp-series", str(exp), "--system", "5:0.1", "--m-star", "8",
                          "--cycles", "10", "--omega", "2.5", "--omega", "8"]  # fmt: skip
                series += ["--out", str(folder / "fr")]
                r = subprocess.run(series, capture_output=True, text=True, timeout=900)
                zs = []
                if r.returncode == 0:
                    with (folder / "fr" / "freqresp.csv").open() as fh:
                        zs = [float(row["zeta_s"]) for row in csv.DictReader(fh)]
                rows.append({
                    "calibrate_s": cal_s, "delay_ms": rig.loop.delay_s * 1e3, "M_c": rig.cylinder.M_c,
                    "cutoff_hz": rig.load_cells.filter_cutoff_hz, "zeta_s": zs,
                    "delta_zeta": [z - 0.1 for z in zs],
                    "error": None if r.returncode == 0 else (r.stdout + r.stderr).strip()[-300:],
                })  # fmt: skip
            finally:
                emu.send_signal(signal.SIGTERM)
                emu.wait(30)
    ok = [r for r in rows if not r.get("error")]
    dz = [abs(d) for r in ok for d in r["delta_zeta"]]
    return {
        "repeats": rows, "completed": len(ok),
        "delay_error_ms_max": max((abs(r["delay_ms"] - 4.75) for r in ok), default=None),
        "abs_delta_zeta_max": max(dz, default=None),
    }  # fmt: skip


_ECHO = """
import socket, sys
s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(0x88A4))
s.bind((sys.argv[1], 0x88A4))
s.setsockopt(263, 23, 1)  # PACKET_IGNORE_OUTGOING: not our own replies
while True:
    s.send(s.recv(1600))
"""


def _round_trips(iface: str, fifo: int, frames: int = 5000) -> dict:
    import socket

    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(0x88A4))
    s.bind((iface, 0x88A4))
    s.setsockopt(263, 23, 1)
    s.settimeout(0.05)
    frame = b"\xff" * 6 + b"\x10" * 6 + (0x88A4).to_bytes(2, "big") + bytes(46)
    before = os.sched_getscheduler(0), os.sched_getparam(0)
    if fifo:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(fifo))
    try:
        rtt = []
        for _ in range(frames):
            t0 = time.perf_counter()
            s.send(frame)
            try:
                s.recv(1600)
                rtt.append(time.perf_counter() - t0)
            except TimeoutError:
                rtt.append(math.inf)
            time.sleep(0.0008)
    finally:
        os.sched_setscheduler(0, *before)
    r = np.sort(np.array(rtt))
    return {
        "p50_ms": r[len(r) // 2] * 1e3, "p99_ms": r[int(0.99 * len(r))] * 1e3,
        "max_ms": float(r[np.isfinite(r)].max()) * 1e3, "over_2ms": int((r > 2e-3).sum()),
        "lost": int(np.isinf(r).sum()),
    }  # fmt: skip


def bench_veth() -> dict:
    import subprocess
    import sys

    from vivrig.bus.tuning import network_threads_raised
    from vivrig.bus.vlink import VirtualLink

    with VirtualLink("vivrig") as link:
        echo = subprocess.Popen(link.in_namespace([sys.executable, "-c", _ECHO, link.sub_end]))
        try:
            time.sleep(1.0)
            out = {"ordinary": _round_trips(link.main_end, 0), "fifo80": _round_trips(link.main_end, 80)}
            with network_threads_raised():
                out["fifo80_ksoftirqd95"] = _round_trips(link.main_end, 80)
        finally:
            echo.kill()
            echo.wait()
    return out


def _bench_adaptive() -> dict:
    from adaptive import bench_adaptive  # benchmarks/adaptive.py, beside this file

    return bench_adaptive()


if __name__ == "__main__":
    import sys

    args = sys.argv[1:]
    while "--set" in args:  # for water-features and calibration: the model with other parameters
        i = args.index("--set")
        WATER_SETS.append(args[i + 1])
        del args[i : i + 2]
    write_card = "--write" in args
    args = [a for a in args if a != "--write"]
    which = args or ["analysis", "twin", "record", "water", "calibration", "realtime", "cli"]
    benches = {
        "analysis": bench_analysis,
        "twin": bench_twin,
        "record": bench_record,
        "water": bench_water,
        "calibration": bench_calibration,
        "realtime": bench_realtime,
        "cli": bench_cli,
        "margins": bench_margins,
        "demo": bench_demo,
        "monitor": bench_monitor,
        "soak": bench_soak,
        "bus": bench_bus,
        "bus-bringup": bench_bus_bringup,
        "bus-identify": bench_bus_identify,
        "veth": bench_veth,
        "structures": bench_structures,
        "water-features": bench_water_features,
        "wake-oscillator": bench_wake_oscillator,
        "adaptive": _bench_adaptive,
        "fidelity-card": lambda: bench_fidelity_card(write_card),
    }
    print(json.dumps({k: benches[k]() for k in which}, indent=2))
