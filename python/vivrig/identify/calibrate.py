"""Identify what the controller depends on, from a forced-motion sweep in air.

The sweep commands y = A sin(ωt) at log-spaced frequencies through the motion board (the
controller bypassed), with A = min(A_max, a_max/ω²) so that low frequencies move far and high
ones stay within the acceleration budget. From each run's steady part:

- y/y_cmd: the command reaches the bracket after the loop delay and the ZOH, so its phase is
  −ω(τ + T/2) (the servo is flat here): τ by least squares on the phase through the origin.
- lift/y: in air the load cells see only the inertial force, filtered by the amplifiers:
  lift/y = Q_N(jω; ω_c) · (F_i/y)(jω), with F_i/y of Eq. 19 for the configured structure with
  M_c free, every structural frequency scaled by κ and every damper by d. M_c, ω_c, κ, d are
  fitted by nonlinear least squares on the relative complex error, from 27 starting points,
  for each Butterworth order N = 1…5; the order with the smallest residual wins. (A single
  free-standing mode was tried first: it trades against the filter's phase and picks the wrong
  order.)

Confidence intervals are 95 % (±1.96 σ) from the Jacobian at the solution, σ² from the residual.
Backlash would bias the fit (the slide moves less than the encoder by half the gap per reversal,
and the high frequencies move less than the gap): those runs add a steady drift so that the
velocity never reverses (docs/identification.md).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import optimize, signal

from vivrig.config import Rig, read_toml
from vivrig.errors import DataError
from vivrig.runtime.experiment import RunRequest, apply_sets
from vivrig.runtime.recorder import keep_record
from vivrig.runtime.run import execute
from vivrig.runtime.sinks import ArraySink


@dataclass(frozen=True)
class Estimate:
    """An identified value with the half-width of its 95 % interval."""

    value: float
    ci95: float  # half-width

    def __str__(self) -> str:
        return f"{self.value:.6g} ± {self.ci95:.2g}"


@dataclass(frozen=True)
class Identification:
    """What `vivrig calibrate` identified from an in-air sweep: delay, mass outside the load
    cells, amplifier cut-off and order, the first held structural mode, and the fit's residual."""

    delay_s: Estimate
    inertia_mass_kg: Estimate
    filter_cutoff_hz: Estimate
    filter_order: int
    mode_rad_s: Estimate  # first held mode of the scaled structure
    mode_zeta: Estimate  # scale on every structural damper
    mode_gain: Estimate  # scale on every structural frequency
    residual_rms: float
    order_residuals: dict[int, float]

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class SweepPoint:
    """One sweep frequency's phasors: motion, command and lift."""

    omega: float
    y: complex
    y_cmd: complex
    lift: complex


