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
from vivrig.design import dominant_poles
from vivrig.runtime.configure import controller_for
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute


@dataclass(frozen=True)
class PluckResult:
    """One pluck test: the controller, ζ_c, ζ measured by logarithmic decrement, the
    dominant closed-loop poles' ζ, and the cycles used."""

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
    updates: dict | None = None,
    duration_s: float = 42.0,
) -> list[PluckResult]:
    """One pluck per compensation and ζ_c; `sets` are CLI overrides, `updates` typed ones."""
    base = load_experiment(experiment, sets, updates)
    out: list[PluckResult] = []
    with tempfile.TemporaryDirectory() as tmp:
        for comp in compensations:
            for z in zetas:
                L = base.with_updates({
                    "mode": "pluck", "structure.zeta_c": float(z), "design.compensation": comp,
                    "design.allow_unstable_controller": z == 0, "duration_s": float(duration_s),
                })  # fmt: skip
                ctrl = controller_for(L)
                path = Path(tmp) / f"pluck_{comp}_{z}.h5"
                execute(L, path, controller=ctrl)
                with open_h5(path) as f:
                    t, y = f["channels/t"][...], f["channels/y"][...]
                after = t > L.exp.pluck.hold_s + L.exp.pluck.release_s + 0.5
                y0 = abs(L.exp.pluck.displacement_m)
                zm, wd, n = log_decrement(
                    t[after], y[after] * math.copysign(1.0, L.exp.pluck.displacement_m), floor=0.02 * y0
                )
                out.append(PluckResult(comp, z, zm, dominant_poles(L.rig, ctrl)["zeta"], wd, n))
    return out


def as_rows(results: list[PluckResult]) -> list[dict]:
    """The plucks as result rows, each with its discrepancy ζ − ζ_model."""
    return [asdict(r) | {"discrepancy": r.discrepancy} for r in results]
