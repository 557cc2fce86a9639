"""Loopshaping controller of Eq. 29, its compensations, and its Tustin discretization.

    C(s) = s·Q̂(s)⁻¹·Λ(s) / [(M s² + B s + K) r₁(s) r₂(s) − M̂_c s²]

Q̂ is the force-filter model (Eq. 20) the controller inverts, r_i the rolloffs of Eq. 28,
Λ the optional lead (s + W)/W of Eq. 32. The controller maps the filtered force F_f [N] to
the velocity command v_c [m/s].

Nothing is ever multiplied out as a polynomial: the denominator's roots are eigenvalues of
a state-space realisation, the frequency response is evaluated factor by factor, and the
discrete controller is a cascade of second-order sections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from vivrig.choices import Compensation
from vivrig.config import Rig
from vivrig.design.structure import SimulatedStructure
from vivrig.errors import DesignError
from vivrig.model.blocks import butterworth_zpk
from vivrig.model.lti import Complex, cascade, differentiate, named, ss


@dataclass(frozen=True)
class Rolloff:
    """A rolloff r(s) = s²/ω_r² + 2ζ_r s/ω_r + 1 (Eq. 28), ω_r [rad/s]."""

    omega: float  # rad/s
    zeta: float

    def freq(self, s: Complex) -> Complex:
        """r(s) = s²/ω_r² + 2ζ_r s/ω_r + 1 (Eq. 28)."""
        return (s / self.omega) ** 2 + 2.0 * self.zeta * s / self.omega + 1.0

    def inverse_ss(self) -> control.StateSpace:
        w, z = self.omega, self.zeta
        return ss([[0.0, 1.0], [-(w**2), -2 * z * w]], [[0.0], [1.0]], [[w**2, 0.0]], [[0.0]])


@dataclass(frozen=True)
class ControllerOptions:
    """Which idealisations to drop; the defaults are the paper's controller."""

    rolloff: bool = True
    filter_cutoff_hz: float | None = None  # model cut-off; None: the rig's amplifier cut-off
    lead_W: float | None = None


@dataclass(frozen=True)
class Law:
    """The controller as the loop runs it (`crates/vivrig-core/src/structure.rs`): the
    simulated structure M ẍ + B ẋ + K x = F_s, the inertia term F_s = F_f + M̂_c R ẍ
    (R = 1/(r₁r₂), Eq. 29 only), and the compensation v_c = d₁ ẍ + H ẋ of
    G = Q̂⁻¹Λ/(r₁r₂) = d₁ s + H(s). H and M̂_c R are Tustin-discretized at the same pre-warp
    as the structure, which the core discretizes itself."""

    mass: float
    damping: float
    stiffness: float
    output_sos: np.ndarray = field(repr=False)
    d1: float
    inertia_sos: np.ndarray = field(repr=False)  # (0, 6): no inertia term

    def config(self) -> dict:
        return {
            "structure": {"kind": "linear", "mass": self.mass, "damping": self.damping,
                          "stiffness": self.stiffness},
            "compensation": {"output_sos": self.output_sos.tolist(), "d1": self.d1,
                             "inertia_sos": self.inertia_sos.tolist()},
        }  # fmt: skip


