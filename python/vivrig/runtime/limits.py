"""What is refused before a run starts, because the stop could not be made safe.

- The supervisor's limits as a set: a stop from the velocity limit, tripped at the soft travel,
  must come to rest inside the hard travel at the drive's acceleration limit, and the stated
  stop time must be reachable within that limit.
- Forced motion must stay inside the soft travel and the velocity and acceleration limits, and
  a pluck must start inside the soft travel.
- Every fault must fall inside the run and act on a channel where it has an effect.
- On a bus, a MainDevice that dies leaves the stop to the drive: it holds its last velocity
  command until its sync-manager watchdog expires, then ramps down at its quick-stop
  deceleration. From anywhere the supervisor lets the slide be, that must rest inside the hard
  travel too (`watchdog_coast`).

The stop rule is the supervisor's own (`vivrig._core.stop_distance`), so the check and the
loop cannot disagree. docs/runtime.md states the rules with the reference rig's numbers.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from vivrig import _core
from vivrig.config import Rig
from vivrig.errors import ConfigError

if TYPE_CHECKING:
    from vivrig.bus.config import EthercatBackend
    from vivrig.runtime.experiment import Experiment


# The experiment's keys that default to the rig's limits, and may only tighten them: the
# supervisor's (or the tow's) key, the rig's `[limits]` key, and what the rig's value is.
RIG_OWNED: tuple[tuple[str, str, str, str], ...] = (
    ("supervisor", "soft_travel_m", "soft_travel_m", "the soft travel"),
    ("supervisor", "hard_travel_m", "hard_travel_m", "the slide's end stops"),
    ("supervisor", "max_velocity_m_s", "velocity_m_s", "the drive's velocity limit"),
    ("supervisor", "max_accel_m_s2", "accel_m_s2", "the drive's acceleration limit"),
    ("supervisor", "emergency_decel_m_s2", "emergency_decel_m_s2", "the hardest braking the rig stands"),
    ("supervisor", "max_following_error_m", "following_error_m", "the following-error limit"),
    ("supervisor", "inline_soft_travel_m", "inline_soft_travel_m", "the in-line soft travel"),
    ("supervisor", "inline_hard_travel_m", "inline_hard_travel_m", "the in-line end stops"),
    ("supervisor", "inline_max_velocity_m_s", "inline_velocity_m_s", "the in-line drive's velocity limit"),
    ("supervisor", "inline_max_accel_m_s2", "inline_accel_m_s2", "the in-line drive's acceleration limit"),
    ("supervisor", "inline_max_following_error_m", "inline_following_error_m", "the in-line following error"),
    ("tow", "tank_length_m", "tank_length_m", "the tank's length"),
)


def rig_defaults(data: dict[str, Any], rig: Rig) -> dict[str, Any]:
    """The experiment's data with every rig-owned key it does not give taken from the rig."""
    out = dict(data)
    for table, key, rig_key, _ in RIG_OWNED:
        section = out.get(table, {})
        if isinstance(section, dict) and key not in section:  # anything else: validation names it
            out[table] = {**section, key: getattr(rig.limits, rig_key)}
    return out


def check_within_rig(exp: Experiment, rig: Rig, rig_source: str) -> None:
    """Every rig-owned limit of the experiment at or inside the rig's own, and the supervisor's
    velocity and braking within what a bus drive is written to do."""
    for table, key, rig_key, what in RIG_OWNED:
        if table == "tow" and exp.twin.rig_free:  # an ideal structure towed in a virtual tank
            continue
        got, own = getattr(getattr(exp, table), key), getattr(rig.limits, rig_key)
        if got > own:
            raise ConfigError(
                f"{table}.{key}: {got:g} is beyond the rig's limits.{rig_key} = {own:g} ({what}, "
                f"{rig_source}); an experiment may only tighten the rig's limits; allowed: <= {own:g}"
            )
    b = rig.backend
    if b.kind == "ethercat":
        sv = exp.supervisor
        if sv.max_velocity_m_s > b.max_velocity_m_s:
            raise ConfigError(
                f"supervisor.max_velocity_m_s: {sv.max_velocity_m_s:g} m/s is beyond the drive's written "
                f"limit backend.max_velocity_m_s = {b.max_velocity_m_s:g} m/s (0x607F, {rig_source}); "
                f"allowed: <= {b.max_velocity_m_s:g}"
            )
        _check_watchdog_stop(exp, rig, b, rig_source)


