"""Plucks of the nonlinear virtual structures in air, each against its closed-form physics
(docs/structures.md): the Duffing backbone, the undamped Duffing's energy, the piecewise
spring's exact period, the damping laws' decay envelopes and the harvester's power.

Every check runs a pluck at m* = 8 with `auto` compensation on the shipped reference rig (or
the experiment given) and returns its numbers; `tests/integration/test_structures.py` holds them to
their targets and `benchmarks/run.py structures` prints them.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from scipy.integrate import quad
from scipy.special import ellipk

from vivrig.analysis.decay import DampingFit, Decay, analyze_decay, fit_damping
from vivrig.analysis.record import Record, load_h5
from vivrig.experiments import two_axis
from vivrig.physics import displaced_mass
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

BASE = ("structure.m_star=8", "design.compensation=auto")


@dataclass(frozen=True)
class Pluck:
    """A pluck's record, its decay after the release, and the structure's mass M [kg]."""

    record: Record
    decay: Decay
    mass: float
    path: Path


def pluck(folder: Path, name: str, *sets: str, experiment: Path | None = None, floor: float = 0.02) -> Pluck:
    """A pluck at m* = 8 with `auto`, with `sets` on top; an aborted run is an error."""
    L = load_experiment(experiment or find("vcta/pluck.toml"), [*BASE, *sets])
    out = folder / f"{name}.h5"
    res = execute(L, out)
    if res.verdict != "valid":
        raise RuntimeError(f"pluck {name}: {res.verdict}: {res.abort_reason}")
    r = load_h5(out)
    c = r.constants
    release = L.exp.pluck.hold_s + L.exp.pluck.release_s
    return Pluck(r, analyze_decay(r, after_s=release, floor_fraction=floor),
                 c.m_star * displaced_mass(c.rho, c.D, c.L), out)  # fmt: skip


def duffing_backbone(folder: Path, alpha: float, a0: float, zeta_c: float = 0.003) -> dict:
    """A Duffing pluck's backbone against ω₀√(1 + ¾αA²) and the exact (elliptic) frequency."""
    cubic = ("structure.spring.kind=cubic", f"structure.spring.k3_over_k1_per_m2={alpha}")
    p = pluck(folder, f"duffing{alpha:g}", *cubic, f"structure.zeta_c={zeta_c}", f"pluck.displacement_m={a0}",
              "duration_s=40")  # fmt: skip
    w0, a = float(p.record.constants.omega_n), p.decay.amplitude
    eps = 0.75 * alpha * a**2
    m = alpha * a**2 / (2 * (1 + alpha * a**2))
    exact = w0 * math.pi * np.sqrt(1 + alpha * a**2) / (2 * ellipk(m))
    return {
        "alpha_per_m2": alpha, "omega_0": w0, "amplitude_m": a.tolist(),
        "omega_rad_s": p.decay.omega.tolist(),
        "eps_max": float(np.max(np.abs(eps))), "cycles": len(a),
        "max_error_first_order": float(np.max(np.abs(p.decay.omega / (w0 * np.sqrt(1 + eps)) - 1))),
        "max_error_exact": float(np.max(np.abs(p.decay.omega / exact - 1))),
    }  # fmt: skip


def energy_loss_zeta(folder: Path, alpha: float, cycles: int = 50) -> float:
    """At ζ_c = 0 the energy lost over `cycles` (the potential at each peak), as an equivalent ζ."""
    sets = ["structure.zeta_c=0", "pluck.displacement_m=0.05", "duration_s=70"]
    if alpha:
        sets += ["structure.spring.kind=cubic", f"structure.spring.k3_over_k1_per_m2={alpha}"]
    a = pluck(folder, f"energy{alpha:g}", *sets).decay.amplitude
    potential = 0.5 * a**2 + 0.25 * alpha * a**4
    return float(-(potential[cycles] / potential[0] - 1) / (4 * math.pi * cycles))


