"""The blocks of the paper's Fig. 2, each its own state-space system built from a Rig.

Signal names follow the paper: v_c velocity command, ŷ_d integrated command, y_d delayed
command, y bracket position, y_b / y_c beam-end / cylinder-midspan positions, F_m motor
force, F_i inertial force at the load cells, F_k load-cell force, F_f filtered force.
"""

from __future__ import annotations

import control
import numpy as np
from scipy import signal

from vivrig.config import Rig
from vivrig.model.lti import ss


def butterworth(cutoff_hz: float, order: int) -> control.StateSpace:
    """Normalised analog Butterworth low-pass (Eq. 20): unit DC gain, −3 dB at cutoff."""
    wc = 2.0 * np.pi * cutoff_hz
    z, p, k = signal.butter(order, wc, btype="low", analog=True, output="zpk")
    A, B, C, D = signal.zpk2ss(z, p, k)
    return ss(A, B, C, D)


def butterworth_zpk(cutoff_hz: float, order: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles and gain of an analog Butterworth low-pass at `cutoff_hz`, order `order`."""
    wc = 2.0 * np.pi * cutoff_hz
    z, p, k = signal.butter(order, wc, btype="low", analog=True, output="zpk")
    return z, p, float(k)


def force_filter(rig: Rig) -> control.StateSpace:
    """F_f / F_k: the Kistler 5010B amplifiers."""
    return butterworth(rig.load_cells.filter_cutoff_hz, rig.load_cells.filter_order)


def pade_delay(tau: float) -> control.StateSpace:
    """2nd-order Padé approximant of e^(−sτ) (Eq. 9 with its sign misprint fixed):

        (s² − 6s/τ + 12/τ²) / (s² + 6s/τ + 12/τ²)

    All-pass: unit magnitude, phase −ωτ to third order.
    """
    if tau == 0.0:
        return ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]])
    a1, a0 = 6.0 / tau, 12.0 / tau**2
    # controllable canonical form of 1 + (−12 s/τ)/(s² + a1 s + a0)
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[0.0, -2.0 * a1]])
    return ss(A, B, C, [[1.0]])


def integrator() -> control.StateSpace:
    """The MEI board integrates the velocity command: ŷ_d = v_c / s."""
    return ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])


def servo(rig: Rig) -> control.StateSpace:
    """F_m / e of Eq. 8: k_v k_enc (K_p + K_d δt s) / (k_m (1 + T_m s))."""
    d = rig.drive
    ks, kd, tm = d.stiffness, d.damping, d.Tm
    # (kd s + ks)/(tm s + 1) = kd/tm + (ks − kd/tm)/(tm s + 1)
    return ss([[-1.0 / tm]], [[1.0]], [[(ks - kd / tm) / tm]], [[kd / tm]])


def _mck(rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = rig.structure
    M = np.diag([s.M0, 2 * s.Mb1, s.Mc1])
    K = np.array(
        [
            [s.K0 + 2 * s.Kb1, -2 * s.Kb1, 0.0],
            [-2 * s.Kb1, 2 * s.Kb1 + s.Kc1, -s.Kc1],
            [0.0, -s.Kc1, s.Kc1],
        ]
    )
    C = np.array(
        [
            [s.B0 + 2 * s.Bb1, -2 * s.Bb1, 0.0],
            [-2 * s.Bb1, 2 * s.Bb1 + s.Bc1, -s.Bc1],
            [0.0, -s.Bc1, s.Bc1],
        ]
    )
    return M, C, K


def _inertial_force_row(rig: Rig) -> np.ndarray:
    """F_i = −[M'_c1 (ÿ_c − ÿ_b) + M_c ÿ_b] (Eq. 18) as weights on (ÿ, ÿ_b, ÿ_c)."""
    mcp, mc = rig.structure.Mc1_prime, rig.cylinder.M_c
    return -np.array([0.0, mc - mcp, mcp])


def loaded_structure(rig: Rig) -> control.StateSpace:
    """The free 3-mass rig on its spring K0 (Eqs. 10–17) under the motor force and a fluid
    force on the cylinder.

    Inputs F_m, F_w; outputs y, y_b, y_c and F_i (Eq. 18). States (y, y_b, y_c, ẏ, ẏ_b, ẏ_c).
    The fluid force acts on the cylinder: the share M'_c1/M_c drives the bending mode, the
    rest goes straight to the beam ends, as a uniform load on a simply supported beam does.
    """
    M, C, K = _mck(rig)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ C]])
    share = rig.structure.Mc1_prime / rig.cylinder.M_c
    forces = np.array([[1.0, 0.0], [0.0, 1.0 - share], [0.0, share]])  # columns: F_m, F_w
    B = np.vstack([np.zeros((3, 2)), Mi @ forces])
    acc_rows = A[3:, :]  # accelerations as functions of the state ...
    acc_in = B[3:, :]  # ... and of the forces
    fi = _inertial_force_row(rig)
    Cout = np.vstack([np.eye(3, 6), fi @ acc_rows])
    Dout = np.vstack([np.zeros((3, 2)), fi @ acc_in])
    return control.ss(A, B, Cout, Dout, inputs=["F_m", "F_w"], outputs=["y", "y_b", "y_c", "F_i"],
                      name="structure")  # fmt: skip