def watchdog_coast(v: float, watchdog: float, period: float, quick_stop: float, decel: float) -> float:
    """How far past the soft travel a drive left alone can end: the MainDevice dies at speed
    v_p, the drive holds that command for its watchdog time (counted from the last outputs it
    took, up to a cycle before) and then ramps down at `quick_stop`. The slide is either inside
    the soft travel at up to the velocity limit `v`, or already in the supervisor's stop past
    it, (v² − v_p²)/(2·decel) beyond it at v_p; the worst v_p in [0, v] is taken."""
    hold = watchdog + period

    def end(vp: float) -> float:
        return (v * v - vp * vp) / (2.0 * decel) + vp * hold + vp * vp / (2.0 * quick_stop)

    inv = 1.0 / decel - 1.0 / quick_stop
    interior = hold / inv if inv > 0 else math.inf  # where d end / d v_p = 0
    return max(end(v), end(min(interior, v)), end(0.0))


def _down(x: float) -> float:
    """x rounded down to three significant figures, so that a limit quoted in a message holds."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.floor(x / scale) * scale


def _check_watchdog_stop(exp: Experiment, rig: Rig, b: EthercatBackend, rig_source: str) -> None:
    sv, T = exp.supervisor, rig.loop.period
    margin = sv.hard_travel_m - sv.soft_travel_m
    v, a, qs, wd = b.max_velocity_m_s, sv.max_accel_m_s2, b.quick_stop_decel_m_s2, b.watchdog_s
    need = watchdog_coast(v, wd, T, qs, a)
    if need <= margin:
        return
    v_ok = v
    while v_ok > 1e-4 and watchdog_coast(v_ok, wd, T, qs, a) > margin:
        v_ok *= 0.99
    # the same stop at v with a shorter hold: solve v·hold + v²/(2 qs) <= margin at the edge
    wd_ok = (margin - v * v / (2.0 * qs)) / v - T
    remedy = f"backend.max_velocity_m_s <= {_down(v_ok):g} m/s (0x607F)"
    if wd_ok > 0 and watchdog_coast(v, wd_ok, T, qs, a) <= margin:
        remedy += f", or backend.watchdog_s <= {_down(wd_ok):g} s"
    raise ConfigError(
        f"backend.watchdog_s: a MainDevice that stops leaves the drive at up to backend.max_velocity_m_s = "
        f"{v:g} m/s for the watchdog's {wd:g} s and a cycle, then its quick stop at {qs:g} m/s²: from the "
        f"soft travel that ends {need * 1e3:.1f} mm beyond it, but hard_travel_m − soft_travel_m is "
        f"{margin * 1e3:.1f} mm ({rig_source}); allowed: {remedy}, or a wider margin"
    )


def servo_lag_s(rig: Rig) -> float:
    """Low-frequency lag of the drive's position behind its integrated command, y/y_d [s]."""
    w = 1.0
    from vivrig.model.plant import rig_path_freq  # python-control: loaded when a limit needs the plant

    yv, _ = rig_path_freq(rig, "c", [w])
    return float(max(-np.angle(yv[0] * 1j * w) / w, 0.0))


def stop_lag_s(rig: Rig) -> float:
    """Time from a command to the motion it makes, as the supervisor plans with it: the loop
    delay τ and its uncertainty (the drive may be that much slower than its file), one period
    of measurement age, one period of command hold, the servo's lag."""
    T = rig.loop.period
    return rig.loop.delay_s + rig.loop.delay_uncertainty_s + 2.0 * T + servo_lag_s(rig)


