"""Pluck tests (paper, "Pluck tests"): hold the cylinder displaced, release, and take ζ from the
logarithmic decrement of the free decay in air, for a set of commanded ζ_c; compare with the
commanded value and with the damping of the sampled closed loop's dominant poles."""

from __future__ import annotations

import math
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from vivrig.analysis.decay import log_decrement
from vivrig.analysis.record import open_h5
from vivrig.design import design_controller, dominant_poles, from_nondimensional
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

PAPER_ZETA_AT_ZERO = 0.002  # the paper's pluck at ζ_c = 0 (its frequency response suggested 0.003)


@dataclass(frozen=True)
class PluckResult:
    compensation: str
    zeta_c: float
    zeta_measured: float
    zeta_model: float
    omega_d: float
    cycles: int

    @property
    def discrepancy(self) -> float:
        return self.zeta_measured - self.zeta_c


def run_plucks(
    experiment: str | Path,
    zetas: tuple[float, ...] = (0.0, 0.01, 0.02, 0.05),
    compensations: tuple[str, ...] = ("none", "auto"),
    sets: list[str] | None = None,
    *,
    duration_s: float = 42.0,
) -> list[PluckResult]:
    out: list[PluckResult] = []
    with tempfile.TemporaryDirectory() as tmp:
        for comp in compensations:
            for z in zetas:
                run_sets = [
                    *(sets or []),
                    "mode=pluck",
                    f"structure.zeta_c={z}",
                    f"design.compensation={comp}",
                    f"design.allow_unstable_controller={'true' if z == 0 else 'false'}",
                    f"duration_s={duration_s}",
                ]
                L = load_experiment(experiment, run_sets)
                path = Path(tmp) / f"pluck_{comp}_{z}.h5"
                execute(L, path)
                with open_h5(path) as f:
                    t, y = f["channels/t"][...], f["channels/y"][...]
                after = t > L.exp.pluck.hold_s + L.exp.pluck.release_s + 0.5
                y0 = abs(L.exp.pluck.displacement_m)
                zm, wd, n = log_decrement(
                    t[after], y[after] * math.copysign(1.0, L.exp.pluck.displacement_m), floor=0.02 * y0
                )
                s = L.exp.structure
                st = from_nondimensional(L.rig, s.m_star, z, s.omega_n)
                d = design_controller(L.rig, st, comp, allow_unstable_controller=True)
                out.append(PluckResult(comp, z, zm, dominant_poles(L.rig, d.controller)["zeta"], wd, n))
    return out


def as_rows(results: list[PluckResult]) -> list[dict]:
    return [asdict(r) | {"discrepancy": r.discrepancy} for r in results]
