"""Free-vibration series in water (paper, "Free vibration"; Figs. 9–14).

Each run tows the cylinder down the tank at U while the controller simulates the structure
(m*, ζ, ω_n); the analysis of the steady part gives A/D, the force coefficients, the phase,
F_c and the frequencies, each as a mean with the per-cycle standard deviation. A sweep of ω_n
over 2–8 rad/s sweeps V_rn = 2πU/(ω_n D) over 10.3–2.6. The runs go through the campaign
engine (any executor, resumable, catalogued in the output folder).

ζ is held one of two ways, as in the paper: constant ζ_c commands the same ζ_c for every run;
constant ζ_s commands what gives the target system damping. With `design.compensation = "auto"`
that is ζ_c = ζ_s (the loop achieves the commanded damping); with the paper's uncompensated
controller it is the damping correction of `vivrig.experiments.correction`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from vivrig.campaign import Executor, Job, run_jobs
from vivrig.campaign.catalog import flat_row
from vivrig.runtime.experiment import load_experiment

SKIP_S = 30.0  # start-up: the carriage's ramp and the lock-in build-up at low damping
PAPER_OMEGA_N = tuple(round(2.0 + 0.25 * k, 2) for k in range(25))  # 2 … 8 rad/s, 25 runs


@dataclass(frozen=True)
class FreeRun:
    """One free-vibration run's inputs."""

    zeta_target: float
    zeta_c: float
    omega_n: float
    repeat: int = 0

    @property
    def name(self) -> str:
        return f"zs{self.zeta_target:g}_zc{self.zeta_c:.5f}_wn{self.omega_n:g}_r{self.repeat}"

    def updates(self, m_star: float, speed: float) -> dict:
        return {
            "mode": "free",
            "fluid": "water",
            "structure.m_star": float(m_star),
            "structure.zeta_c": float(self.zeta_c),
            "structure.omega_n": float(self.omega_n),
            "tow.speed_m_s": float(speed),
            "seed": 1 + self.repeat,
        }


def tank_duration(experiment: str | Path, sets: list[str], updates: dict) -> float:
    """The longest run the tank allows at the configured speed and ramps."""
    L = load_experiment(experiment, sets, {**updates, "duration_s": 1.0})
    return math.floor(L.exp.tow_stop_s * 10) / 10


def plan(
    zetas: tuple[float, ...],
    omega_ns: tuple[float, ...],
    *,
    repeats: int = 1,
    zeta_c_for: Callable[[float, float], float] | None = None,
) -> list[FreeRun]:
    """The run matrix; `zeta_c_for(ζ_target, ω_n)` maps a target to the commanded ζ_c."""
    f = zeta_c_for or (lambda z, _w: z)
    return [FreeRun(z, f(z, w), w, r) for z in zetas for w in omega_ns for r in range(repeats)]


def jobs_for(
    experiment: str | Path,
    runs: list[FreeRun],
    *,
    m_star: float = 4.0,
    speed: float = 0.25,
    sets: list[str] | None = None,
    updates: dict | None = None,
    skip_s: float = SKIP_S,
    keep_records: bool = True,
) -> list[Job]:
    """One campaign job per run: `sets` are CLI overrides, `updates` typed ones; without
    `keep_records` each run is analysed in memory and only its catalog row is kept."""
    base, extra = tuple(sets or ()), dict(updates or {})
    free = {"tow.speed_m_s": float(speed), "fluid": "water", "mode": "free"}
    dur = tank_duration(experiment, list(base), {**extra, **free})
    return [
        Job(r.name, str(experiment), base, {"skip_s": skip_s},
            tuple({**extra, **r.updates(m_star, speed), "duration_s": dur}.items()), keep_records)
        for r in runs
    ]  # fmt: skip


def run_series(
    experiment: str | Path,
    runs: list[FreeRun],
    out_dir: Path,
    *,
    m_star: float = 4.0,
    speed: float = 0.25,
    sets: list[str] | None = None,
    updates: dict | None = None,
    executor: Executor | None = None,
    progress: Callable[[int, int, dict], None] | None = None,
    keep_records: bool = True,
) -> list[dict]:
    """Run the matrix; one flat row per run (set keys, coefficients and their std, status)."""
    js = jobs_for(experiment, runs, m_star=m_star, speed=speed, sets=sets, updates=updates,
                  keep_records=keep_records)  # fmt: skip
    rows = run_jobs(js, out_dir, executor, progress=progress)
    out = []
    for r, fr, row in zip(runs, js, rows, strict=True):
        flat = flat_row(row)
        flat.update(
            zeta_target=r.zeta_target,
            zeta_c=r.zeta_c,
            omega_n=r.omega_n,
            repeat=r.repeat,
            status="ok" if row["status"] == "done" and row.get("verdict") == "valid" else row["status"],
        )
        flat["experiment"] = fr.experiment
        out.append(flat)
    return out