def following_stop_distance(v: float, decel: float, following: float, period: float) -> float:
    """The travel a stop from `v` needs past the soft limit when the following error bounds
    the motion in flight (a drive of any delay that follows its command): a tick of motion
    before the trip is seen, the following error at the limit plus a tick, the braking ramp
    v²/(2a) + vT/2. Independent of the drive's true delay."""
    return following + 2.5 * v * period + v * v / (2.0 * decel)


def max_velocity_for(margin: float, decel: float, lag: float, period: float) -> float:
    """The largest velocity a stop at `decel` absorbs within `margin` (inverse of the rule)."""
    b = 1.5 * period + lag
    c = 0.5 * decel * lag * lag - margin
    if c >= 0:
        return 0.0
    return decel * (-b + math.sqrt(b * b - 2.0 * c / decel))


def required_margin(v: float, decel: float, lag: float, period: float, following: float) -> float:
    """The soft-to-hard margin a stop from `v` needs: the larger of the rig model's rule and
    the following-error bound (docs/runtime.md, "Limits refused at load time")."""
    return max(
        _core.stop_distance(v, decel, lag, period), following_stop_distance(v, decel, following, period)
    )


def check_supervisor(exp: Experiment, rig: Rig) -> None:
    sv = exp.supervisor
    T = rig.loop.period
    if sv.stop_time_s < T:
        raise ConfigError(
            f"supervisor.stop_time_s: {sv.stop_time_s} s is shorter than one loop period ({T} s); "
            f"allowed: stop_time_s >= {T}"
        )
    for prefix in ("", "inline_") if exp.structure.inline is not None else ("",):
        v, a = getattr(sv, f"{prefix}max_velocity_m_s"), getattr(sv, f"{prefix}max_accel_m_s2")
        t_min = v / a
        if sv.stop_time_s < t_min - 1e-12:
            raise ConfigError(
                f"supervisor.stop_time_s: {sv.stop_time_s} s cannot stop {v} m/s "
                f"(supervisor.{prefix}max_velocity_m_s) within the drive's limit "
                f"supervisor.{prefix}max_accel_m_s2 = {a} m/s²; allowed: stop_time_s >= {t_min:.4g} s"
            )
        if sv.emergency_decel_m_s2 < a:
            raise ConfigError(
                f"supervisor.emergency_decel_m_s2: {sv.emergency_decel_m_s2} m/s² is below the drive's "
                f"limit supervisor.{prefix}max_accel_m_s2 = {a} m/s²; allowed: >= {prefix}max_accel_m_s2"
            )
    _check_margin(exp, rig, "")
    if exp.structure.inline is not None:
        from vivrig.config import inline_rig

        _check_margin(exp, inline_rig(rig), "inline_")


def _check_margin(exp: Experiment, rig: Rig, prefix: str) -> None:
    """A stop from the velocity limit, tripped at the soft travel of the axis whose keys start
    with `prefix`, must rest inside its hard travel at the drive's limit."""
    sv, T = exp.supervisor, rig.loop.period
    soft, hard = getattr(sv, f"{prefix}soft_travel_m"), getattr(sv, f"{prefix}hard_travel_m")
    v, a, fe = (
        getattr(sv, f"{prefix}{k}") for k in ("max_velocity_m_s", "max_accel_m_s2", "max_following_error_m")
    )
    lag = stop_lag_s(rig)
    margin = hard - soft
    need = _core.stop_distance(v, a, lag, T)
    need_fe = following_stop_distance(v, a, fe, T)
    if need_fe > margin:
        fe_ok = margin - (need_fe - fe)
        remedy = (
            f"{prefix}max_following_error_m <= {fe_ok:.4g} m"
            if fe_ok > 0
            else f"a lower {prefix}max_velocity_m_s"
        )
        raise ConfigError(
            f"supervisor: a stop from {prefix}max_velocity_m_s = {v} m/s tripped at "
            f"{prefix}soft_travel_m = {soft} m with {prefix}max_following_error_m = {fe} m "
            f"of motion in flight needs {need_fe * 1e3:.1f} mm at {prefix}max_accel_m_s2 = {a} m/s², "
            f"but {prefix}hard_travel_m − {prefix}soft_travel_m is {margin * 1e3:.1f} mm; allowed: a margin "
            f"of at least {need_fe * 1e3:.1f} mm, or {remedy}"
        )
    if need > margin:
        v_ok = max_velocity_for(margin, a, lag, T)
        raise ConfigError(
            f"supervisor: a stop from {prefix}max_velocity_m_s = "
            f"{v} m/s tripped at {prefix}soft_travel_m = {soft} m needs "
            f"{need * 1e3:.1f} mm at {prefix}max_accel_m_s2 = {a} m/s² (with {lag * 1e3:.2f} ms of "
            f"motion in flight), but {prefix}hard_travel_m − {prefix}soft_travel_m is {margin * 1e3:.1f} mm; "
            f"allowed: a margin of at least {need * 1e3:.1f} mm, or {prefix}max_velocity_m_s <= "
            f"{v_ok:.4g} m/s, or a higher {prefix}max_accel_m_s2"
        )