@dataclass
class Controller:
    """A designed controller: continuous zpk, its discrete SOS realisation, and the law the
    loop runs (the same transfer function, factored into structure and compensation)."""

    structure: SimulatedStructure
    inertia_mass: float
    filter_model_hz: float
    filter_order: int
    rolloffs: tuple[Rolloff, ...]
    lead_W: float | None
    compensation: Compensation
    zeros: np.ndarray
    poles: np.ndarray
    gain: float
    dt: float
    prewarp: float
    sos: np.ndarray = field(repr=False)
    law: Law | None = field(default=None, repr=False)
    # `auto` only: Λ(s) = 1 + λ₁ s + λ₂ s² over (M − M̂_c) s² + B s + K, all times the rolloffs
    shaping: tuple[float, float] | None = None

    @property
    def loop_law(self) -> Law:
        """The law the loop runs; an improper design (no rolloff) has none and cannot run."""
        if self.law is None:
            raise DesignError("the controller is improper (no rolloff): the loop cannot run it")
        return self.law

    # --- continuous ---------------------------------------------------------------
    def continuous_freq(self, omega: ArrayLike) -> Complex:
        """C(jω), evaluated factor by factor from Eq. 29 (valid even when improper)."""
        s = 1j * np.asarray(omega, dtype=float)
        st = self.structure
        _, p, k = butterworth_zpk(self.filter_model_hz, self.filter_order)
        q_inv = np.prod(s[..., None] - p, axis=-1) / k
        r = np.ones_like(s)
        for ro in self.rolloffs:
            r = r * ro.freq(s)
        if self.shaping is not None:
            l1, l2 = self.shaping
            den = ((st.M - self.inertia_mass) * s**2 + st.B * s + st.K) * r
            return s * q_inv * (1.0 + l1 * s + l2 * s**2) / den
        den = (st.M * s**2 + st.B * s + st.K) * r - self.inertia_mass * s**2
        lead = (s + self.lead_W) / self.lead_W if self.lead_W else 1.0
        return s * q_inv * lead / den

    def continuous_ss(self) -> control.StateSpace:
        """python-control StateSpace of C(s) (Eq. 29), filtered force F_f [N] in, velocity
        command v_c [m/s] out, built from its zpk factor pairs."""
        if len(self.zeros) > len(self.poles):
            raise DesignError("the controller is improper (no rolloff); it has no state-space form")
        sos = signal.zpk2sos(self.zeros, self.poles, self.gain, analog=True)
        return named(cascade(*(_biquad_ss(row, None) for row in sos)), "C", ["F_f"], ["v_c"])

    # --- discrete -----------------------------------------------------------------
    def discrete_freq(self, omega: ArrayLike) -> Complex:
        """C_d(e^{jωT}) of the controller as the loop implements it: the structure's own
        sections from the core, the compensation, and the inertia loop closed,
        (d₁ S_a + H S_v) / (1 − M̂_c R S_a). Without a law (an improper design), from the
        sections of the whole."""
        w = np.asarray(omega, dtype=float)
        if self.law is None:
            return signal.sosfreqz(self.sos, worN=w * self.dt)[1]
        from vivrig import _core

        lw = self.law
        s_v, s_a = (
            signal.sosfreqz(row[None, :], worN=w * self.dt)[1]
            for row in _core.linear_structure_sections(
                lw.mass, lw.damping, lw.stiffness, self.dt, self.prewarp
            )
        )
        h = _sos_freq(lw.output_sos, w * self.dt)
        r = _sos_freq(lw.inertia_sos, w * self.dt) if len(lw.inertia_sos) else 0.0
        return (lw.d1 * s_a + h * s_v) / (1.0 - r * s_a)

    def discrete_ss(self) -> control.StateSpace:
        """python-control discrete StateSpace (dt = control period) of the SOS cascade:
        F_f [N] in, v_c [m/s] out."""
        return named(sos_state_space(self.sos, self.dt), "C_d", ["F_f"], ["v_c"])

    def discrete_poles(self) -> np.ndarray:
        return np.concatenate([np.roots(row[3:]) for row in self.sos])

    @property
    def sample_rate_hz(self) -> float:
        return 1.0 / self.dt


def _sos_freq(sos: np.ndarray, wT: np.ndarray) -> Complex:
    """Frequency response of a cascade; an empty cascade is 1."""
    return signal.sosfreqz(sos, worN=wT)[1] if len(sos) else np.ones(len(wT), dtype=complex)