def piecewise_period(folder: Path, ratio: float = 4.0, b: float = 0.02, a0: float = 0.06) -> dict:
    """Stiffness `ratio`·k₁ beyond ±b, k₁ inside: each cycle's period against the exact
    period at its amplitude, from integrating the piecewise potential."""
    spring = ("structure.spring.kind=piecewise", f"structure.spring.breaks_m=[{-b}, {b}]",
              f"structure.spring.stiffness_ratios=[{ratio}, 1.0, {ratio}]")  # fmt: skip
    p = pluck(folder, "piecewise", *spring, "structure.zeta_c=0.002", f"pluck.displacement_m={a0}",
              "duration_s=30", floor=0.4)  # fmt: skip
    M, w0 = p.mass, float(p.record.constants.omega_n)
    k1 = M * w0**2

    def potential(y: float) -> float:
        y = abs(y)
        if y <= b:
            return 0.5 * k1 * y * y
        return 0.5 * k1 * b * b + k1 * b * (y - b) + 0.5 * ratio * k1 * (y - b) ** 2

    def exact(amp: float) -> float:
        e = potential(amp)
        # y = A sin θ takes out the integrable 1/√ at the turning point
        f = lambda th: amp * math.cos(th) / math.sqrt(2.0 * (e - potential(amp * math.sin(th))) / M)  # noqa: E731
        return 4.0 * quad(f, 0.0, math.pi / 2, limit=200, points=[math.asin(min(b / amp, 1.0))])[0]

    period = 2 * math.pi / p.decay.omega
    ref = np.array([exact(a) for a in p.decay.amplitude])
    return {
        "cycles": len(period), "first_amplitude_m": float(p.decay.amplitude[0]),
        "max_error": float(np.max(np.abs(period / ref - 1))),
        "shortest_linear_period_ratio": float(np.min(2 * math.pi / w0 / period)),
    }  # fmt: skip


def rig_damping(folder: Path) -> DampingFit:
    """The rig's own damping under `auto` at ζ_c = 0, fitted as linear plus Coulomb (its
    drive's backlash takes a fixed energy a cycle, as friction does)."""
    p = pluck(folder, "rig", "structure.zeta_c=0", "pluck.displacement_m=0.05", "duration_s=40", floor=0.1)
    return fit_damping(p.decay, p.mass, ("linear", "coulomb"))


SETTING = {"quadratic": "quadratic_N_s2_m2", "coulomb": "coulomb_N"}


def damping_law(folder: Path, law: str, value: float, parasitic: DampingFit) -> dict[str, float]:
    """A pluck with one damping law at `value`: the constant fitted (less the rig's own), its
    misfit, and the misfit of the other law fitted instead."""
    other = "coulomb" if law == "quadratic" else "quadratic"
    p = pluck(folder, law, "structure.zeta_c=0", f"structure.damper.{SETTING[law]}={value}",
              "pluck.displacement_m=0.05", "duration_s=40", floor=0.2)  # fmt: skip
    fit = fit_damping(p.decay, p.mass, (law,), parasitic)
    wrong = fit_damping(p.decay, p.mass, (other,), parasitic)
    return {"set": value, "fitted": getattr(fit, law), "misfit": fit.misfit, "other_law_misfit": wrong.misfit}


def harvester(folder: Path, zeta_h: float = 0.01, zeta_c: float = 0.002) -> dict[str, float]:
    """The recorded harvester power against c_h⟨ẏ²⟩ of the measured motion, and the decay's ζ
    against a linear structure damped by ζ_c + ζ_h."""
    p = pluck(folder, "harvester", f"structure.zeta_c={zeta_c}", f"structure.damper.zeta_harvester={zeta_h}",
              "pluck.displacement_m=0.05", "duration_s=30")  # fmt: skip
    with h5py.File(p.path) as f:
        t, y, power = (f[f"channels/{k}"][...] for k in ("t", "y", "p_harvest"))
    c_h = 2 * zeta_h * float(p.record.constants.omega_n) * p.mass
    after = t > float(p.record.extra["release_s"]) + 0.1
    v = np.gradient(y, t)
    lin = pluck(folder, "harvester-linear", f"structure.zeta_c={zeta_c + zeta_h}",
                "pluck.displacement_m=0.05", "duration_s=30")  # fmt: skip
    return {
        "mean_power_W": float(np.mean(power[after])), "c_h_mean_v2_W": c_h * float(np.mean(v[after] ** 2)),
        "held_power_max_W": float(np.max(power[t < 1.9])), "zeta": p.decay.zeta,
        "zeta_linear": lin.decay.zeta,
    }  # fmt: skip


