"""The few relations of the paper that several parts of vivrig use, each written once."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def displaced_volume(D: float, L: float) -> float:
    """∇ = π D² L / 4 of a cylinder of diameter D and span L [m³]."""
    return math.pi * D**2 * L / 4.0


def displaced_mass(rho: float, D: float, L: float) -> float:
    """ρ∇ [kg]: the mass ratio m* = M/(ρ∇) is taken against it, and potential flow's added
    mass of a circular cylinder is C_A ρ∇ with C_A = 1."""
    return rho * displaced_volume(D, L)


def eq7_zeta(force_in_phase_per_amplitude: ArrayLike, omega: ArrayLike, omega_n: float, M: float):
    """Eq. 7: the damping ratio of a structure of mass M [kg] and natural frequency ω_n
    [rad/s] oscillating y = y0 sin ωt under a force whose part in phase with the velocity
    has amplitude F_v: ζ = F_v / (2 y0 ω ω_n M). Takes F_v/y0 [N/m]."""
    return np.asarray(force_in_phase_per_amplitude) / (2.0 * np.asarray(omega, dtype=float) * omega_n * M)


def zeta_from_response(H: ArrayLike, omega: ArrayLike, omega_n: float, M: float):
    """Eq. 7 for a frequency response y/F = H: F/y = 1/H, whose imaginary part is F_v/y0."""
    return eq7_zeta(np.imag(1.0 / np.asarray(H)), omega, omega_n, M)


def potential_added_mass(coefficient: float, rho: float, D: float, L: float) -> float:
    """m_a = C_A ρ∇ [kg]: potential flow's added mass of a cylinder (C_A = 1 for a circle).
    Linear in the acceleration, it sits with the structure's own mass (the twin folds it into
    the plant's masses, a rig-free run onto the ideal structure's)."""
    return coefficient * displaced_mass(rho, D, L)
