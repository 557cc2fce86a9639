"""The water model against published free-vibration features (docs/fluid-models.md,
"Against published measurements", which says which of them set a parameter and which not).

Rig free (docs/fluid-models.md, "Rig-free"), so that any m* can be run: tows through lock-in at
low mass–damping, with the reduced velocity and the frequency in the convention of the
experiments, U* = U/(f_N D) and f* = f/f_N with f_N the natural frequency in water (potential
added mass C_A = 1). Each measured feature is set beside its published value:

- the lower branch's frequency, f*_lower = √((m* + C_A)/(m* − 0.54)) (Govardhan & Williamson
  2000, their effective added mass C_EA = −0.54 in the lower branch);
- the end of synchronization, U*_end ≈ 9.25 √((m* + C_A)/(m* − 0.54)) above the critical mass
  m*_crit = 0.54, and none below it (Govardhan & Williamson 2002);
- the forced map's zero crossings at the paper's V_r = 5.5 and 6.25 (A/D ≈ 0.1 and 0.9), which
  the calibration did not use (it used 5.75 and 6.0);
- the lower branch's amplitude, A* ≈ 0.6 at m* ≈ 10 (Khalak & Williamson 1999).

`benchmarks/run.py water-features` prints them.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from vivrig.analysis.record import load_h5
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

C_A = 1.0
M_CRIT = 0.54  # Govardhan & Williamson (2002)
END_FACTOR = 9.25  # Govardhan & Williamson (2002): U*_end ≈ 9.25 √((m* + C_A)/(m* − m*_crit))
SYNCHRONIZED = 0.2  # A* above which a tow counts as synchronized
U = 0.25  # m/s, the shipped tow's speed
WINDOW = (0.5, 0.95)  # the share of a tow analysed: its second half, before the carriage brakes


def lower_branch_frequency(m_star: float) -> float:
    """f*_lower = √((m* + C_A)/(m* − 0.54)), Govardhan & Williamson (2000); inf at or below m*_crit."""
    return math.sqrt((m_star + C_A) / (m_star - M_CRIT)) if m_star > M_CRIT else math.inf


def synchronization_end(m_star: float) -> float:
    """U*_end ≈ 9.25 f*_lower, Govardhan & Williamson (2002): synchronization forever below m*_crit."""
    return END_FACTOR * lower_branch_frequency(m_star)


def tow(
    folder: Path, m_star: float, u_star: float, zeta: float = 0.002, seed: int = 1, sets: tuple[str, ...] = ()
) -> dict[str, float]:
    """One rig-free tow at U* (in water) with ζ: A* = √2 σ_y/D and f* = f/f_N over the window.
    Slow structures get a longer (virtual) tank, so that every tow holds 20 cycles or more.
    `sets` change the experiment (a water model's parameters, `water.sync_band_slow=0.2`)."""
    d = load_experiment(find("vcta/free.toml")).rig.cylinder.D
    f_n = U / (u_star * d)  # in water
    w_n = 2 * math.pi * f_n * math.sqrt((m_star + C_A) / m_star)  # the structure's, in vacuum
    duration = max(120.0, 40.0 / f_n)
    tank = U * duration + 1.0
    L = load_experiment(find("vcta/free.toml"), [
        "twin.rig_free=true", f"structure.m_star={m_star}", f"structure.zeta_c={zeta}",
        f"structure.omega_n={w_n}", f"seed={seed}", f"duration_s={duration}", f"tow.tank_length_m={tank}",
        *sets,
    ])  # fmt: skip
    out = folder / "tow.h5"
    execute(L, out, force=True)
    r = load_h5(out)
    keep = (r.t > WINDOW[0] * duration) & (r.t < WINDOW[1] * duration)
    y = r.y[keep] - r.y[keep].mean()
    spectrum = np.abs(np.fft.rfft(y * np.hanning(len(y))))
    f = np.fft.rfftfreq(len(y), r.dt)[int(np.argmax(spectrum[1:])) + 1]
    return {
        "m_star": m_star,
        "U_star": u_star,
        "A_star": math.sqrt(2) * float(np.std(y)) / d,
        "f_star": float(f / f_n),
    }


def sweep(
    folder: Path, m_star: float, u_stars: tuple[float, ...], zeta: float = 0.002, sets: tuple[str, ...] = ()
) -> list[dict]:
    """Rig-free tows at each U*."""
    return [tow(folder, m_star, u, zeta, sets=sets) for u in u_stars]


def measured_end(rows: list[dict]) -> float:
    """The last U* of the synchronized run of tows that holds the largest response (inf if the
    last tow is still synchronized)."""
    rows = sorted(rows, key=lambda r: r["U_star"])
    top = int(np.argmax([r["A_star"] for r in rows]))
    end = top
    while end + 1 < len(rows) and rows[end + 1]["A_star"] >= SYNCHRONIZED:
        end += 1
    return math.inf if end == len(rows) - 1 else float(rows[end]["U_star"])


def lower_branch(rows: list[dict], m_star: float) -> dict[str, Any]:
    """The model's response where the lower branch should be: the tows between 1.2 times the
    upper branch's peak U* and the published end of synchronization, their mean A* and f*
    against f*_lower (Govardhan & Williamson 2000; the lower branch's A* is about 0.6 at m* ≈ 10
    in Khalak & Williamson 1999)."""
    rows = sorted(rows, key=lambda r: r["U_star"])
    u_peak = max(rows, key=lambda r: r["A_star"])["U_star"]
    inside = [r for r in rows if 1.2 * u_peak <= r["U_star"] <= synchronization_end(m_star)]
    locked = [r for r in inside if r["A_star"] >= SYNCHRONIZED]  # a frequency means something only there
    return {
        "m_star": m_star,
        "U_star_range": [1.2 * u_peak, synchronization_end(m_star)],
        "tows": len(inside),
        "synchronized": len(locked),
        "A_star": [r["A_star"] for r in inside],
        "f_star_synchronized": float(np.mean([r["f_star"] for r in locked])) if locked else math.nan,
        "f_star_published": lower_branch_frequency(m_star),
    }


U_STARS = {
    1.0: (3, 4, 5, 6, 7, 8, 10, 12, 15, 20, 25, 30, 40),
    2.4: (3, 4, 5, 6, 7, 8, 10, 12, 15, 20, 25, 30, 40),
    4.0: (3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 17, 20),
    10.0: (3, 4, 4.5, 5, 5.5, 6, 6.5, 7, 8, 9, 10, 11, 12),
}


PAPER_EDGES = {5.5: 0.1, 6.25: 0.9}  # the paper's forced zero crossings the calibration left out
EDGE_AMPLITUDES = tuple(round(0.05 * k, 2) for k in range(1, 27))  # A/D 0.05 … 1.3


def forced_edges(folder: Path, sets: tuple[str, ...] = ()) -> list[dict[str, float | None]]:
    """The forced map's C_lv zero crossing at the paper's V_r = 5.5 and 6.25, on the reference
    rig's twin as the paper's forced series runs, at A/D from 0.05 in steps of 0.05."""
    from vivrig.experiments.forced import run_series, zero_crossings

    rows = run_series(find("vcta/forced.toml"), folder / "forced", tuple(PAPER_EDGES), EDGE_AMPLITUDES,
                      sets=list(sets), keep_records=False)  # fmt: skip
    got = zero_crossings(rows)
    return [{"V_r": v, "measured": got[v], "paper": a} for v, a in PAPER_EDGES.items()]


def run_all(folder: Path | None = None, sets: tuple[str, ...] = ()) -> dict[str, object]:
    """Every rig-free sweep and the features they show, and the forced map's edges, beside the
    published values; `sets` try the model with other parameters (the shipped ones by default)."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(folder or tmp)
        f.mkdir(parents=True, exist_ok=True)
        sweeps = {m: sweep(f, m, u, sets=sets) for m, u in U_STARS.items()}
        edges = forced_edges(f, sets)
    return {
        "forced_edges": edges,
        "sweeps": {str(m): rows for m, rows in sweeps.items()},
        "synchronization_end": [
            {"m_star": m, "measured": measured_end(rows), "published": synchronization_end(m)}
            for m, rows in sweeps.items()
        ],
        "lower_branch": [lower_branch(rows, m) for m, rows in sweeps.items() if m >= 2.4],
    }