def harvester_in_water(folder: Path, zeta_h: float = 0.01) -> dict[str, float]:
    """The shipped free-vibration tow with a harvester beside ζ_c: over the steady cycles,
    the fluid's mean power input ⟨F_w ẏ⟩ = c_eff ⟨ẏ²⟩ (the analysis's F_v) against the
    structural and harvester damping power (B + c_h)⟨ẏ²⟩, and the recorded P_harvest against
    c_h ⟨ẏ²⟩: energy in against energy out."""
    from vivrig.analysis import analyze

    L = load_experiment(find("vcta/free.toml"), [f"structure.damper.zeta_harvester={zeta_h}"])
    out = folder / f"harvester-water-{zeta_h:g}.h5"
    res = execute(L, out)
    if res.verdict != "valid":
        raise RuntimeError(f"free vibration with a harvester: {res.verdict}: {res.abort_reason}")
    r = load_h5(out)
    a = analyze(r)
    sp = L.exp.structure
    M = sp.m_star * displaced_mass(r.constants.rho, r.constants.D, r.constants.L)
    b, c_h = 2 * sp.zeta_c * sp.omega_n * M, 2 * zeta_h * sp.omega_n * M
    v2 = float(np.mean((a.cycles["omega"] * a.cycles["y0"]) ** 2)) / 2  # ⟨ẏ²⟩ of each cycle, (ω y0)²/2
    return {
        "A_D": a.summary["A_D"][0], "c_eff_N_s_m": a.summary["c_eff"][0], "B_plus_c_h_N_s_m": b + c_h,
        "fluid_over_damping_power": a.summary["c_eff"][0] / (b + c_h),
        "P_harvest_W": a.summary["P_harvest"][0], "c_h_mean_v2_W": c_h * v2,
    }  # fmt: skip


HARDENING_IN_WATER, SOFTENING_IN_WATER = 60.0, -8.0  # k₃/k₁ [1/m²]: ω_eq/ω_n ≈ 1.15 and 0.98 at A* ≈ 1.1
WATER_OMEGA_NS = tuple(round(2.6 + 0.2 * i, 2) for i in range(13))  # V_rn 4.1 to 7.9 at 0.25 m/s
# a softening spring keeps its well beyond the hard travel only if that travel is short
SOFTENING_SUPERVISOR = (
    "supervisor.hard_travel_m=0.18", "supervisor.soft_travel_m=0.15", "supervisor.max_velocity_m_s=1.0",
    "supervisor.max_following_error_m=0.01",
)  # fmt: skip


def duffing_in_water(
    alpha: float, omega_ns: tuple[float, ...] = WATER_OMEGA_NS, sets: tuple[str, ...] = ()
) -> list:
    """The shipped free-vibration tow (m* = 4, ζ_c = 0.01) through lock-in with a cubic spring
    k₁(y + α y³) (α = 0: linear): per ω_n, A/D, f* = ω/ω_n, V_rn = 2πU/(ω_n D) and V_r,eq =
    2πU/(ω_eq D) with ω_eq = ω_n √(1 + ¾ α A²), the frequency the spring has at the
    response's amplitude (the describing function's backbone)."""
    from vivrig.analysis import analyze
    from vivrig.errors import DataError

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for wn in omega_ns:
            spring = (
                ["structure.spring.kind=cubic", f"structure.spring.k3_over_k1_per_m2={alpha}"]
                if alpha
                else []
            )
            L = load_experiment(find("vcta/free.toml"), [f"structure.omega_n={wn}", *spring, *sets])
            out = Path(tmp) / "tow.h5"
            res = execute(L, out)
            try:
                a = analyze(load_h5(out)) if res.verdict == "valid" else None
            except DataError:
                a = None
            c = L.exp.tow.speed_m_s, L.rig.cylinder.D
            amp = a.summary["A_D"][0] * c[1] if a else float("nan")
            w_eq = wn * math.sqrt(1 + 0.75 * alpha * amp * amp) if a else float("nan")
            rows.append({
                "omega_n": wn, "A_D": amp / c[1], "f_star": a.summary["omega"][0] / wn if a else float("nan"),
                "V_rn": 2 * math.pi * c[0] / (wn * c[1]), "V_r_eq": 2 * math.pi * c[0] / (w_eq * c[1]),
                "verdict": res.verdict,
            })  # fmt: skip
    return rows


