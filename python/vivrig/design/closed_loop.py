"""The closed loop y/F_w of Eq. 22, continuous (Figs. 4–5) and as the sampled-data system
that actually runs: discrete controller at the loop rate, zero-order hold, sampled delay.

Loop (Fig. 2): F_k = F_w + F_i → filter Q → controller → delay → MEI integrator → drive
→ rig → y and F_i. The inertial force closes a positive loop, so

    y/F_w = R_y D K Q / (1 − R_F D K Q)

with R_y = y/v and R_F = F_i/v from `rig_path_freq`, K the controller (continuous C(jω),
or C_d(e^{jωT}) times the ZOH), D the delay.

Sampled-data responses here are the fundamental (no-alias) component: the force filter
attenuates the first alias at ω_s − ω by > 80 dB on the reference rig.
"""

from __future__ import annotations

import math
from enum import StrEnum

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from vivrig.config import Rig
from vivrig.design.controller import Controller, sos_state_space, tustin_prewarped_fs
from vivrig.design.structure import SimulatedStructure
from vivrig.model import blocks
from vivrig.model.lti import Complex, named, siso_freqresp, ss, zoh
from vivrig.model.plant import Variant, delay_freq, rig_path_freq, sampled_plant_ss


class Forcing(StrEnum):
    """Where the external force enters.

    fluid     a real force on the cylinder, through the analog amplifier filter;
    software  the paper's frequency-response test: a digital force through the digital
              model of the filter, added to the sampled load-cell force.
    """

    fluid = "fluid"
    software = "software"


def desired_freq(structure: SimulatedStructure, omega: ArrayLike) -> Complex:
    """S(jω) = 1/(K − M ω² + j B ω): curve 's' of Figs. 4–5."""
    w = np.asarray(omega, dtype=float)
    return 1.0 / (structure.K - structure.M * w**2 + 1j * structure.B * w)


def zoh_freq(omega: ArrayLike, dt: float) -> Complex:
    """Fundamental of a zero-order hold, normalised to unit DC gain: (1 − e^{−jωT})/(jωT)."""
    x = np.asarray(omega, dtype=float) * dt
    return np.where(x == 0, 1.0 + 0j, (1.0 - np.exp(-1j * x)) / (1j * np.where(x == 0, 1.0, x)))


def software_filter_sos(rig: Rig) -> np.ndarray:
    """Digital model of the amplifier filter that shapes the software force (Tustin,
    pre-warped at the cut-off so the −3 dB point is where the analog one is)."""
    z, p, k = blocks.butterworth_zpk(rig.load_cells.filter_cutoff_hz, rig.load_cells.filter_order)
    wc = 2 * math.pi * rig.load_cells.filter_cutoff_hz
    zd, pd, kd = signal.bilinear_zpk(z, p, k, tustin_prewarped_fs(rig.loop.period, wc))
    return signal.zpk2sos(zd, pd, kd)


def _sampled_delay_freq(rig: Rig, w: np.ndarray) -> Complex:
    lp = rig.loop
    return np.exp(-1j * w * (lp.delay_samples * lp.period + lp.delay_remainder_s))


def loop_parts(
    rig: Rig,
    ctrl: Controller,
    omega: ArrayLike,
    variant: Variant | str = Variant.d,
    sampled: bool = True,
) -> dict[str, Complex]:
    """Per-frequency blocks of the loop: R_y, R_F, Q (analog), K (controller, incl. ZOH when
    sampled) and D (delay)."""
    w = np.asarray(omega, dtype=float)
    v = Variant(variant)
    Ry, RF = rig_path_freq(rig, v, w)
    Q = siso_freqresp(blocks.force_filter(rig), w)
    if sampled:
        K = ctrl.discrete_freq(w) * zoh_freq(w, ctrl.dt)
        D = _sampled_delay_freq(rig, w) if v is Variant.d else np.ones_like(Q)
    else:
        K = ctrl.continuous_freq(w)
        D = delay_freq(rig.loop.delay_s, w) if v is Variant.d else np.ones_like(Q)
    return {"Ry": Ry, "RF": RF, "Q": Q, "K": K, "D": D}


