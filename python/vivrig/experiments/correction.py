"""The paper's damping-ratio correction as a procedure, beside `auto` on the same twin.

1. A constant-ζ_c frequency-response series in air gives the δζ line against ω_mod
   (`vivrig.experiments.freqresp`).
2. For a known forcing frequency ω_f the commanded value is ζ_c = ζ_target − δζ(ω_mod(ω_f)).
3. Free vibration has no forcing frequency in advance: a first constant-ζ_c series in water
   gives the relation ω_n → ω_f (the main frequency of the lift), and each run of the
   constant-ζ_s series commands ζ_c(ω_n) = ζ_target − δζ(ω_mod(ω_f(ω_n))).

The achieved ζ_s is measured through Eq. 7 from each run's C_lv (the fluid's power input equals
the structure's dissipation in steady vibration). With `auto` the loop achieves the commanded
damping, so ζ_c = ζ_target and no series is needed first.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vivrig import paper_values
from vivrig.campaign import Executor
from vivrig.design.correction import DeltaZetaLine, corrected_zeta_c
from vivrig.errors import DesignError
from vivrig.experiments import freevib

MIN_A_D = 0.2  # Eq. 7 needs a steady oscillation well above the noise


@dataclass(frozen=True)
class Achieved:
    """What one method of reaching a target ζ_s achieved across a free-vibration series."""

    method: str
    target: float
    zeta_s: list[float]  # per run with steady motion
    omega_n: list[float]

    @property
    def max_error(self) -> float:
        return float(np.max(np.abs(np.array(self.zeta_s) - self.target))) if self.zeta_s else float("nan")

    @property
    def mean(self) -> float:
        return float(np.mean(self.zeta_s)) if self.zeta_s else float("nan")

    def to_json(self) -> dict:
        return {
            "method": self.method,
            "target": self.target,
            "mean": self.mean,
            "max_error": self.max_error,
            "zeta_s": self.zeta_s,
            "omega_n": self.omega_n,
        }


def omega_f_relation(rows: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """ω_n → ω_f from a constant-ζ_c series (runs with steady motion; else ω_f = ω_n)."""
    ok = sorted((r for r in rows if r["status"] == "ok" and r["A_D"] > MIN_A_D), key=lambda r: r["omega_n"])
    return np.array([r["omega_n"] for r in ok]), np.array([r["omega_f"] for r in ok])


def paper_zeta_c(line: DeltaZetaLine, target: float, omega_n: float, wn_tab, wf_tab) -> float:
    """The ζ_c the paper's correction commands for `target` at `omega_n`, from the δζ line at the
    forcing frequency the uncorrected series found there (0 where the lag alone exceeds it)."""
    wf = float(np.interp(omega_n, wn_tab, wf_tab)) if len(wn_tab) else omega_n
    try:
        return corrected_zeta_c(line, target, wf, omega_n)
    except DesignError:
        return 0.0  # the lag alone exceeds the target here: command none


def achieved(rows: list[dict], method: str, target: float) -> Achieved:
    """ζ_s of the runs in steady lock-in (A/D above MIN_A_D, F_c ≥ 0.95): past the phase jump
    the wake slips, the amplitude wanders, and Eq. 7 measures a transient, not a balance."""
    ok = [r for r in rows if r["status"] == "ok" and r["A_D"] > MIN_A_D and r["F_c"] >= 0.95]
    return Achieved(method, target, [float(r["zeta"]) for r in ok], [float(r["omega_n"]) for r in ok])


def free_vibration_correction(
    experiment: str | Path,
    line: DeltaZetaLine,
    out_dir: Path,
    omega_ns: tuple[float, ...],
    *,
    target: float = paper_values.CORRECTION_TARGET,
    sets: list[str] | None = None,
    executor: Executor | None = None,
    keep_records: bool = True,
    progress: Callable[[], Callable[..., None]] | None = None,
) -> dict:
    """Constant-ζ_c series, then the corrected constant-ζ_s series (paper's controller), and the
    same target with `auto`; returns what each achieved."""

    def series(plan, folder: str, compensation: str) -> list[dict]:
        return freevib.run_series(
            experiment, plan, out_dir / folder, sets=sets, updates={"design.compensation": compensation},
            executor=executor, keep_records=keep_records, progress=progress() if progress else None,
        )  # fmt: skip

    first = series(freevib.plan((target,), omega_ns), "constant_zeta_c", "none")
    wn_tab, wf_tab = omega_f_relation(first)
    plan = freevib.plan((target,), omega_ns, zeta_c_for=lambda z, w: paper_zeta_c(line, z, w, wn_tab, wf_tab))
    corrected = series(plan, "paper_corrected", "none")
    auto = series(freevib.plan((target,), omega_ns), "auto", "auto")
    return {
        "line": {"slope_s_per_rad": line.slope, "intercept": line.intercept},
        "omega_f_relation": {"omega_n": wn_tab.tolist(), "omega_f": wf_tab.tolist()},
        "uncorrected": achieved(first, "paper controller, ζ_c = target", target).to_json(),
        "paper": achieved(corrected, "paper controller, corrected ζ_c", target).to_json(),
        "auto": achieved(auto, "auto, ζ_c = target", target).to_json(),
        "commanded_zeta_c": {str(r.omega_n): r.zeta_c for r in plan},
    }
