"""Forced vibration in water (paper, "Forced vibration"; Fig. 15): the cylinder is moved as
y = A sin(2πU t/(V_r D)) with the controller bypassed; C_lv(A/D) at each V_r, and where it
crosses zero: the amplitude free vibration at vanishing damping would settle at."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from vivrig.campaign import Executor, Job, run_jobs
from vivrig.campaign.catalog import flat_row

PAPER_V_R = (5.5, 5.75, 6.0, 6.25)
PAPER_A_D = tuple(round(0.15 + 0.125 * k, 3) for k in range(10))  # 0.15 … 1.275


def run_series(
    experiment: str | Path,
    out_dir: Path,
    v_rs: tuple[float, ...] = PAPER_V_R,
    amplitudes: tuple[float, ...] = PAPER_A_D,
    *,
    speed: float = 0.25,
    diameter: float = 0.0762,
    duration_s: float = 110.0,
    sets: list[str] | None = None,
    executor: Executor | None = None,
    keep_records: bool = True,
    progress: Callable[[int, int, dict], None] | None = None,
) -> list[dict]:
    """The forced-vibration map in water (Fig. 15): every V_r and A/D as a campaign job in
    `out_dir`; one flat row per run with its V_r, commanded A/D and coefficients."""
    jobs = []
    for v in v_rs:
        w = 2 * math.pi * speed / (v * diameter)
        for a in amplitudes:
            jobs.append(
                Job(
                    f"Vr{v:g}_AD{a:g}",
                    str(experiment),
                    tuple(sets or ()),
                    {"skip_s": 30.0},
                    (
                        ("mode", "forced"),
                        ("fluid", "water"),
                        ("tow.speed_m_s", float(speed)),
                        ("forcing.omega_rad_s", float(w)),
                        ("forcing.amplitude", float(a * diameter)),
                        ("duration_s", float(duration_s)),
                    ),
                    keep_records,
                )
            )
    rows = run_jobs(jobs, out_dir, executor, progress=progress)
    out = []
    for (v, a), row in zip(((v, a) for v in v_rs for a in amplitudes), rows, strict=True):
        out.append(flat_row(row) | {"V_r": v, "A_D_commanded": a, "status": row["status"]})
    return out


def zero_crossings(rows: list[dict]) -> dict[float, float | None]:
    """Per V_r, the A/D where C_lv first falls through zero (linear between points)."""
    out: dict[float, float | None] = {}
    for v in sorted({r["V_r"] for r in rows}):
        pts = sorted((r["A_D"], r["C_lv"]) for r in rows if r["V_r"] == v and r["status"] == "done")
        out[v] = None
        for (a0, c0), (a1, c1) in itertools.pairwise(pts):
            if c0 > 0 >= c1:
                out[v] = float(a0 + (a1 - a0) * c0 / (c0 - c1))
                break
    return out


def free_at(free_rows: list[dict], v_r: float) -> float:
    """The free-vibration A/D at V_rm = V_r, interpolated along a series."""
    ok = sorted((r["V_rm"], r["A_D"]) for r in free_rows if r["status"] == "ok")
    return float(np.interp(v_r, [p[0] for p in ok], [p[1] for p in ok])) if ok else float("nan")