def closed_loop_freq(
    rig: Rig,
    ctrl: Controller,
    omega: ArrayLike,
    *,
    variant: Variant | str = Variant.d,
    sampled: bool = True,
    forcing: Forcing | str = Forcing.software,
) -> Complex:
    """y/F_w at ω: Eq. 22, evaluated block by block (never as a polynomial)."""
    w = np.asarray(omega, dtype=float)
    p = loop_parts(rig, ctrl, w, variant, sampled)
    if Forcing(forcing) is Forcing.software and sampled:
        _, q_in = signal.sosfreqz(software_filter_sos(rig), worN=w * ctrl.dt)
    else:
        q_in = p["Q"]
    fwd = p["D"] * p["K"]
    return p["Ry"] * fwd * q_in / (1.0 - p["RF"] * fwd * p["Q"])


def loop_gain_freq(
    rig: Rig,
    ctrl: Controller,
    omega: ArrayLike,
    *,
    variant: Variant | str = Variant.d,
    sampled: bool = True,
) -> Complex:
    """Loop transfer in the negative-feedback convention, L = −R_F D K Q, so that the
    closed loop is stable with the usual Nyquist reading of 1 + L."""
    p = loop_parts(rig, ctrl, omega, variant, sampled)
    return -p["RF"] * p["D"] * p["K"] * p["Q"]


def _zoh_with_input_delay(A: np.ndarray, B: np.ndarray, T: float, rem: float):
    """ZOH discretization with the input delayed by rem ∈ [0, T):
    x[k+1] = Φ x[k] + Γ0 u[k] + Γ1 u[k−1]."""
    phi, _ = zoh(A, B, T)
    phi_a, g0 = zoh(A, B, T - rem)
    _, g_rem = zoh(A, B, rem)
    return phi, g0, phi_a @ g_rem


def _sampled_closed_loop_sparse(rig: Rig, ctrl: Controller):
    """(A, B, C, D) of the sampled-data loop, A sparse (CSR): the delay's shift register has
    one non-zero per sample, so A holds O(n) entries however long the delay."""
    from scipy import sparse as sp

    T = ctrl.dt
    lp = rig.loop
    pc = sampled_plant_ss(rig)
    Ac, Bc = np.asarray(pc.A), np.asarray(pc.B)
    Cc = np.asarray(pc.C)
    phi, g0, g1 = _zoh_with_input_delay(Ac, Bc, T, lp.delay_remainder_s)
    n_p = phi.shape[0]
    has_rem = lp.delay_remainder_s > 0
    cy, cf = Cc[0:1], Cc[1:2]

    q = sos_state_space(software_filter_sos(rig), T)
    Aq, Bq, Cq, Dq = (np.asarray(m) for m in (q.A, q.B, q.C, q.D))
    k = ctrl.discrete_ss()
    Ak, Bk, Ck, Dk = (np.asarray(m) for m in (k.A, k.B, k.C, k.D))
    nd = lp.delay_samples  # the whole samples of delay: a shift register, v in, v_del out
    nq, nk = Aq.shape[0], Ak.shape[0]
    nr = 1 if has_rem else 0
    n = n_p + nq + nk + nd + nr
    ip, iq, ik, idl, ir = 0, n_p, n_p + nq, n_p + nq + nk, n_p + nq + nk + nd

    def sel(i0: int, width: int, rows) -> sp.csr_matrix:
        rows = sp.csr_matrix(rows)
        m = rows.shape[0]
        return sp.hstack([sp.csr_matrix((m, i0)), rows, sp.csr_matrix((m, n - i0 - width))], format="csr")

    # u = cf x_p + Cq x_q + Dq f_s ;  v = Ck x_k + Dk u ;  v_del = x_d[last] (or v, no delay)
    u_x = sel(ip, n_p, cf) + sel(iq, nq, Cq)
    u_f = np.hstack([Dq, np.zeros((1, 1))])
    v_x = sel(ik, nk, Ck) + sp.csr_matrix(Dk) @ u_x
    v_f = Dk @ u_f
    if nd:
        last = sp.csr_matrix(([1.0], ([0], [nd - 1])), shape=(1, nd))
        vd_x, vd_f = sel(idl, nd, last), np.zeros((1, 2))
    else:
        vd_x, vd_f = v_x, v_f

    bv, bw = g0[:, 0:1], g0[:, 1:2]
    rows_p = sel(ip, n_p, phi) + sp.csr_matrix(bv) @ vd_x
    B_p = bv @ vd_f + np.hstack([np.zeros((n_p, 1)), bw])
    if has_rem:
        rows_p = rows_p + sel(ir, 1, g1[:, 0:1])
        # the fluid force is held over the whole period, so its input is not delayed
        B_p[:, 1:2] += g1[:, 1:2]
    blocks_A = [rows_p, sel(iq, nq, Aq), sel(ik, nk, Ak) + sp.csr_matrix(Bk) @ u_x]
    blocks_B = [B_p, np.hstack([Bq, np.zeros((nq, 1))]), Bk @ u_f]
    if nd:
        shift = sel(idl, nd, sp.eye(nd, k=-1, format="csr"))
        first = sp.csr_matrix(([1.0], ([0], [0])), shape=(nd, 1))
        blocks_A.append(shift + first @ v_x)
        blocks_B.append(np.vstack([v_f, np.zeros((nd - 1, 2))]))
    if has_rem:
        blocks_A.append(vd_x)
        blocks_B.append(vd_f)
    A = sp.vstack(blocks_A, format="csr")
    B = np.vstack(blocks_B)
    C = sp.vstack([sel(ip, n_p, cy), v_x, u_x]).toarray()
    D = np.vstack([np.zeros((1, 2)), v_f, u_f])
    return A, B, C, D


