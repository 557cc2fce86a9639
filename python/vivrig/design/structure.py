"""The simulated structure: Eq. 23 with mass, M s² + B s + K."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vivrig.config import Rig
from vivrig.errors import ConfigError


@dataclass(frozen=True)
class SimulatedStructure:
    """Desired mass–spring–damper, M = m* ρ ∇, B = 2 ζ_c ω_n M, K = ω_n² M."""

    M: float
    B: float
    K: float
    displaced_mass: float  # ρ ∇ [kg]

    @property
    def m_star(self) -> float:
        return self.M / self.displaced_mass

    @property
    def omega_n(self) -> float:
        return math.sqrt(self.K / self.M)

    @property
    def zeta_c(self) -> float:
        return self.B / (2.0 * math.sqrt(self.K * self.M))

    def as_dict(self) -> dict[str, float]:
        return {
            "M": self.M,
            "B": self.B,
            "K": self.K,
            "m_star": self.m_star,
            "zeta_c": self.zeta_c,
            "omega_n": self.omega_n,
        }


def _check(name: str, value: float, low: float, low_inclusive: bool, hint: str) -> None:
    ok = math.isfinite(value) and (value >= low if low_inclusive else value > low)
    if not ok:
        op = ">=" if low_inclusive else ">"
        raise ConfigError(f"{name}: {value!r} is not allowed; {name} must be finite and {op} {low} {hint}")


def from_nondimensional(rig: Rig, m_star: float, zeta_c: float, omega_n: float) -> SimulatedStructure:
    """Structure from the paper's parameters (m*, ζ_c, ω_n)."""
    _check("m_star", m_star, 0.0, False, "(mass ratio M / ρ∇)")
    _check("zeta_c", zeta_c, 0.0, True, "(commanded damping ratio)")
    _check("omega_n", omega_n, 0.0, False, "[rad/s]")
    md = rig.cylinder.displaced_mass
    M = m_star * md
    return SimulatedStructure(M=M, B=2.0 * zeta_c * omega_n * M, K=omega_n**2 * M, displaced_mass=md)


def from_mbk(rig: Rig, M: float, B: float, K: float) -> SimulatedStructure:
    """Structure from dimensional mass [kg], damping [N s/m] and stiffness [N/m]."""
    _check("M", M, 0.0, False, "[kg]")
    _check("B", B, 0.0, True, "[N s/m]")
    _check("K", K, 0.0, False, "[N/m]")
    return SimulatedStructure(M=M, B=B, K=K, displaced_mass=rig.cylinder.displaced_mass)