def forced_peaks(exp: Experiment) -> tuple[float, float, float]:
    """Upper bounds of |y|, |ẏ|, |ÿ| for the forced trajectory A·e(t)·sin ωt + drift, with
    e the raised-cosine envelope over `ramp` seconds (|e'| ≤ π/2r, |e''| ≤ π²/2r²)."""
    f = exp.forcing
    A, w = f.amplitude, f.omega_rad_s
    r = f.ramp_cycles * 2 * math.pi / w
    e1, e2 = (math.pi / (2 * r), math.pi**2 / (2 * r * r)) if r > 0 else (0.0, 0.0)
    drift = abs(f.drift_m_s)
    y = A + drift * exp.duration_s
    v = A * (w + e1) + drift
    a = A * (w * w + 2 * w * e1 + e2) + drift * e1
    return y, v, a


def inline_forced_peaks(exp: Experiment) -> tuple[float, float, float]:
    """Upper bounds of |x|, |ẋ|, |ẍ| for the in-line trajectory A_x·e(t)·sin(rωt + θ)."""
    f = exp.forcing
    A, w = f.inline_amplitude_m, f.inline_frequency_ratio * f.omega_rad_s
    r = f.ramp_cycles * 2 * math.pi / f.omega_rad_s
    e1, e2 = (math.pi / (2 * r), math.pi**2 / (2 * r * r)) if r > 0 else (0.0, 0.0)
    return A, A * (w + e1), A * (w * w + 2 * w * e1 + e2)


def check_forced(exp: Experiment) -> None:
    if exp.mode != "forced":
        return
    sv = exp.supervisor
    axes = [("forcing.amplitude", exp.forcing.amplitude, 1.0, forced_peaks(exp), "")]
    if exp.forcing.inline_amplitude_m > 0:
        r = exp.forcing.inline_frequency_ratio
        peaks = inline_forced_peaks(exp)
        axes.append(("forcing.inline_amplitude_m", exp.forcing.inline_amplitude_m, r, peaks, "inline_"))
    for key0, amp, ratio, (y, v, a), prefix in axes:
        for what, got, key in (
            ("travel", y, f"{prefix}soft_travel_m"),
            ("velocity", v, f"{prefix}max_velocity_m_s"),
            ("acceleration", a, f"{prefix}max_accel_m_s2"),
        ):
            lim = getattr(sv, key)
            if got > lim:
                raise ConfigError(
                    f"{key0}: forced motion of {amp} m at {ratio * exp.forcing.omega_rad_s:g} rad/s "
                    f"reaches {'an' if what[0] in 'aeiou' else 'a'} {what} of {got:.4g}, beyond "
                    f"supervisor.{key} = {lim}; allowed: a trajectory "
                    f"inside the supervisor's limits (peak {what} <= {lim})"
                )


