"""Per-cycle force coefficients (paper Eqs. 1–7) and their run summary.

Conventions, stated and tested:
- y(t) = y0 sin ωt and C_f(t) = −C_la sin ωt + C_lv cos ωt (Eq. 3); C_lv and C_la are the
  projections of Eqs. 4–5 on ẏ and ÿ over each cycle.
- C_lv > 0 when the fluid force does positive work on the cylinder (puts energy in); a pure
  damping force −c ẏ gives C_lv < 0 (PAPER-NOTES).
- Inertial correction: the load cells report F_w + F_i with F_i = −M_c ÿ (Eq. 18, rigid part),
  so F_w = lift + M_c ÿ, using the filtered position twice differentiated; each end cell
  carries M_c/2 unless `end_mass_fraction` says otherwise.
- Amplifier lag: where the record states its load-cell amplifier (a Butterworth low-pass), the
  motion used against the measured force goes through the same amplifier model first, so both
  carry the same lag. In water the force in phase with acceleration is large (C_la ≈ −2 … −3)
  and the 33 Hz amplifier's 0.03 rad lag at 0.5 Hz would otherwise leak ≈ 0.05–0.1 of it
  into C_lv, a quarter of the free-vibration value at ζ = 0.01.
- ζ from Eq. 7 in its force form, F_v/(2 y0 ω ω_n ρ∇ m*), which needs no towing speed (air);
  C_m from Eq. 6 likewise as −F_a'/(ω² y0 ρ∇), F_a' the projection on ÿ in newtons.
- Filtering: zero-phase 4th-order Butterworth, cut-off by the < 0.5 % rule of
  `signals.auto_cutoff_hz` (or given); its exactly known gain at each cycle's frequency is
  then divided out of the amplitudes and force components.
- Steady state: cycles between the first and the last whose amplitude reaches 90 % of the
  median amplitude of the middle half of the record, excluding the first and last cycle
  (filter edges) and, where a carriage-speed channel exists, any cycle outside the span
  where the speed is within 2 % of its plateau. A slowly decaying start-up transient (a
  lightly damped structure beating with its forcing) passes this rule; `skip_s` drops the
  cycles that start before a stated time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vivrig.analysis import signals
from vivrig.analysis.cycles import CycleIntegrator, upward_crossings
from vivrig.analysis.fidelity import warnings as fidelity_warnings
from vivrig.analysis.record import Record
from vivrig.errors import DataError
from vivrig.physics import displaced_mass, eq7_zeta

MIN_CYCLES = 5
SETTLED_FRACTION = 0.9
SPEED_TOLERANCE = 0.02
OMEGA_F_WINDOW_CYCLES = 8

SUMMARY_KEYS = (
    "A_D", "omega", "omega_f", "C_lv", "C_la", "C_l", "phi_deg", "C_m", "zeta",
    "C_d", "F_c", "Re", "V_rn", "V_rm", "V_f", "omega_a", "k_eff", "c_eff", "P_harvest",
)  # fmt: skip

# SI unit of each summary quantity, for tables ("–" dimensionless)
SUMMARY_UNITS = {
    "A_D": "–", "omega": "rad/s", "omega_f": "rad/s", "C_lv": "–", "C_la": "–", "C_l": "–",
    "phi_deg": "°", "C_m": "–", "zeta": "–", "C_d": "–", "F_c": "–", "Re": "–", "V_rn": "–",
    "V_rm": "–", "V_f": "–", "omega_a": "rad/s", "k_eff": "N/m", "c_eff": "N·s/m", "P_harvest": "W",
}  # fmt: skip

CYCLE_COLUMNS = (
    "t_start", "t_end", "omega", "A_D", "y0", "F_v", "F_a", "C_lv", "C_la", "C_l",
    "phi_deg", "C_m", "zeta", "C_d", "F_c", "V_rm", "omega_a", "k_eff", "c_eff", "P_harvest",
)  # fmt: skip


@dataclass
class Options:
    """How a record is analysed: the filter cut-off, the fewest steady cycles, which force
    the coefficients come from, the end cells' share of M_c, and a start-up to skip [s]."""

    cutoff_hz: float | None = None  # None: the automatic rule of signals.auto_cutoff_hz
    min_cycles: int = MIN_CYCLES
    # "lift" (load cells, corrected) or "f_ext" (software force); None: from the record's mode,
    # f_ext for a frequency-response record, lift otherwise
    force_channel: str | None = None
    end_mass_fraction: float = 0.5  # share of M_c carried by end cell a
    skip_s: float = 0.0  # ignore cycles starting before this time (a known start-up transient)


