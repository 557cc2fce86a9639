"""The plant F_fi / v_c (Eq. 24, Fig. 3) and the rig path seen by the controller.

Variants follow Fig. 3:
  a  filter only: y/ŷ_d = 1, y/y_d = 1, F_i/y = −M_c s²
  b  filter and structural model: y/ŷ_d = 1, y/y_d = 1
  c  filter, structure and drive: y/ŷ_d = 1
  d  full model: c plus the delay τ (Padé in continuous analysis)
"""

from __future__ import annotations

from enum import StrEnum

import control
import numpy as np
from numpy.typing import ArrayLike

from vivrig.config import Rig
from vivrig.model import blocks
from vivrig.model.lti import Complex, cascade, differentiate, freqresp, named, siso_freqresp


class Variant(StrEnum):
    """The plant variants of Fig. 3: (a) the amplifiers' filter on the inertial force of the
    mass outside the load cells, (b) with the held structure, (c) with the drive, (d) the full
    model with the loop delay."""

    a = "a"
    b = "b"
    c = "c"
    d = "d"


VARIANT_LABELS = {
    "a": "a: filter",
    "b": "b: filter + structure",
    "c": "c: filter + structure + drive",
    "d": "d: full model (+ delay)",
    "s": "s: desired system",
}


def rig_path_freq(rig: Rig, variant: Variant | str, omega: ArrayLike) -> tuple[Complex, Complex]:
    """(y/v, F_i/v) at s = jω, where v is the velocity command after the delay.

    Includes the MEI integrator; excludes the delay and the force filter.
    """
    v = Variant(variant)
    w = np.asarray(omega, dtype=float)
    s = 1j * w
    if v is Variant.a:
        return 1.0 / s, -rig.cylinder.M_c * s
    if v is Variant.b:
        return 1.0 / s, siso_freqresp(blocks.held_structure(rig), w, out=1)
    R = freqresp(blocks.drive_structure(rig), w)
    return R[0, 0] / s, R[3, 0] / s


def delay_freq(tau: float, omega: ArrayLike, exact: bool = False) -> Complex:
    """e^(−jωτ) if exact, else the 2nd-order Padé used in continuous analysis."""
    w = np.asarray(omega, dtype=float)
    if exact:
        return np.exp(-1j * w * tau)
    return siso_freqresp(blocks.pade_delay(tau), w)


def plant_freq(rig: Rig, variant: Variant | str, omega: ArrayLike) -> Complex:
    """F_fi / v_c of Eq. 24 at s = jω, block by block."""
    v = Variant(variant)
    w = np.asarray(omega, dtype=float)
    _, RF = rig_path_freq(rig, v, w)
    Q = siso_freqresp(blocks.force_filter(rig), w)
    D = delay_freq(rig.loop.delay_s, w) if v is Variant.d else 1.0
    return D * RF * Q


def plant_ss(rig: Rig, variant: Variant | str = Variant.d) -> control.StateSpace:
    """State-space realisation of F_fi / v_c (Eq. 24), proper for every variant: velocity
    command v_c [m/s] in, filtered inertial force F_fi [N] out."""
    return named(_plant_ss(rig, Variant(variant)), f"P_{Variant(variant).value}", ["v_c"], ["F_fi"])


def _plant_ss(rig: Rig, v: Variant) -> control.StateSpace:
    Q = blocks.force_filter(rig)
    if v is Variant.a:
        return -rig.cylinder.M_c * differentiate(Q)  # −M_c s·Q(s): F_i/v = −M_c s
    if v is Variant.b:
        return cascade(blocks.held_structure(rig)[1, 0], Q)
    path = cascade(blocks.integrator(), blocks.drive_structure(rig)[3, 0], Q)
    if v is Variant.c:
        return path
    return cascade(blocks.pade_delay(rig.loop.delay_s), path)


def sampled_plant_ss(rig: Rig) -> control.StateSpace:
    """Continuous plant for the sampled loop: inputs (v, F_w), outputs (y, F_fi).

    v is the velocity command as it reaches the MEI board (the sampled delay is kept
    outside, as whole samples); F_w is the fluid force adding to F_i at the load cells.
    """
    integ = blocks.integrator()
    ds = blocks.drive_structure(rig)
    Q = blocks.force_filter(rig)
    path = cascade(integ, ds)  # v -> (y, y_b, y_c, F_i)
    Ap, Bp, Cp, Dp = (np.asarray(m) for m in (path.A, path.B, path.C, path.D))
    Aq, Bq, Cq = (np.asarray(m) for m in (Q.A, Q.B, Q.C))
    n_p, n_q = Ap.shape[0], Aq.shape[0]
    cfi, dfi = Cp[3:4, :], Dp[3:4, :]
    A = np.block([[Ap, np.zeros((n_p, n_q))], [Bq @ cfi, Aq]])
    B = np.block([[Bp, np.zeros((n_p, 1))], [Bq @ dfi, Bq]])
    C = np.block([[Cp[0:1, :], np.zeros((1, n_q))], [np.zeros((1, n_p)), Cq]])
    D = np.zeros((2, 2))
    return named(control.StateSpace(A, B, C, D), "sampled plant", ["v", "F_w"], ["y", "F_fi"])
