"""Does the water model's answer depend on how a run starts? Free vibration rig free
(docs/fluid-models.md, "Rig-free") through lock-in, each point from rest and from a displaced
start and with several seeds: where experiments show one answer these should agree, and
where the physics is bistable they may not. The table measures which the model does.
"""

from __future__ import annotations

import itertools
import tempfile
from pathlib import Path

import numpy as np

from vivrig.analysis.record import load_h5
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

OMEGA_NS = (2.6, 3.0, 3.4, 3.8, 4.2, 4.6, 5.0)  # rad/s: V_rn 7.9 to 4.1 at the tow's 0.25 m/s


def start_dependence(
    m_stars: tuple[float, ...] = (4.0, 10.0),
    omega_ns: tuple[float, ...] = OMEGA_NS,
    seeds: tuple[int, ...] = (1, 2, 3),
    start_d: float = 1.0,
) -> list[dict]:
    """Per m* and ω_n: A/D from rest and from `start_d` diameters' displacement, for each
    seed, and the spread of all of them (max − min). A/D is √2 σ_y / D over the tow's last
    half, so a run that barely moves reads as the little it moves, not as an error."""
    rows = []
    diameter = load_experiment(find("vcta/free.toml")).rig.cylinder.D
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tow.h5"
        for m in m_stars:
            for wn in omega_ns:
                got: dict[str, list[float]] = {"rest": [], "displaced": []}
                for seed in seeds:
                    for start, d in (("rest", 0.0), ("displaced", start_d)):
                        L = load_experiment(find("vcta/free.toml"), [
                            "twin.rig_free=true", f"structure.m_star={m}", f"structure.omega_n={wn}",
                            f"seed={seed}", f"twin.start_displacement_m={d * diameter}",
                        ])  # fmt: skip
                        execute(L, out, force=True)
                        r = load_h5(out)
                        late = r.t > 0.5 * r.t[-1]
                        got[start].append(float(np.sqrt(2) * np.std(r.y[late]) / r.constants.D))
                        u, d_m = r.constants.U, r.constants.D
                every = got["rest"] + got["displaced"]
                rows.append({
                    "m_star": m, "omega_n": wn, "V_rn": 2 * np.pi * u / (wn * d_m),
                    "A_D_rest": got["rest"], "A_D_displaced": got["displaced"],
                    "spread": float(np.ptp(every)),
                })  # fmt: skip
    return rows


def ramp_sweep(
    m_star: float = 10.0, u_max: float = 0.40, ramp_s: float = 1200.0, omega_n: float = 3.8, seed: int = 1
) -> dict:
    """One rig-free tow whose carriage speeds up slowly to `u_max` and slows down again over
    `ramp_s` each way (a tank just long enough): V_rn passes through lock-in up and then down
    in one run, so a hysteresis in the model shows as two branches. Per motion cycle: the
    time, V_rn at the carriage's speed then, A/D (half the cycle's peak to peak) and which way
    the speed was going."""
    accel = u_max / ramp_s
    sets = [
        "twin.rig_free=true", f"structure.m_star={m_star}", f"structure.omega_n={omega_n}", f"seed={seed}",
        f"tow.speed_m_s={u_max}", f"tow.accel_m_s2={accel}", f"tow.tank_length_m={u_max * u_max / accel}",
        f"duration_s={2 * ramp_s}",
    ]  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ramp.h5"
        execute(load_experiment(find("vcta/free.toml"), sets), out)
        r = load_h5(out)
    y = r.y - np.mean(r.y)
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    cycles = []
    for a, b in itertools.pairwise(up):
        mid = (a + b) // 2
        assert r.u is not None, "a tow's record has the carriage speed"
        cycles.append({
            "t": float(r.t[mid]), "V_rn": 2 * np.pi * float(r.u[mid]) / (omega_n * r.constants.D),
            "A_D": float(np.ptp(r.y[a:b]) / 2 / r.constants.D), "rising": bool(r.t[mid] < ramp_s),
        })  # fmt: skip
    return {"m_star": m_star, "u_max": u_max, "ramp_s": ramp_s, "omega_n": omega_n, "cycles": cycles}


def branches(sweep: dict, v_grid: np.ndarray) -> dict[str, np.ndarray]:
    """A/D of the rising and the falling half of a sweep, each averaged in bins of V_rn
    centred on `v_grid` (NaN where a bin holds no cycle)."""
    half = 0.5 * float(np.median(np.diff(v_grid)))
    out = {}
    for name, rising in (("rising", True), ("falling", False)):
        c = [x for x in sweep["cycles"] if x["rising"] == rising]
        v, a = np.array([x["V_rn"] for x in c]), np.array([x["A_D"] for x in c])
        out[name] = np.array([np.mean(a[np.abs(v - g) <= half]) if np.any(np.abs(v - g) <= half) else np.nan
                              for g in v_grid])  # fmt: skip
    return out


def ramp_figure(sweeps: list[dict]):
    """A/D against V_rn, speeding up and slowing down, one panel per sweep."""
    from vivrig.report.canvas import figure

    fig, axes = figure(1, len(sweeps), figsize=(5.5 * len(sweeps), 4.2), squeeze=False)
    for ax, s in zip(axes[0], sweeps, strict=True):
        for rising, color, label in ((True, "tab:red", "speeding up"), (False, "tab:blue", "slowing down")):
            c = [x for x in s["cycles"] if x["rising"] == rising]
            ax.plot([x["V_rn"] for x in c], [x["A_D"] for x in c], ".", ms=2, color=color, label=label)
        ax.set_xlabel("V_rn = 2πU/(ω_n D)")
        ax.set_ylabel("A/D")
        ax.set_title(f"m* = {s['m_star']:g}: the carriage ramped over {s['ramp_s']:g} s each way")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return fig