@dataclass
class Analysis:
    """A record's per-cycle force coefficients (the paper's Eqs. 1–7): `cycles` the steady
    cycles' table, `summary` (mean, std) per quantity, the filter used and its amplitude
    distortion (corrected), the steady window [s] and notes on what was assumed."""

    cycles: dict[str, np.ndarray]
    summary: dict[str, tuple[float, float]]
    n_cycles: int
    n_cycles_total: int
    cutoff_hz: float
    amplitude_distortion: float
    steady_window_s: tuple[float, float]
    notes: list[str] = field(default_factory=list)
    # where the run falls in a known deviation of the twin's water (vivrig.analysis.fidelity)
    warnings: list[str] = field(default_factory=list)

    def cycles_frame(self):
        """The per-cycle table as a pandas DataFrame, one row per steady cycle (the cycles the
        summary averages), columns as `CYCLE_COLUMNS`."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.cycles.items()})

    def summary_frame(self):
        """Mean and standard deviation over the steady cycles, one row per quantity."""
        import pandas as pd

        rows = {k: {"mean": m, "std": sd} for k, (m, sd) in self.summary.items()}
        return pd.DataFrame.from_dict(rows, orient="index")

    def __repr__(self) -> str:
        a = self.summary.get("A_D", (math.nan, math.nan))[0]
        c = self.summary.get("C_lv", (math.nan, math.nan))[0]
        return (
            f"Analysis({self.n_cycles} of {self.n_cycles_total} cycles steady, A/D={a:.4g}, "
            f"C_lv={c:.4g}, window {self.steady_window_s[0]:.1f}–{self.steady_window_s[1]:.1f} s)"
        )

    def _repr_html_(self) -> str:
        from vivrig.reprs import html_table

        rows = [(k, f"{m:.5g} ± {sd:.3g}") for k, (m, sd) in self.summary.items()]
        rows += [("filter cut-off", f"{self.cutoff_hz:.4g} Hz"), *(("note", n) for n in self.notes)]
        rows += [("warning", w) for w in self.warnings]
        title = f"per-cycle analysis: {self.n_cycles} of {self.n_cycles_total} cycles steady"
        return html_table(title, rows)

    def plot(self, keys: tuple[str, ...] = ("A_D", "C_lv", "C_la", "phi_deg")):
        """The per-cycle coefficients `keys` against time, with the steady mean ± std: a
        matplotlib Figure of its own (the notebook's backend is left alone)."""
        from vivrig.report.notebook_plots import coefficients_figure

        unknown = [k for k in keys if k not in self.cycles]
        if unknown:
            raise KeyError(
                f"{', '.join(unknown)}: not per-cycle quantities; there are: {', '.join(self.cycles)}"
            )
        return coefficients_figure(self.cycles, self.summary, SUMMARY_UNITS, keys, repr(self))

    def plot_cycles(self):
        """Each steady cycle in the plane of the paper's Fig. 15 (C_lv and C_la against A/D),
        coloured by time: a matplotlib Figure of its own."""
        from vivrig.report.notebook_plots import cycles_map_figure

        return cycles_map_figure(self.cycles, SUMMARY_UNITS, repr(self))

    def summary_json(self) -> dict:
        def clean(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "summary": {k: {"mean": clean(m), "std": clean(s)} for k, (m, s) in self.summary.items()},
            "n_cycles": self.n_cycles,
            "n_cycles_total": self.n_cycles_total,
            "cutoff_hz": self.cutoff_hz,
            "amplitude_distortion": self.amplitude_distortion,
            "steady_window_s": list(self.steady_window_s),
            "notes": self.notes,
            "warnings": self.warnings,
        }


def _circular_deg(a: np.ndarray) -> tuple[float, float]:
    r = np.mean(np.exp(1j * np.radians(a)))
    mean = float(np.degrees(np.angle(r)))
    std = float(np.degrees(math.sqrt(max(0.0, -2.0 * math.log(max(abs(r), 1e-300))))))
    return mean, std


def _steady_mask(amp: np.ndarray, t0: np.ndarray, t1: np.ndarray, r: Record) -> np.ndarray:
    n = len(amp)
    keep = np.ones(n, dtype=bool)
    keep[0] = keep[-1] = False
    if r.u is not None and np.max(np.abs(r.u)) > 0:
        u = np.abs(r.u)
        plateau = float(np.median(u[u > 0.5 * u.max()]))
        ok = np.abs(u - plateau) <= SPEED_TOLERANCE * plateau
        ok_idx = np.nonzero(ok)[0]
        lo, hi = r.t[ok_idx[0]], r.t[ok_idx[-1]]
        keep &= (t0 >= lo) & (t1 <= hi)
    idx = np.nonzero(keep)[0]
    if len(idx) < 3:
        return keep
    mid = idx[len(idx) // 4 : len(idx) - len(idx) // 4] if len(idx) >= 4 else idx
    ref = float(np.median(amp[mid]))
    settled = idx[amp[idx] >= SETTLED_FRACTION * ref]
    if len(settled):
        keep &= (np.arange(n) >= settled[0]) & (np.arange(n) <= settled[-1])
    return keep


def _omega_f(
    force: np.ndarray, t: np.ndarray, dt: float, t_lo: float, t_hi: float, omega: float
) -> tuple[float, float]:
    """Spectral peak of the force in windows of 8 motion cycles over the steady part."""
    span = OMEGA_F_WINDOW_CYCLES * 2 * math.pi / omega
    starts = np.arange(t_lo, t_hi - 0.999 * span, span)
    i0 = np.searchsorted(t, starts)
    i1 = np.searchsorted(t, starts + span)
    vals = [signals.dominant_frequency(force[i:j], dt) for i, j in zip(i0, i1, strict=True) if j - i > 16]
    if not vals:
        i, j = np.searchsorted(t, [t_lo, t_hi])
        vals = [signals.dominant_frequency(force[i:j], dt)]
    return float(np.mean(vals)), float(np.std(vals)) if len(vals) > 1 else float("nan")


def force_channel_for(r: Record, asked: str | None) -> str:
    """The force the coefficients are taken from, checked against the record's mode."""
    mode = r.extra.get("mode")
    if asked not in (None, "lift", "f_ext"):
        raise DataError(f"force channel '{asked}': allowed 'lift' or 'f_ext'")
    if mode == "pluck":
        raise DataError(
            f"{r.source}: a pluck record is a free decay, with no steady forcing for Eq. 7 to read "
            "the damping from; its damping is the logarithmic decrement (`vivrig analyze` gives it "
            "for pluck records, vivrig.analysis.analyze_decay in Python)"
        )
    channel = asked or ("f_ext" if mode == "freqresp" else "lift")
    if mode == "freqresp" and channel == "lift":
        raise DataError(
            f"{r.source}: a frequency-response record is driven by its software force: analyse it "
            "on f_ext (the default for this mode). The load cells carry the cylinder's inertia, "
            "which the correction removes, so Eq. 7 on 'lift' reads noise (ζ ≈ 0, φ ≈ 180°)"
        )
    if channel == "f_ext":
        if r.f_ext is None:
            raise DataError(f"{r.source}: force channel 'f_ext' requested but the record has none")
        if mode is not None and mode != "freqresp":
            raise DataError(
                f"{r.source}: a {mode} record has no software force (f_ext is zero); allowed: 'lift'"
            )
    return channel


def analyze(r: Record, opts: Options | None = None) -> Analysis:
    """Per-cycle coefficients and their mean ± std over the steady part of a record."""
    o = opts or Options()
    c = r.constants
    dt, fs = r.dt, 1.0 / r.dt
    notes: list[str] = []
    channel = force_channel_for(r, o.force_channel)

    y_raw = r.y - np.mean(r.y)
    if np.ptp(y_raw) == 0.0:
        raise DataError(f"{r.source}: record does not oscillate: the position is constant")
    w_osc = signals.dominant_frequency(y_raw, dt)
    frac = signals.oscillation_fraction(y_raw, dt, w_osc)
    if frac < 0.5:
        raise DataError(
            f"{r.source}: record does not oscillate: only {100 * frac:.0f} % of the position "
            f"variance lies near its spectral peak {w_osc:.3g} rad/s (at least 50 % is needed)"
        )
    f_osc = w_osc / (2 * math.pi)
    cutoff = o.cutoff_hz if o.cutoff_hz is not None else signals.auto_cutoff_hz(f_osc)
    if o.cutoff_hz is None and cutoff >= 0.45 * fs:
        raise DataError(
            f"{r.source}: oscillation at {f_osc:.3g} Hz is too close to the Nyquist frequency "
            f"{0.5 * fs:.3g} Hz for the < 0.5 % distortion filter rule"
        )
    distortion = signals.amplitude_distortion(f_osc, cutoff)
    if distortion > signals.MAX_DISTORTION:
        notes.append(
            f"cut-off {cutoff:.4g} Hz distorts the amplitude at {f_osc:.4g} Hz by "
            f"{100 * distortion:.2f} % (> 0.5 %)"
        )
    sos = signals.lowpass_sos(cutoff, fs)
    y = signals.zero_phase(sos, y_raw)
    yd = signals.first_derivative(y, dt)
    ydd = signals.second_derivative(y, dt)

    if channel == "lift" and c.amplifier_cutoff_hz is not None and c.amplifier_order is not None:
        # the motion as the load cells' amplifier would delay it, for the force projections
        y_q = signals.zero_phase(
            sos, signals.through_amplifier(y_raw, c.amplifier_cutoff_hz, c.amplifier_order, fs)
        )
        yd_f, ydd_f = signals.first_derivative(y_q, dt), signals.second_derivative(y_q, dt)
    else:
        yd_f, ydd_f = yd, ydd
    if channel == "f_ext":
        assert r.f_ext is not None, "force_channel_for refuses f_ext where there is none"
        force = signals.zero_phase(sos, r.f_ext)
    else:
        force = signals.zero_phase(sos, r.lift) + c.mass_outside * ydd_f
    ends = None
    if r.lift_a is not None and r.lift_b is not None:
        fa = signals.zero_phase(sos, r.lift_a) + o.end_mass_fraction * c.mass_outside * ydd_f
        fb = signals.zero_phase(sos, r.lift_b) + (1 - o.end_mass_fraction) * c.mass_outside * ydd_f
        ends = (fa, fb)

    tc = upward_crossings(r.t, y)
    if len(tc) < o.min_cycles + 3:
        raise DataError(
            f"{r.source}: record does not oscillate enough: {max(len(tc) - 1, 0)} cycles found, "
            f"at least {o.min_cycles + 2} are needed ({o.min_cycles} steady plus two edge cycles)"
        )
    a, b = tc[:-1], tc[1:]
    T = b - a
    ci = CycleIntegrator(r.t)

    def integ(p: np.ndarray) -> np.ndarray:
        return ci.integrate(p, a, b)

    # the zero-phase filter's gain at each cycle's frequency is known exactly; undo it so the
    # fundamental amplitudes are unbiased (ratios such as ζ and C_m are unaffected either way)
    gain = 1.0 - signals.amplitude_distortion(1.0 / T, cutoff)
    yy = integ(y * y)
    amp = np.sqrt(2.0 * yy / T) / gain
    keep = _steady_mask(amp, a, b, r) & (a >= r.t[0] + o.skip_s)
    n_keep = int(keep.sum())
    if n_keep < o.min_cycles:
        raise DataError(
            f"{r.source}: only {n_keep} steady cycles of {len(T)} found, at least {o.min_cycles} "
            "are needed (lower --min-cycles, or record longer)"
        )
    a, b, T, amp, gain = a[keep], b[keep], T[keep], amp[keep], gain[keep]

    def integ_k(p: np.ndarray) -> np.ndarray:
        return ci.integrate(p, a, b)

    omega = 2 * math.pi / T
    F_v = np.sqrt(2.0 / T) * integ_k(force * yd_f) / np.sqrt(integ_k(yd_f * yd_f)) / gain
    F_a = np.sqrt(2.0 / T) * integ_k(force * ydd_f) / np.sqrt(integ_k(ydd_f * ydd_f)) / gain
    m_disp = displaced_mass(c.rho, c.D, c.L)
    zeta = eq7_zeta(F_v / amp, omega, c.omega_n, m_disp * c.m_star)
    C_m = -F_a / (omega**2 * amp * m_disp)
    phi = np.degrees(np.arctan2(F_v, -F_a))
    with np.errstate(invalid="ignore", divide="ignore"):  # m* + C_m ≤ 0: no ω_a (Eq. 33)
        omega_a = c.omega_n * np.sqrt(c.m_star / (c.m_star + C_m))
    if np.any(~np.isfinite(omega_a)):
        notes.append("ω_a undefined where m* + C_m <= 0 (Eq. 33); those cycles give NaN")
    pd = c.dynamic_pressure_area
    nan = np.full_like(T, np.nan)
    if pd > 0:
        C_lv, C_la = F_v / pd, F_a / pd
        V_rm = 2 * math.pi * c.U / (omega * c.D)
    else:
        C_lv = C_la = V_rm = nan
        notes.append("U = 0: force coefficients and reduced velocities need a towing speed")
    C_l = np.hypot(C_lv, C_la)
    C_d = integ_k(signals.zero_phase(sos, r.drag)) / T / pd if r.drag is not None and pd > 0 else nan
    if ends is not None:
        fa, fb = ends
        ma, mb = integ_k(fa) / T, integ_k(fb) / T
        cov = integ_k(fa * fb) / T - ma * mb
        va = integ_k(fa * fa) / T - ma**2
        vb = integ_k(fb * fb) / T - mb**2
        F_c = cov / np.sqrt(np.maximum(va * vb, 1e-300))
        sel = (r.t >= a[0]) & (r.t <= b[-1])
        F_c_run = float(np.corrcoef(fa[sel], fb[sel])[0, 1])
    else:
        F_c, F_c_run = nan, float("nan")

    # the linear structure each cycle's force sustains, M ÿ + c ẏ + k y = F: along ÿ,
    # (M − k/ω²) ω² y0 = −F_a; along ẏ, c ω y0 = F_v. For a nonlinear structure these are its
    # equivalent stiffness and damping at that cycle's amplitude (docs/structures.md)
    k_eff = m_disp * c.m_star * omega**2 - F_a / amp
    c_eff = F_v / (omega * amp)
    p_harvest = integ_k(r.p_harvest) / T if r.p_harvest is not None else nan
    cycles = {
        "t_start": a, "t_end": b, "omega": omega, "A_D": amp / c.D, "y0": amp, "k_eff": k_eff, "c_eff": c_eff,
        "P_harvest": p_harvest,
        "F_v": F_v, "F_a": F_a, "C_lv": C_lv, "C_la": C_la, "C_l": C_l, "phi_deg": phi,
        "C_m": C_m, "zeta": zeta, "C_d": C_d, "F_c": F_c, "V_rm": V_rm, "omega_a": omega_a,
    }  # fmt: skip
    for name, col in r.carried.items():  # a lab's own columns, averaged over each cycle
        cycles[f"mean_{name}"] = np.array(
            [np.mean(col[(r.t >= t0) & (r.t < t1)]) for t0, t1 in zip(a, b, strict=True)]
        )

    def ms(x: np.ndarray) -> tuple[float, float]:
        if np.all(np.isnan(x)):
            return float("nan"), float("nan")
        return float(np.mean(x)), float(np.std(x, ddof=1)) if len(x) > 1 else 0.0

    w_f, w_f_std = _omega_f(force, r.t, dt, float(a[0]), float(b[-1]), float(np.mean(omega)))
    re = c.U * c.D / c.nu
    per_cycle = ("A_D", "omega", "C_lv", "C_la", "C_l", "C_m", "zeta", "C_d", "V_rm", "omega_a",
                 "k_eff", "c_eff", "P_harvest")  # fmt: skip
    summary = {k: ms(cycles[k]) for k in per_cycle}
    summary["phi_deg"] = _circular_deg(phi)
    summary["F_c"] = (F_c_run, ms(F_c)[1])
    summary["omega_f"] = (w_f, w_f_std)
    summary["Re"] = (re, 0.0)
    summary["V_rn"] = (
        (2 * math.pi * c.U / (c.omega_n * c.D), 0.0) if c.U > 0 else (float("nan"), float("nan"))
    )
    vf = 2 * math.pi * c.U / (w_f * c.D) if c.U > 0 else float("nan")
    summary["V_f"] = (
        vf,
        vf * w_f_std / w_f if c.U > 0 and math.isfinite(w_f_std) else float("nan"),
    )
    summary = {k: summary[k] for k in SUMMARY_KEYS}
    return Analysis(
        cycles=cycles,
        summary=summary,
        n_cycles=n_keep,
        n_cycles_total=len(keep),
        cutoff_hz=float(cutoff),
        amplitude_distortion=float(distortion),
        steady_window_s=(float(a[0]), float(b[-1])),
        notes=notes,
        warnings=fidelity_warnings(str(r.extra.get("water_fidelity", ""))),
    )