def collapse(linear: list, nonlinear: list) -> dict[str, float]:
    """How far a nonlinear response lies from the linear one, each point against the linear
    curve interpolated at the same V_rn and at its own V_r,eq (rms of A/D differences), and
    its peak's shift in V_rn against the shift ω_eq/ω_n at the peak amplitude predicts."""
    v_lin = np.array([r["V_rn"] for r in linear])[::-1]
    a_lin = np.array([r["A_D"] for r in linear])[::-1]
    inside = [
        r for r in nonlinear if v_lin[0] <= r["V_r_eq"] <= v_lin[-1] and v_lin[0] <= r["V_rn"] <= v_lin[-1]
    ]
    a = np.array([r["A_D"] for r in inside])
    at_vrn = np.interp([r["V_rn"] for r in inside], v_lin, a_lin)
    at_veq = np.interp([r["V_r_eq"] for r in inside], v_lin, a_lin)

    def peak(v: np.ndarray, amp: np.ndarray) -> float:
        i = int(np.clip(np.argmax(amp), 1, len(amp) - 2))
        c2, c1, _ = np.polyfit(v[i - 1 : i + 2], amp[i - 1 : i + 2], 2)
        return float(-c1 / (2 * c2))

    v_nl = np.array([r["V_rn"] for r in nonlinear])[::-1]
    a_nl = np.array([r["A_D"] for r in nonlinear])[::-1]
    top = nonlinear[int(np.argmax([r["A_D"] for r in nonlinear]))]
    return {
        "rms_against_V_rn": float(np.sqrt(np.mean((a - at_vrn) ** 2))),
        "rms_against_V_r_eq": float(np.sqrt(np.mean((a - at_veq) ** 2))),
        "points": len(inside),
        "peak_shift": peak(v_nl, a_nl) / peak(v_lin, a_lin),
        "predicted_peak_shift": top["V_rn"] / top["V_r_eq"],
    }


def run_all(folder: Path | None = None) -> dict[str, object]:
    """Every check, as docs/structures.md tabulates them, the lock-in sweeps in water with
    hardening and softening springs beside their linear ones (the softening pair with the
    shorter travel its well needs), and the two-axis checks (`vivrig.experiments.two_axis`);
    runs on the shipped reference rig, records in `folder`."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(folder or tmp)
        f.mkdir(parents=True, exist_ok=True)
        parasitic = rig_damping(f)
        linear, hard = duffing_in_water(0.0), duffing_in_water(HARDENING_IN_WATER)
        linear_short = duffing_in_water(0.0, sets=SOFTENING_SUPERVISOR)
        soft = duffing_in_water(SOFTENING_IN_WATER, sets=SOFTENING_SUPERVISOR)
        return {
            "two_axis": two_axis.run_all(f),
            "duffing_hardening": duffing_backbone(f, 160.0, 0.05),
            "duffing_softening": duffing_backbone(f, -3.5, 0.2),
            "energy_zeta_linear": energy_loss_zeta(f, 0.0),
            "energy_zeta_duffing": energy_loss_zeta(f, 160.0),
            "piecewise": piecewise_period(f),
            "rig_damping": parasitic.to_json(),
            "quadratic": damping_law(f, "quadratic", 5.0, parasitic),
            "coulomb": damping_law(f, "coulomb", 0.3, parasitic),
            "harvester": harvester(f),
            "harvester_in_water": harvester_in_water(f),
            "lock_in": {
                "hardening": {"alpha_per_m2": HARDENING_IN_WATER, "linear": linear, "nonlinear": hard,
                              "collapse": collapse(linear, hard)},
                "softening": {"alpha_per_m2": SOFTENING_IN_WATER, "linear": linear_short, "nonlinear": soft,
                              "collapse": collapse(linear_short, soft)},
            },
        }  # fmt: skip