def structure(rig: Rig) -> control.StateSpace:
    """The free 3-mass rig on its spring K0 under the motor force alone: input F_m; outputs
    y, y_b, y_c and F_i (Eq. 18)."""
    return loaded_structure(rig)[:, 0]


def held_structure(rig: Rig) -> control.StateSpace:
    """The rig with the bracket motion y prescribed (y/y_d = 1: Fig. 3 'b').

    Input ẏ (so that no derivative of the input is needed); outputs y and F_i (Eq. 19).
    States (y, y_b, y_c, ẏ_b, ẏ_c).
    """
    M, C, K = _mck(rig)
    m = np.diag(M)[1:]
    # rows of the beam-end and cylinder equations, split into the prescribed y and the free dofs
    Kf, Cf = K[1:, 1:], C[1:, 1:]
    ky, cy = K[1:, 0], C[1:, 0]
    Mi = np.diag(1.0 / m)
    A = np.zeros((5, 5))
    A[1:3, 3:5] = np.eye(2)
    A[3:5, 0] = -Mi @ ky
    A[3:5, 1:3] = -Mi @ Kf
    A[3:5, 3:5] = -Mi @ Cf
    B = np.zeros((5, 1))
    B[0, 0] = 1.0
    B[3:5, 0] = -Mi @ cy
    fi = _inertial_force_row(rig)[1:]
    Cout = np.vstack([np.eye(1, 5), fi @ A[3:5, :]])
    Dout = np.array([[0.0], [fi @ B[3:5, 0]]])
    return ss(A, B, Cout, Dout)


def drive_structure(rig: Rig) -> control.StateSpace:
    """The MEI servo closed around the rig: input y_d; outputs y, y_b, y_c, F_i (Eq. 21).

    Built as one state-space interconnection so that the structure's antiresonances in
    y/F_m and the matching poles of F_i/y cancel exactly instead of as 0·∞.
    """
    sv, st = servo(rig), structure(rig)
    As, Bs, Cs, Ds = (np.asarray(m) for m in (sv.A, sv.B, sv.C, sv.D))
    At, Bt, Ct, Dt = (np.asarray(m) for m in (st.A, st.B, st.C, st.D))
    cy = Ct[0:1, :]  # y = cy x_t (no feedthrough from F_m)
    # servo: x_s' = As x_s + Bs (y_d − y);  F_m = Cs x_s + Ds (y_d − y)
    A = np.block([[As, -Bs @ cy], [Bt @ Cs, At - Bt @ Ds @ cy]])
    B = np.vstack([Bs, Bt @ Ds])
    C = np.hstack([Dt @ Cs, Ct - Dt @ Ds @ cy])
    D = Dt @ Ds
    return ss(A, B, C, D)


def structural_modes(rig: Rig) -> dict[str, list[tuple[float, float]]]:
    """Natural frequencies [rad/s] and damping ratios of the structural model.

    'free': the rig on its spring as the motor sees it (poles of Eqs. 10–12);
    'held': the rig with y held by the servo (poles of Eq. 19), the modes the load cells see.
    Overdamped pairs show as real poles and are reported with ζ = 1.
    """

    def modes(A: np.ndarray) -> list[tuple[float, float]]:
        ev = np.linalg.eigvals(A)
        ev = ev[ev.imag >= -1e-9]
        out = sorted((float(abs(e)), float(min(1.0, -e.real / abs(e)))) for e in ev if abs(e) > 1e-9)
        return out

    return {
        "free": modes(np.asarray(structure(rig).A)),
        "held": modes(np.asarray(held_structure(rig).A)[1:, 1:]),
    }


def undamped_modes(rig: Rig) -> dict[str, list[float]]:
    """Undamped natural frequencies [rad/s]: eigenvalues of M⁻¹K, free and held."""
    M, _, K = _mck(rig)
    free = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real))
    held = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M[1:, 1:], K[1:, 1:])).real))
    return {"free": [float(x) for x in free], "held": [float(x) for x in held]}