def sampled_closed_loop(rig: Rig, ctrl: Controller) -> control.StateSpace:
    """The sampled-data loop as one discrete state-space system at the control rate.

    Inputs: (f_software, F_w): a software force sample (through the digital filter model)
    and a fluid force held over the period (through the analog filter).
    Outputs: (y, v_c, u) with u the force sample the controller reads.
    The delay is exact: whole samples as a shift register, any remainder inside the ZOH.
    """
    A, B, C, D = _sampled_closed_loop_sparse(rig, ctrl)
    loop = ss(A.toarray(), B, C, D, ctrl.dt)
    return named(loop, "sampled closed loop", ["f_software", "F_w"], ["y", "v_c", "u"])


def closed_loop_poles(rig: Rig, ctrl: Controller) -> np.ndarray:
    """Eigenvalues (z-plane) of the sampled closed loop, every one of them. The loop holds one
    state per period of delay; `loop.delay_s` is held to 1 000 periods (config.py), where the
    dense eigenproblem takes about a second. (ARPACK on the sparse loop was tried: a long delay
    puts hundreds of roots in a ring just inside the unit circle, and neither largest-magnitude
    iteration nor shift-invert finds the outermost of them reliably.)"""
    A, *_ = _sampled_closed_loop_sparse(rig, ctrl)
    return np.linalg.eigvals(A.toarray())


def dominant_poles(rig: Rig, ctrl: Controller) -> dict[str, float]:
    """The lightly damped pole pair nearest the simulated natural frequency, as
    (ω [rad/s], ζ) of its continuous equivalent s = ln(z)/T."""
    z = closed_loop_poles(rig, ctrl)
    s = np.log(z[np.abs(z) > 0].astype(complex)) / ctrl.dt
    s = s[s.imag > 0]
    best = s[np.argmin(np.abs(np.abs(s) - ctrl.structure.omega_n))]
    return {
        "omega": float(abs(best)),
        "zeta": float(-best.real / abs(best)),
        "omega_d": float(best.imag),
    }


def continuous_closed_loop(
    rig: Rig, ctrl: Controller, variant: Variant | str = Variant.d
) -> control.StateSpace:
    """Eq. 22 as one continuous state-space system F_w → y (Padé delay for variant d).

    Composed block by block in state space; its order is the paper's 15 plus the
    rolloffs' 4 and the drive's detail.
    """
    v = Variant(variant)
    Q = blocks.force_filter(rig)
    C = ctrl.continuous_ss()
    D = blocks.pade_delay(rig.loop.delay_s) if v is Variant.d else None
    if v in (Variant.a, Variant.b):
        raise ValueError("variants a and b have an improper inertial path; use closed_loop_freq")
    path = control.series(blocks.integrator(), blocks.drive_structure(rig))  # v -> (y, y_b, y_c, F_i)
    fwd = control.series(Q, C) if D is None else control.series(Q, C, D)
    plant = control.series(fwd, path)  # F_k -> (y, y_b, y_c, F_i)
    # positive feedback F_k = F_w + F_i
    A, B, Cm, Dm = (np.asarray(m) for m in (plant.A, plant.B, plant.C, plant.D))
    cfi, dfi = Cm[3:4], Dm[3:4]
    if abs(dfi[0, 0]) > 0:
        raise ValueError("unexpected feed-through in the inertial path")
    Acl = A + B @ cfi
    return ss(Acl, B, Cm[0:1], Dm[0:1])
