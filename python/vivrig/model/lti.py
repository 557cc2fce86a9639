"""State-space helpers: frequency responses without polynomials.

A high-order transfer function multiplied out as polynomials loses its poles (the
coefficients of the order-15 loop of Eq. 22 span ~16 decades), so every block here is a
state-space system and every frequency response is evaluated by solving (jωI − A) X = B.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import linalg

Complex = NDArray[np.complex128]


def zoh(A: ArrayLike, B: ArrayLike, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization over a step h: Φ = e^{Ah}, Γ = ∫₀ʰ e^{Aσ} dσ B,
    both from one matrix exponential of the block matrix [[A, B], [0, 0]] h."""
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A * h, B * h
    e = linalg.expm(big)
    return e[:n, :n], e[:n, n:]


def ss(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, dt: float | None = None):
    """A python-control StateSpace, continuous unless `dt` is given."""
    args = (np.atleast_2d(A), np.atleast_2d(B), np.atleast_2d(C), np.atleast_2d(D))
    return control.StateSpace(*args) if dt is None else control.StateSpace(*args, dt)


def named(sys: control.StateSpace, name: str, inputs: list[str], outputs: list[str]) -> control.StateSpace:
    """`sys` with its signals and itself named as the paper names them (F_f, v_c, y, …), where
    python-control would call them u[0], y[0] and the system sys[92]."""
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    return control.ss(A, B, C, D, sys.dt, inputs=inputs, outputs=outputs, name=name)


def freqresp(sys: control.StateSpace, omega: ArrayLike) -> Complex:
    """Frequency response array of shape (n_out, n_in, n_omega).

    Continuous systems are evaluated at s = jω, discrete ones at z = exp(jωT).
    Solved per frequency (batched), never through a characteristic polynomial.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    pts = np.exp(1j * w * sys.dt) if sys.isdtime(strict=True) else 1j * w
    if n == 0:
        return np.repeat(D[:, :, None].astype(complex), len(w), axis=2)
    M = pts[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B, (len(w), *B.shape)))
    H = np.einsum("ij,wjk->wik", C, X) + D[None]
    return np.moveaxis(H, 0, 2)


def siso_freqresp(sys: control.StateSpace, omega: ArrayLike, out: int = 0, inp: int = 0) -> Complex:
    """The frequency response of a single-input single-output system at `omega` [rad/s]."""
    return freqresp(sys, omega)[out, inp]


def differentiate(sys: control.StateSpace) -> control.StateSpace:
    """s·G(s) for a strictly proper continuous G: (A, B, CA, CB)."""
    if np.any(np.asarray(sys.D) != 0):
        raise ValueError("differentiate needs a strictly proper system (D = 0)")
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    return ss(A, B, C @ A, C @ B)


def cascade(*systems: control.StateSpace) -> control.StateSpace:
    """Series connection in signal order: cascade(G1, G2) = G2·G1, in state space."""
    out = systems[0]
    for s in systems[1:]:
        out = control.series(out, s)
    return out
