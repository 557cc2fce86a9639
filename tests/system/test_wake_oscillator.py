"""The wake oscillator the water model was chosen against (Facchinetti, de Langre & Biolley
2004; docs/fluid-models.md): its lock-in on the ideal structure, checked against the
averaged van der Pol balance, and why it loses: its peak is set by the fluid damping γ, not by
mass–damping the way Govardhan & Williamson (2006) measured."""

from __future__ import annotations

import math

import pytest

from vivrig.experiments import wake_oscillator as W


def averaged_peak(gamma: float) -> float:
    """At resonance with no structural damping, the fluid damping balances the wake's force,
    Ŷ = C_L0 q̂/(16π² St² γ), and the van der Pol wake's damping balances the coupling,
    ε (q̂²/4 − 1) q̂ = A Ŷ: one equation in q̂."""
    k = W.CL0 / (16 * math.pi**2 * W.ST**2 * gamma)
    q = 2 * math.sqrt(1 + W.A_COUPLING * k / W.EPSILON)
    return k * q


def test_the_published_oscillator_locks_in_at_the_amplitude_its_averaged_balance_predicts():
    peak = max(W.tow(10.0, u, zeta=0.0)["A_star"] for u in (5.0, 5.5, 6.0))
    assert peak == pytest.approx(averaged_peak(W.GAMMA), rel=0.15)  # ≈ 0.22
    assert W.tow(10.0, 5.5, zeta=0.0)["f_star"] == pytest.approx(1.0, abs=0.03)  # locked near f_N
    assert W.tow(10.0, 9.0, zeta=0.0)["A_star"] < 0.05  # and out of lock-in past it


def test_refitted_to_the_upper_branch_its_peak_falls_with_mass_damping_faster_than_measured():
    """γ = 0.3 reaches A* ≈ 1.1 at α = 0.01, but at α = 0.25 it keeps half of what
    Govardhan & Williamson's law keeps (their shape: 0.739/0.989 = 0.75)."""
    low, mid = W.peak_against_mass_damping((0.002, 0.05), gamma=0.3)
    assert 0.9 < low["A_star_peak"] < 1.3
    measured = mid["shape_gw"] / low["shape_gw"]
    assert mid["A_star_peak"] / low["A_star_peak"] < 0.6 * measured


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="m\\* and U\\* must be > 0"):
        W.tow(0.0, 5.0)
