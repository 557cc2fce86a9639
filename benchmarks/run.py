"""Benchmarks (not timed tests). Run: `.venv/bin/python benchmarks/run.py` (or `make bench`).

analysis  cycles analysed per second on a 100 000-cycle record, and the time for a whole
          campaign's records (200 runs × 100 s at 400 Hz) on one core, with a baseline in
          the same process: scipy.signal.sosfiltfilt of the same samples (the unavoidable
          cost of zero-phase filtering), so the figure is a ratio robust to machine noise.
"""

from __future__ import annotations

import json
import math
import time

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


if __name__ == "__main__":
    print(json.dumps({"analysis": bench_analysis()}, indent=2))
