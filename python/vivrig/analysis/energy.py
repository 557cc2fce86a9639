"""The energy a fluid puts into a linear structure over a record, against what the
structure's damping takes out and what it stores: the check that a fluid model on an ideal
structure conserves energy (rig-free records, docs/fluid-models.md).

    ⟨F ẏ⟩ = (B + c_h) ⟨ẏ²⟩ + ΔE / Δt,   E = ½ M ẏ² + ½ K (y − ȳ)²

F is the record's whole fluid force (its lift, which for a rig-free record passed no
amplifier and no rig mass), M = m* ρ∇. On a rig's record the load cells' amplifier delays
the force, so use the analysis's F_v (docs/analysis.md) there instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vivrig.analysis.record import Record
from vivrig.errors import DataError
from vivrig.physics import displaced_mass


@dataclass(frozen=True)
class EnergyBalance:
    """Mean powers over a window [W]: in from the fluid, out through the damping, into storage."""

    fluid_in: float
    damping_out: float
    stored: float

    @property
    def closure(self) -> float:
        """(fluid in − stored) / damping out: 1 where energy is conserved."""
        return (self.fluid_in - self.stored) / self.damping_out


def energy_balance(r: Record, damping: float, window: tuple[float, float]) -> EnergyBalance:
    """Over `window` [s], with the structure's total linear damping `damping` [N·s/m]."""
    if r.constants.amplifier_cutoff_hz is not None:
        raise DataError(
            f"{r.source}: its lift passed the load cells' amplifier; a time-domain energy balance needs "
            "the fluid force itself (a rig-free record), or use the analysis's F_v"
        )
    c = r.constants
    M = c.m_star * displaced_mass(c.rho, c.D, c.L)
    K = M * c.omega_n**2
    sel = (r.t >= window[0]) & (r.t <= window[1])
    if sel.sum() < 64:
        n = int(sel.sum())
        raise DataError(f"{r.source}: window {window} s holds {n} samples; at least 64 are needed")
    v = np.gradient(r.y, r.t)
    energy = 0.5 * M * v**2 + 0.5 * K * (r.y - np.mean(r.y[sel])) ** 2
    i0, i1 = np.flatnonzero(sel)[[0, -1]]
    return EnergyBalance(
        fluid_in=float(np.mean(r.lift[sel] * v[sel])),
        damping_out=float(damping * np.mean(v[sel] ** 2)),
        stored=float((energy[i1] - energy[i0]) / (r.t[i1] - r.t[i0])),
    )