def _amplitude(x: np.ndarray, t: np.ndarray, w: float) -> complex:
    """The phasor R e^{jφ} of x ≈ c₀ + c₁ t + R cos(ωt + φ), by least squares: the offset and a
    drift are fitted with the harmonic, not projected onto it."""
    A = np.column_stack([np.ones_like(t), t - t.mean(), np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(A, x, rcond=None)
    return complex(c[2], -c[3])


def run_sweep(
    base: RunRequest,
    omegas: np.ndarray,
    *,
    a_max: float = 8.0,
    amp_max: float = 0.05,
    backlash: float = 0.0,
    travel: float = 0.2,
    progress: Callable[[int], None] | None = None,
    records: Path,
    failed_records: Path | None = None,
) -> list[SweepPoint]:
    """Forced-motion runs through the loop on the twin, one per frequency, each run's record
    written into `records`. A run the supervisor stops has its record moved to
    `failed_records` (where given) and named in the error.

    Where the motion would be small against the backlash (below 20 gaps), a steady drift under
    the sine keeps the velocity of one sign: the play operator then stays closed on one side
    and the slide follows the encoder exactly, offset by half the gap. The drift is sized to
    stay within `travel` over the run, trading amplitude for it. Successive drifting runs
    alternate its sign: on a rig (or over the bus) a run starts where the last one left the
    slide, so each one brings it back."""
    out = []
    drift_sign = 1.0
    for i, w in enumerate(omegas):
        amp = min(amp_max, a_max / w**2)
        period = 2 * math.pi / w
        dur = max(24 * period, 6.0)
        drift = 0.0
        if backlash > 0 and amp < 20 * backlash:
            dur = max(24 * period, 1.5)
            margin = 0.002  # m/s of drift beyond the sine's peak velocity
            amp = min(amp, (travel - margin * dur) / (1.5 * w * dur + 1.0))
            drift = drift_sign * (1.5 * amp * w + margin)
            drift_sign = -drift_sign
        L = base.with_updates({
            "mode": "forced", "forcing.omega_rad_s": float(w), "forcing.amplitude": float(amp),
            "duration_s": float(dur), "forcing.drift_m_s": float(drift), "forcing.ramp_cycles": 2.0,
            # room for the drift's and the ramps' share, within what the rig itself allows
            "supervisor.max_accel_m_s2": min(5.0 * a_max, base.rig.limits.accel_m_s2),
        })  # fmt: skip
        samples = ArraySink()
        record = records / f"sweep_{i:02d}_{w:.4g}.h5"
        res = execute(L, record, sinks=[samples])
        trip = res.timing["trip"]
        if trip is not None:
            kept = keep_record(record, failed_records)
            why = f"{trip}: {res.timing['fault']}" if res.timing.get("fault") else trip
            remedy = {
                "missed deadlines": "the loop missed its deadlines: run it on a quieter machine, or allow "
                "more with supervisor.max_missed_deadlines and supervisor.deadline_tolerance_periods",
                "stale input": "the inputs stopped arriving: check the A/D link, or "
                "supervisor.max_stale_ticks",
                "backend fault": "the backend reported a fault of its own: see the reason above",
            }.get(trip, "lower a_max or amp_max")
            raise DataError(
                f"calibration run at {w:.4g} rad/s tripped the supervisor ({why}); {remedy}; "
                f"its record is {kept}"
            )
        peak = float(np.max(np.abs(np.r_[samples["channels/lift_a"], samples["channels/lift_b"]])))
        if not L.exp.twin.ideal and peak >= 0.98 * L.exp.twin.adc_range_N:
            raise DataError(
                f"calibration run at {w:.4g} rad/s drives the load cells to {peak:.4g} N, the A/D range "
                f"is ±{L.exp.twin.adc_range_N:g} N: the fit would see clipping; lower a_max"
            )
        t = samples["channels/t"]
        sel = (t > 4 * period) & (t < dur - 4 * period)
        ts = t[sel]
        out.append(
            SweepPoint(
                omega=float(w),
                y=_amplitude(samples["channels/y"][sel], ts, w),
                y_cmd=_amplitude(samples["channels/y_cmd"][sel], ts, w),
                lift=_amplitude(samples["channels/lift"][sel], ts, w),
            )
        )
        if progress:
            progress(i + 1)
    return out


def _butter_freq(w: np.ndarray, wc: float, order: int) -> np.ndarray:
    z, p, k = signal.butter(order, wc, analog=True, output="zpk")
    return signal.freqs_zpk(z, p, k, w)[1]


def _held_pickup(rig: Rig, mc: float, kappa: float, damp: float, w: np.ndarray) -> np.ndarray:
    """F_i/y of Eq. 19 for the rig's structure with M_c = mc, every structural frequency
    scaled by kappa (stiffnesses by kappa²) and every damper by damp."""
    s_ = rig.structure
    s = 1j * w
    kb, kc = 2 * s_.Kb1 * kappa**2, s_.Kc1 * kappa**2
    bb, bc = 2 * s_.Bb1 * damp, s_.Bc1 * damp
    a2 = 2 * s_.Mb1 * s**2 + (bb + bc) * s + (kb + kc)
    a3 = s_.Mc1 * s**2 + bc * s + kc
    b1, b2 = kb + bb * s, kc + bc * s
    mcp = s_.Mc1_prime * mc / rig.cylinder.M_c
    return -(s**2) * ((mc - mcp) * b1 * a3 + mcp * b1 * b2) / (a2 * a3 - b2**2)


def _model(params: np.ndarray, w: np.ndarray, order: int, rig: Rig) -> np.ndarray:
    mc, wc, kappa, damp = params
    return _butter_freq(w, wc, order) * _held_pickup(rig, mc, kappa, damp, w)


def _ci(res: optimize.OptimizeResult, n_obs: int) -> np.ndarray:
    J = res.jac
    dof = max(n_obs - J.shape[1], 1)
    s2 = float(np.sum(res.fun**2)) / dof
    try:
        cov = np.linalg.inv(J.T @ J) * s2
    except np.linalg.LinAlgError:
        return np.full(J.shape[1], np.inf)
    return 1.96 * np.sqrt(np.maximum(np.diag(cov), 0.0))


def fit_sweep(points: list[SweepPoint], period: float, guess: Rig) -> Identification:
    """Fit the rig's delay, filter and inertia to a sweep (at least 8 frequencies); `guess`
    is the rig file the sweep ran on, `period` the control period [s]."""
    if len(points) < 8:
        raise DataError(f"a calibration needs at least 8 sweep frequencies, got {len(points)}")
    w = np.array([p.omega for p in points])
    # delay: phase of y/y_cmd = −ω (τ + T/2)
    ph = np.unwrap(np.angle(np.array([p.y / p.y_cmd for p in points])))
    slope = -float(np.sum(ph * w) / np.sum(w * w))
    r = ph + slope * w
    se = math.sqrt(float(np.sum(r**2)) / max(len(w) - 1, 1) / float(np.sum(w * w)))
    delay = Estimate(slope - 0.5 * period, 1.96 * se)

    G = np.array([p.lift / p.y for p in points])
    p0 = np.array([guess.cylinder.M_c, 2 * math.pi * guess.load_cells.filter_cutoff_hz, 1.0, 1.0])
    lo = np.array([0.0, 2 * math.pi * 1.0, 0.3, 0.05])
    hi = np.array([np.inf, 2 * math.pi * 500.0, 3.0, 20.0])
    fits = {}
    for order in range(1, 6):

        def resid(pp: np.ndarray, order: int = order) -> np.ndarray:
            e = (_model(pp, w, order, guess) - G) / np.abs(G)
            return np.concatenate([e.real, e.imag])

        # the filter's phase and the structure's trade against each other: start from several
        # structural scalings and keep the best
        starts = [
            p0 * np.array([1.0, fc, k, d])
            for fc in (0.8, 1.0, 1.25)
            for k in (0.9, 1.0, 1.1)
            for d in (0.5, 1.0, 2.0)
        ]
        cands = [
            optimize.least_squares(
                resid, np.clip(x0, lo * 1.001, hi * 0.999), bounds=(lo, hi), x_scale=np.abs(p0)
            )
            for x0 in starts
        ]
        fits[order] = min(cands, key=lambda r: float(np.sum(r.fun**2)))
    best = min(fits, key=lambda k: float(np.sum(fits[k].fun ** 2)))
    res = fits[best]
    ci = _ci(res, 2 * len(w))
    x = res.x
    from vivrig.model.blocks import undamped_modes

    held = undamped_modes(guess)["held"]
    return Identification(
        delay_s=delay,
        inertia_mass_kg=Estimate(float(x[0]), float(ci[0])),
        filter_cutoff_hz=Estimate(float(x[1] / (2 * math.pi)), float(ci[1] / (2 * math.pi))),
        filter_order=best,
        mode_rad_s=Estimate(float(x[2] * held[0]), float(ci[2] * held[0])),
        mode_zeta=Estimate(float(x[3]), float(ci[3])),  # damper scale on the rig's structure
        mode_gain=Estimate(float(x[2]), float(ci[2])),  # frequency scale
        residual_rms=float(np.sqrt(np.mean(res.fun**2))),
        order_residuals={k: float(np.sqrt(np.mean(v.fun**2))) for k, v in fits.items()},
    )


def identified_rig_toml(rig_path: str | Path, ident: Identification) -> str:
    """The rig file with the identified values substituted, the estimates as a comment."""
    data = read_toml(rig_path)
    data["loop"]["delay_s"] = round(ident.delay_s.value, 7)
    data["cylinder"]["M_c"] = round(ident.inertia_mass_kg.value, 5)
    data.setdefault("controller", {})["inertia_mass"] = round(ident.inertia_mass_kg.value, 5)
    data["load_cells"]["filter_cutoff_hz"] = round(ident.filter_cutoff_hz.value, 4)
    data["load_cells"]["filter_order"] = ident.filter_order
    data["structure"]["Mc1"] = min(data["structure"]["Mc1"], data["cylinder"]["M_c"])
    k2, dscale = ident.mode_gain.value**2, ident.mode_zeta.value
    for key in ("Kb1", "Kc1"):
        data["structure"][key] = round(data["structure"][key] * k2, 3)
    for key in ("Bb1", "Bc1"):
        data["structure"][key] = round(data["structure"][key] * dscale, 4)
    head = [
        "# Identified by `vivrig calibrate` from an in-air forced-motion sweep (95 % intervals):",
        f"#   loop.delay_s            {ident.delay_s}",
        f"#   cylinder.M_c            {ident.inertia_mass_kg}",
        f"#   filter cut-off [Hz]     {ident.filter_cutoff_hz}, order {ident.filter_order}",
        f"#   first held mode         {ident.mode_rad_s} rad/s (frequency scale {ident.mode_gain}, "
        f"damping scale {ident.mode_zeta})",
        f"#   relative residual rms   {ident.residual_rms:.3g}",
        "",
    ]
    return "\n".join(head) + _to_toml(data)


def _to_toml(d: dict, prefix: str = "") -> str:
    scalars = {k: v for k, v in d.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in d.items() if isinstance(v, dict)}
    lines = [
        f"{k} = {json.dumps(v)}" if not isinstance(v, list) else f"{k} = {_list(v)}"
        for k, v in scalars.items()
    ]
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in tables.items():
        name = f"{prefix}{k}"
        out += f"\n[{name}]\n" + _to_toml(v, prefix=f"{name}.")
    return out


def _list(v: list) -> str:
    items = []
    for x in v:
        if isinstance(x, dict):
            items.append("{ " + ", ".join(f"{k} = {json.dumps(val)}" for k, val in x.items()) + " }")
        else:
            items.append(json.dumps(x))
    return "[" + ", ".join(items) + "]"


def calibrate(
    rig_path: str | Path,
    sets: list[str] | None = None,
    omegas: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
    keep_records: Path | None = None,
    failed_records: Path | None = None,
) -> tuple[Identification, str]:
    """Sweep the rig (its twin, with `sets` applied to the sweep experiment) and identify it.
    Every sweep run's record goes to `keep_records` where given (else a temporary folder); a
    run the supervisor stopped keeps its record in `failed_records` (or `keep_records`)."""
    import tempfile

    from vivrig.config import load_rig

    rig = load_rig(rig_path)
    w = np.geomspace(5.0, 400.0, 16) if omegas is None else np.asarray(omegas, dtype=float)
    src = str(Path(rig_path).resolve())
    data = apply_sets({"rig": src, "mode": "free"}, sets or [])
    base = RunRequest(data, f"calibration sweep of {src}", read_toml(src), src)
    with tempfile.TemporaryDirectory() as scratch:
        records = keep_records or Path(scratch)
        records.mkdir(parents=True, exist_ok=True)
        failed = failed_records if keep_records is None else None
        pts = run_sweep(base, w, backlash=rig.drive.backlash, progress=progress,
                        records=records, failed_records=failed)  # fmt: skip
    ident = fit_sweep(pts, rig.loop.period, rig)
    return ident, identified_rig_toml(rig_path, ident)
