"""Frequency-response series in air (paper, "Frequency response"; Figs. 6–8).

For each simulated system (ω_n, ζ_c) and forcing frequency, a software force F0 sin(ωt) is
run through the loop, F0 chosen for a motion of about `motion_m` (20 mm: large against the
backlash and the sensors' resolution); ζ_s comes from C_lv (Eq. 7) over at least `min_cycles`
steady cycles after the start-up transient. The forcing ramps in over many beat periods
2π/|ω − ω_n|, so that a lightly damped structure's free mode is barely excited; a point at
resonance whose predicted ζ_s is below 0.001 has no steady state within a run and is left out.
δζ = ζ_s − ζ_c is fitted against ω_mod and compared with the design's prediction (the model
line of Figs. 7–8).
"""

from __future__ import annotations

import csv
import json
import math
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from vivrig.analysis import Options, analyze, load_record
from vivrig.design import omega_mod, predict
from vivrig.errors import DataError
from vivrig.report.canvas import save
from vivrig.report.figures import freqresp_series_figure
from vivrig.runtime.configure import controller_for
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.recorder import keep_record
from vivrig.runtime.run import execute

PAPER_SYSTEMS = ((5.0, 0.05), (5.0, 0.01), (5.0, 0.00), (3.0, 0.01), (7.0, 0.01))
PAPER_OMEGAS = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)


@dataclass(frozen=True)
class Point:
    """One frequency-response run: the system, the forcing ω [rad/s], ζ_s measured and
    predicted, |H/S| and phase, and the cycles analysed."""

    omega_n: float
    zeta_c: float
    omega: float
    zeta_s: float
    zeta_s_std: float
    zeta_s_model: float
    magnitude_ratio: float
    phase_deg: float
    n_cycles: int


def _settle_time(omega_n: float, zeta_c: float) -> float:
    """Start-up transient to skip: five time constants of the closed loop's own mode, using
    the lag's extra damping (≈ 0.002 on the reference rig) when ζ_c is near zero."""
    return 5.0 / (max(zeta_c, 0.0) + 0.004) / omega_n


def run_series(
    experiment: str | Path,
    sets: list[str] | None = None,
    systems: tuple[tuple[float, float], ...] = PAPER_SYSTEMS,
    omegas: tuple[float, ...] = PAPER_OMEGAS,
    *,
    min_cycles: int = 50,
    m_star: float = 4.0,
    motion_m: float = 0.02,
    updates: dict | None = None,
    progress: Callable[[int, int], None] | None = None,
    keep_records: Path | None = None,
    failed_records: Path | None = None,
) -> list[Point]:
    """The series on the twin; `sets` are CLI overrides, `updates` typed ones. Every run's
    record goes to `keep_records` where given (else a temporary folder); a run the supervisor
    aborted keeps its record in `failed_records` (or `keep_records`), named in the error."""
    L0 = load_experiment(experiment, list(sets or []), updates)
    rig = L0.rig
    points: list[Point] = []
    total, done = len(systems) * len(omegas), 0
    with tempfile.TemporaryDirectory() as scratch:
        tmp = keep_records or Path(scratch)
        Path(tmp).mkdir(parents=True, exist_ok=True)
        for wn, zc in systems:
            # the experiment's structure for this system, designed once for all its points
            Ls = L0.with_updates({
                "mode": "freqresp", "structure.m_star": float(m_star), "structure.omega_n": float(wn),
                "structure.zeta_c": float(zc), "design.allow_unstable_controller": zc == 0.0,
            })  # fmt: skip
            ctrl = controller_for(Ls)
            st = ctrl.structure
            model = predict(rig, ctrl, np.array(omegas)).zeta_s
            for w, zm in zip(omegas, model, strict=True):
                if abs(w / wn - 1) < 0.02 and zm < 1e-3:
                    # at resonance with almost no damping there is no steady state in a finite run
                    done += 1
                    if progress:
                        progress(done, total)
                    continue
                # a ramp long against the beat period 2π/|ω − ω_n| barely excites the free mode,
                # whose start-up transient would otherwise outlive a lightly damped run
                ramp = min(60.0, max(5 * 2 * math.pi / w, 40.0 / max(abs(w - wn), 1e-9)))
                skip = ramp + _settle_time(wn, zc)
                dur = skip + (min_cycles + 6) * 2 * math.pi / w
                # force for a motion of `motion_m`, large against backlash and sensor resolution
                f0 = motion_m * abs(st.K - st.M * w**2 + 2j * max(float(zm), 1e-3) * wn * st.M * w)
                # the values as the series has always run them (duration to the ms, amplitude to
                # six figures), so that a series repeats bit for bit
                L = Ls.with_updates({
                    "forcing.omega_rad_s": float(w), "duration_s": round(dur, 3),
                    "forcing.amplitude": float(f"{f0:.6g}"),
                    "forcing.ramp_cycles": round(ramp * w / (2 * math.pi), 4),
                })  # fmt: skip
                out = Path(tmp) / f"fr_{wn}_{zc}_{w}.h5"
                res = execute(L, out, controller=ctrl)
                if res.verdict == "aborted":
                    kept = keep_record(out, failed_records if keep_records is None else None)
                    raise DataError(f"the run at ω_n = {wn:g} rad/s, ζ_c = {zc:g}, ω = {w:g} rad/s was "
                                    f"aborted: {res.abort_reason}; its record is {kept}")  # fmt: skip
                a = analyze(
                    load_record(out), Options(force_channel="f_ext", skip_s=skip, min_cycles=min_cycles)
                )
                y0 = a.summary["A_D"][0] * rig.cylinder.D
                inv_s = abs(st.K - st.M * w**2 + 1j * st.B * w)  # 1/|S|: finite at ω_n when ζ_c = 0
                points.append(
                    Point(wn, zc, w, a.summary["zeta"][0], a.summary["zeta"][1], float(zm),
                          y0 / L.exp.forcing.amplitude * inv_s, a.summary["phi_deg"][0], a.n_cycles)
                )  # fmt: skip
                done += 1
                if progress:
                    progress(done, total)
    return points


def fit_delta_zeta(points: list[Point]) -> dict[str, float]:
    """δζ = slope·ω_mod + intercept over every point (the paper's Fig. 7, right)."""
    wm = np.array([float(omega_mod(p.omega, p.omega_n)) for p in points])
    dz = np.array([p.zeta_s - p.zeta_c for p in points])
    slope, icpt = np.polyfit(wm, dz, 1)
    return {"slope_s_per_rad": float(slope), "intercept": float(icpt),
            "max_residual": float(np.max(np.abs(dz - (slope * wm + icpt))))}  # fmt: skip


def write_results(points: list[Point], out: Path) -> dict:
    """Write a series' table (CSV), its δζ fit and model error (JSON) and its figure into
    `out`; returns the summary."""
    out.mkdir(parents=True, exist_ok=True)
    with (out / "freqresp.csv").open("w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(asdict(points[0])))
        wr.writeheader()
        for p in points:
            wr.writerow(asdict(p))
    fit = fit_delta_zeta(points)
    model_err = max(abs(p.zeta_s - p.zeta_s_model) for p in points)
    summary = {"fit": fit, "max_abs_measured_minus_model": model_err, "n_runs": len(points)}
    (out / "freqresp.json").write_text(json.dumps(summary, indent=2))
    save(freqresp_series_figure([asdict(p) for p in points], fit), out / "fig7_freqresp.png")
    return summary