def check_pluck(exp: Experiment) -> None:
    if exp.mode != "pluck":
        return
    sv, p = exp.supervisor, exp.pluck
    for key, d, travel in (
        ("displacement_m", p.displacement_m, "soft_travel_m"),
        ("inline_displacement_m", p.inline_displacement_m, "inline_soft_travel_m"),
    ):
        lim = getattr(sv, travel)
        if abs(d) >= lim:
            raise ConfigError(
                f"pluck.{key}: {d} m is not inside the soft travel (supervisor.{travel} = {lim} m); "
                f"allowed: |{key}| < {lim}"
            )


def default_channel(kind: str, mode: str) -> str | None:
    if kind in ("nan", "spike"):
        return "lift_a"
    if kind == "travel":
        return "y" if mode == "forced" else "lift_a"
    return None


def check_faults(exp: Experiment) -> None:
    for i, f in enumerate(exp.faults):
        key = f"faults[{i}]"
        if f.at_s >= exp.duration_s:
            raise ConfigError(
                f"{key}.at_s: {f.at_s} s is not inside the run (duration_s = {exp.duration_s} s); "
                "allowed: 0 <= at_s < duration_s"
            )
        if f.kind in ("stale", "deadline", "velocity") and f.channel is not None:
            raise ConfigError(
                f"{key}.channel: a '{f.kind}' fault acts on the whole "
                f"{'A/D frame' if f.kind == 'stale' else 'loop'}, not on one channel; leave channel unset"
            )
        if f.channel == "x" and exp.structure.inline is None:
            raise ConfigError(
                f"{key}.channel: 'x' is the in-line encoder of a two-axis run; this one has no "
                "[structure.inline]"
            )
        if f.kind == "travel":
            ch = f.channel or default_channel("travel", exp.mode)
            allowed: tuple[str, ...] = ("y",) if exp.mode == "forced" else ("y", "lift_a", "lift_b")
            if exp.structure.inline is not None:
                allowed = (*allowed, "x")
            if ch not in allowed:
                why = (
                    "in forced mode the controller is bypassed, so a load-cell drift moves nothing"
                    if exp.mode == "forced" and ch in ("lift_a", "lift_b")
                    else f"a drift of '{ch}' does not move the cylinder"
                )
                raise ConfigError(
                    f"{key}.channel: a travel fault on '{ch}' has no effect in mode {exp.mode}: {why}; "
                    f"allowed: {', '.join(allowed)}"
                )


def check_experiment(exp: Experiment, rig: Rig) -> None:
    """Every load-time refusal that keeps a stop inside the hard limits."""
    check_axes(exp, rig)
    check_supervisor(exp, rig)
    check_forced(exp)
    check_pluck(exp)
    check_faults(exp)
    check_spring(exp)


def check_axes(exp: Experiment, rig: Rig) -> None:
    """A second axis needs a rig that has one, on a backend that drives it."""
    if exp.structure.inline is None:
        return
    if rig.backend.kind == "ethercat":
        raise ConfigError(
            "structure.inline: the EtherCAT backend drives one axis (docs/bus.md); allowed: a two-axis "
            "run on the twin, or no [structure.inline] on the bus"
        )
    from vivrig.config import inline_rig

    inline_rig(rig)


def check_spring(exp: Experiment) -> None:
    """A softening cubic loses its well at |y| = 1/√(3|k₃/k₁|): refused inside the hard travel,
    where the structure could be thrown out of it."""
    sp, hard = exp.structure.spring, exp.supervisor.hard_travel_m
    if sp.kind == "cubic" and sp.k3_over_k1_per_m2 < 0:
        edge = 1.0 / math.sqrt(-3.0 * sp.k3_over_k1_per_m2)
        if edge <= hard:
            raise ConfigError(
                f"structure.spring.k3_over_k1_per_m2: {sp.k3_over_k1_per_m2:g} 1/m² softens to no stiffness "
                f"at |y| = {edge:.4g} m, inside supervisor.hard_travel_m = {hard:g} m; allowed: "
                f"k3_over_k1_per_m2 > {-1.0 / (3.0 * hard * hard):.4g} 1/m²"
            )