def _split_proper(zeros: np.ndarray, poles: np.ndarray, gain: float):
    """G = d₁ s + H(s) for G = gain·Π(s − z)/Π(s − p) improper by at most one order:
    (d₁, zeros of H, gain of H). The numerator of H, gain·[Π(s − z) − s Π(s − p)], is formed
    in s scaled by the poles' geometric mean, where its coefficients stay of order one (at
    most degree 5 here)."""
    if len(zeros) <= len(poles):
        return 0.0, zeros, gain
    if len(zeros) > len(poles) + 1:
        raise DesignError(
            f"the compensation Q̂⁻¹Λ/(r₁r₂) is improper by {len(zeros) - len(poles)} orders "
            f"({len(zeros)} zeros, {len(poles)} poles): at most one order can act on the "
            "structure's acceleration. Lower load_cells.filter_order or add rolloff"
        )
    w0 = float(np.exp(np.mean(np.log(np.abs(poles))))) if len(poles) else 1.0
    num = np.real(np.poly(zeros / w0))
    den = np.real(np.concatenate([np.poly(poles / w0), [0.0]]))
    rem = num - den  # the leading terms cancel
    scale = gain * w0 ** (len(zeros) - len(poles))  # G(w0·σ) = gain·w0^(nz−np)·num/den
    d1 = gain  # G/s → gain as s → ∞
    lead = rem[1]
    zh = np.roots(rem[1:]) * w0 if len(rem) > 2 else np.array([], dtype=complex)
    # H(w0σ) = scale·(lead·Π(σ − zh/w0))/Π(σ − p/w0); back in s: gain_H = scale·lead·w0^(np − nzh)
    gain_h = float(np.real(scale * lead * w0 ** (len(poles) - len(zh))))
    return float(np.real(d1)), zh, gain_h


def build_law(
    structure: SimulatedStructure,
    mass: float,
    g_zeros: np.ndarray,
    g_poles: np.ndarray,
    g_gain: float,
    inertia_gain: float | None,
    dt: float,
    prewarp: float,
) -> Law:
    """The loop's factored form of a design: the structure with mass `mass`, G = Q̂⁻¹Λ/(r₁r₂)
    given as zpk, and (Eq. 29) the inertia term M̂_c/(r₁r₂), whose poles are G's."""
    d1, zh, kh = _split_proper(np.asarray(g_zeros, complex), np.asarray(g_poles, complex), g_gain)
    out = discretize(zh, g_poles, kh, dt, prewarp)
    inertia = (
        discretize(np.array([]), g_poles, inertia_gain, dt, prewarp)
        if inertia_gain is not None
        else np.zeros((0, 6))
    )
    return Law(mass, structure.B, structure.K, out, d1, inertia)


def sos_state_space(sos: np.ndarray, dt: float) -> control.StateSpace:
    """Discrete StateSpace of a cascade of second-order sections."""
    return cascade(*(_biquad_ss(row, dt) for row in sos))


def _biquad_ss(row: np.ndarray, dt: float | None) -> control.StateSpace:
    """Controllable-canonical realisation of one section (b0 s²+b1 s+b2)/(a0 s²+a1 s+a2),
    or its z⁻¹ counterpart when dt is given."""
    b = np.asarray(row[:3], dtype=float) / row[3]
    a = np.asarray(row[3:], dtype=float) / row[3]
    # H = b0 + ((b1 − b0 a1) x + (b2 − b0 a2)) / (x² + a1 x + a2), x = s or z
    A = np.array([[0.0, 1.0], [-a[2], -a[1]]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[b[2] - b[0] * a[2], b[1] - b[0] * a[1]]])
    D = np.array([[b[0]]])
    return ss(A, B, C, D, dt)


def _denominator_roots(st: SimulatedStructure, rolloffs: tuple[Rolloff, ...], m_hat: float):
    """Roots of (M s² + B s + K) r₁ r₂ − M̂ s², and its leading coefficient.

    The roots are the closed-loop eigenvalues of G = M̂ s² / (P r₁ r₂) under unit positive
    feedback (1 − G = 0), computed in state space rather than from the order-6 polynomial.
    """
    inv_p = ss([[0.0, 1.0], [-st.K / st.M, -st.B / st.M]], [[0.0], [1.0 / st.M]], [[1.0, 0.0]], [[0.0]])
    g = cascade(inv_p, *(r.inverse_ss() for r in rolloffs))
    g = m_hat * differentiate(differentiate(g)) if rolloffs else m_hat * _s2_times_inv_p(st)
    A, B, C, D = (np.asarray(m) for m in (g.A, g.B, g.C, g.D))
    d = float(D[0, 0])
    if abs(1.0 - d) < 1e-12:
        raise DesignError(
            "simulated mass M equals the inertia compensation M̂_c and there is no rolloff: "
            "the controller has no finite poles; raise m* or add rolloff"
        )
    Acl = A + B @ C / (1.0 - d)
    roots = np.linalg.eigvals(Acl)
    lead_coef = st.M * np.prod([1.0 / r.omega**2 for r in rolloffs]) if rolloffs else st.M - m_hat
    return roots, lead_coef


def _s2_times_inv_p(st: SimulatedStructure) -> control.StateSpace:
    """s²/P(s) for P = M s² + B s + K (proper, with feed-through 1/M)."""
    inv_p = ss([[0.0, 1.0], [-st.K / st.M, -st.B / st.M]], [[0.0], [1.0 / st.M]], [[1.0, 0.0]], [[0.0]])
    sp = differentiate(inv_p)  # s/P, strictly proper
    A, B, C = (np.asarray(m) for m in (sp.A, sp.B, sp.C))
    return ss(A, B, C @ A, C @ B)


def tustin_prewarped_fs(dt: float, prewarp: float) -> float:
    """The rate to hand scipy's bilinear transform so that ω = prewarp maps exactly:
    s = (ω_p / tan(ω_p T / 2)) (z − 1)/(z + 1)."""
    return prewarp / (2.0 * math.tan(prewarp * dt / 2.0))


def paper_controller(
    rig: Rig,
    structure: SimulatedStructure,
    compensation: Compensation | str = Compensation.none,
    *,
    options: ControllerOptions | None = None,
    prewarp: float | None = None,
) -> Controller:
    """Eq. 29 (+ Eq. 32) for `structure` on `rig`, continuous and discretized: the forms
    none, lead and filter-cutoff (`auto` is `design.auto.tune_auto`).

    Discretization is Tustin pre-warped at `prewarp`, by default the simulated natural
    frequency ω_n: the band the experiment measures is where the discrete controller must
    equal the continuous one. (Pre-warping each factor at its own corner was tried: it
    moves the low-band error from 1e-11 to 1e-4 and still misses 1 % at 100 Hz, because the
    two Tustin zeros at z = −1 cost cos²(ωT/2); see docs/design.md.)
    """
    comp = Compensation(compensation)
    if comp is Compensation.auto:
        raise DesignError("paper_controller builds none, lead and filter-cutoff; 'auto' is tune_auto")
    opts = options or ControllerOptions()
    rc = rig.controller
    filter_hz = opts.filter_cutoff_hz or rig.load_cells.filter_cutoff_hz
    lead_W = opts.lead_W
    if comp is Compensation.lead:
        lead_W = lead_W or rc.lead_W
    elif comp is Compensation.filter_cutoff:
        filter_hz = rc.filter_model_cutoff_hz
    rolloffs = tuple(Rolloff(2.0 * math.pi * r.freq_hz, r.zeta) for r in rc.rolloff) if opts.rolloff else ()
    m_hat = rig.inertia_mass
    order = rig.load_cells.filter_order

    _, q_poles, q_gain = butterworth_zpk(filter_hz, order)
    zeros = np.concatenate([[0.0], q_poles, [-lead_W] if lead_W else []]).astype(complex)
    poles, lead_coef = _denominator_roots(structure, rolloffs, m_hat)
    gain = float(1.0 / (q_gain * lead_coef * (lead_W if lead_W else 1.0)))

    dt = rig.loop.period
    wp = structure.omega_n if prewarp is None else float(prewarp)
    if not (0 < wp < math.pi / dt):
        raise DesignError(f"prewarp frequency {wp} rad/s must lie in (0, π/T) = (0, {math.pi / dt:.4g})")
    sos = np.zeros((0, 6)) if len(zeros) > len(poles) else discretize(zeros, poles, gain, dt, wp)
    r_gain = float(np.prod([r.omega**2 for r in rolloffs]))
    law = None
    if rolloffs:
        g_zeros = np.concatenate([q_poles, [-lead_W] if lead_W else []])
        g_gain = r_gain / (q_gain * (lead_W if lead_W else 1.0))
        law = build_law(
            structure, structure.M, g_zeros, _rolloff_roots(rolloffs), g_gain, m_hat * r_gain, dt, wp
        )
    return Controller(
        structure=structure,
        inertia_mass=m_hat,
        filter_model_hz=filter_hz,
        filter_order=order,
        rolloffs=rolloffs,
        lead_W=lead_W,
        compensation=comp,
        zeros=zeros,
        poles=poles,
        gain=gain,
        dt=dt,
        prewarp=wp,
        sos=sos,
        law=law,
    )


def _rolloff_roots(rolloffs: tuple[Rolloff, ...]) -> np.ndarray:
    return np.concatenate([np.roots([1.0 / r.omega**2, 2.0 * r.zeta / r.omega, 1.0]) for r in rolloffs])


def discretize(zeros: np.ndarray, poles: np.ndarray, gain: float, dt: float, prewarp: float) -> np.ndarray:
    """Tustin, pre-warped at `prewarp`, realised as second-order sections."""
    if not (0 < prewarp < math.pi / dt):
        raise DesignError(f"prewarp frequency {prewarp} rad/s must lie in (0, π/T) = (0, {math.pi / dt:.4g})")
    zd, pd, kd = signal.bilinear_zpk(zeros, poles, gain, tustin_prewarped_fs(dt, prewarp))
    return signal.zpk2sos(zd, pd, kd)


def shaped_controller(
    rig: Rig, structure: SimulatedStructure, l1: float, l2: float, prewarp: float | None = None
) -> Controller:
    """C(s) = s Q̂⁻¹ (1 + λ₁s + λ₂s²) / {[(M − M̂_c) s² + B s + K] r₁ r₂}: the `auto` form.

    Moving the rolloffs to multiply the whole denominator, inertia term included, makes the
    closed loop (rigid rig, exact filter model) D Λ / ((P − M_c s²) r + M_c s² D Λ); with
    D Λ = r in band it is exactly 1/P. Λ is the causal, band-limited stand-in for r e^{sτ}.
    """
    st, m_hat = structure, rig.inertia_mass
    m_eff = st.M - m_hat
    if m_eff <= 0:
        raise DesignError(
            f"compensation 'auto' needs the simulated mass M = {st.M:.4g} kg to exceed the inertia "
            f"compensation M̂_c = {m_hat:.4g} kg (m* > {m_hat / st.displaced_mass:.3g})"
        )
    rolloffs = tuple(Rolloff(2.0 * math.pi * r.freq_hz, r.zeta) for r in rig.controller.rolloff)
    if len(rolloffs) < 2:
        raise DesignError("compensation 'auto' needs the two rolloffs of controller.rolloff to stay proper")
    _, q_poles, q_gain = butterworth_zpk(rig.load_cells.filter_cutoff_hz, rig.load_cells.filter_order)
    lam_zeros = np.roots([l2, l1, 1.0]) if l2 != 0 else np.array([-1.0 / l1])
    zeros = np.concatenate([[0.0], q_poles, lam_zeros]).astype(complex)
    r_roots = _rolloff_roots(rolloffs)
    poles = np.concatenate([np.roots([m_eff, st.B, st.K]), r_roots]).astype(complex)
    lead_coef = l2 if l2 != 0 else l1
    r_gain = float(np.prod([r.omega**2 for r in rolloffs]))
    gain = float(lead_coef * r_gain / (q_gain * m_eff))
    dt = rig.loop.period
    wp = st.omega_n if prewarp is None else float(prewarp)
    g_zeros = np.concatenate([q_poles, lam_zeros])
    law = build_law(st, m_eff, g_zeros, r_roots, lead_coef * r_gain / q_gain, None, dt, wp)
    return Controller(
        structure=st,
        inertia_mass=m_hat,
        filter_model_hz=rig.load_cells.filter_cutoff_hz,
        filter_order=rig.load_cells.filter_order,
        rolloffs=rolloffs,
        lead_W=None,
        compensation=Compensation.auto,
        zeros=zeros,
        poles=poles,
        gain=gain,
        dt=dt,
        prewarp=wp,
        sos=discretize(zeros, poles, gain, dt, wp),
        law=law,
        shaping=(float(l1), float(l2)),
    )
