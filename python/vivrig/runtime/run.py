"""Run an experiment through the fixed-rate loop on the digital twin and record it."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vivrig import _core
from vivrig.design import design_controller, from_nondimensional
from vivrig.design.closed_loop import software_filter_sos
from vivrig.errors import ConfigError
from vivrig.provenance import provenance
from vivrig.runtime.experiment import Loaded
from vivrig.runtime.limits import default_channel, stop_lag_s
from vivrig.runtime.recorder import RunRecorder, guard_output
from vivrig.twin import build_twin_plant, static_state, with_added_mass

CHUNK = 4000  # log records per hand-over from the loop (10 s at 400 Hz)


@dataclass
class RunResult:
    path: Path
    verdict: str
    abort_reason: str
    timing: dict[str, Any]
    n_samples: int


def _sensor_spec(L: Loaded) -> dict[str, float]:
    tw, truth = L.exp.twin, L.truth
    if tw.ideal:
        return {
            "encoder_step": 0.0,
            "backlash": 0.0,
            "adc_range": 1e12,
            "adc_step": 0.0,
            "adc_noise": 0.0,
        }
    return {
        "encoder_step": tw.encoder_step_m if tw.encoder_step_m is not None else 1.0 / truth.drive.kenc,
        "backlash": tw.backlash_m if tw.backlash_m is not None else truth.drive.backlash,
        "adc_range": tw.adc_range_N,
        "adc_step": 2.0 * tw.adc_range_N / 2**tw.adc_bits,
        "adc_noise": tw.adc_noise_N,
    }


def _steps(L: Loaded) -> tuple[int, int]:
    """(internal steps per control period, delay in internal steps): the delay after the ZOH's
    half period must be a whole number of internal steps; with `twin.substeps` unset, the
    fewest steps that make it so."""
    T, tau = L.truth.loop.period, L.truth.loop.delay_s
    choices = [L.exp.twin.substeps] if L.exp.twin.substeps is not None else range(1, 65)
    for n in choices:
        q = (tau - 0.5 * T) * n / T
        if abs(q - round(q)) <= 1e-6 and round(q) >= 0:
            return n, round(q)
    h = T / choices[0] if L.exp.twin.substeps is not None else T / 64
    raise ConfigError(
        f"loop.delay_s = {tau} of the twin's truth is not a whole number of internal steps "
        f"({h:g} s) after the ZOH's half period; allowed: T/2 + k·T/n s with n = twin.substeps "
        "(1 … 64; leave it unset to choose the fewest that fit)"
    )


SPIKE_S = 0.01  # a spike holds its reading for ten ticks at 1 kHz


def _faults(L: Loaded, K: float) -> list[dict[str, Any]]:
    """The experiment's faults as the core's fault list: each the kind of failure one
    supervisor check exists for (docs/runtime.md has the table)."""
    exp, sv = L.exp, L.exp.supervisor
    out: list[dict[str, Any]] = []
    for flt in exp.faults:
        ch = flt.channel or default_channel(flt.kind, exp.mode)
        f: dict[str, Any] = {"at": flt.at_s, "channel": ch}
        if flt.kind == "nan":
            f["kind"] = "nan"
        elif flt.kind == "spike":  # the channel reads past its own limit
            value = {
                "position": 1.2 * sv.hard_travel_m,
                "speed": exp.tow.speed_m_s + 4.0 * sv.max_speed_error_m_s,
            }.get(ch, 2.0 * sv.max_force_N)
            f.update(kind="spike", value=value, until=flt.at_s + SPIKE_S)
        elif flt.kind == "stale":
            f["kind"] = "stale"
        elif flt.kind == "deadline":
            f.update(kind="late", lateness=2.0 * L.rig.loop.period)
        elif flt.kind == "travel":  # a drifting encoder, or a drifting load cell pulling the virtual spring
            rate = sv.hard_travel_m if ch == "position" else K * sv.hard_travel_m
            f.update(kind="drift", rate=rate)
        elif flt.kind == "velocity":  # a command drifting faster, slowly enough not to trip acceleration
            f.update(kind="command", rate=0.3 * sv.max_accel_m_s2)
        out.append(f)
    return out


def added_mass(L: Loaded) -> float:
    """Potential-flow added mass of the cylinder in the twin's fluid [kg]."""
    if L.exp.fluid != "water":
        return 0.0
    c = L.truth.cylinder
    return L.exp.water.added_mass_coefficient * c.rho * math.pi * c.D**2 / 4 * c.L


def _fluid(L: Loaded) -> dict[str, Any]:
    if L.exp.fluid == "air":
        return {"kind": "air"}
    w, c = L.exp.water, L.truth.cylinder
    params = w.model_dump(exclude={"added_mass_coefficient", "seed"})
    seed = w.seed if w.seed is not None else (L.exp.seed * 7919 + 17) % 2**63
    return {"kind": "water", "rho": c.rho, "d": c.D, "span": c.L, "nu": c.nu, "seed": seed, **params}


def build_run(L: Loaded) -> tuple[Any, dict[str, Any]]:
    """The `_core.TwinRun` for an experiment, and the metadata for its record."""
    exp, rig, truth = L.exp, L.rig, L.truth
    st = from_nondimensional(rig, exp.structure.m_star, exp.structure.zeta_c, exp.structure.omega_n)
    design = design_controller(
        rig,
        st,
        exp.design.compensation,
        allow_unstable_controller=exp.design.allow_unstable_controller,
    )
    T = rig.loop.period
    if abs(truth.loop.period - T) > 1e-15:
        raise ConfigError("twin.truth cannot change loop.control_rate_hz: the loop runs at the rig's rate")
    substeps, delay_steps = _steps(L)
    h = T / substeps
    plant = build_twin_plant(with_added_mass(truth, added_mass(L)))
    phi, gamma = plant.discretize(h)
    x0 = np.zeros(plant.n)
    y_cmd0, hold = 0.0, 0.0
    mode = exp.mode
    spec: dict[str, Any] = {"mode": mode, "duration": exp.duration_s,
                            "log_period": 1.0 / rig.loop.log_rate_hz,
                            "after_stop": 0.5, "time_every": 64}  # fmt: skip
    fr = exp.forcing
    if mode in ("freqresp", "forced"):
        ramp = fr.ramp_cycles * 2 * math.pi / fr.omega_rad_s
        spec.update(amplitude=fr.amplitude, omega=fr.omega_rad_s, ramp=ramp, t_end=exp.duration_s,
                    drift=fr.drift_m_s)  # fmt: skip
    if mode == "pluck":
        y0 = exp.pluck.displacement_m
        x0 = static_state(plant, y0)
        y_cmd0, hold = y0, st.K * y0
        spec.update(hold=hold, t_release=exp.pluck.hold_s, release=exp.pluck.release_s)
    if exp.tow.speed_m_s > 0:
        spec.update(speed=exp.tow.speed_m_s, accel=exp.tow.accel_m_s2, t_stop=exp.tow_stop_s)
    faults = _faults(L, st.K)
    sv = exp.supervisor
    limits = {
        "soft_travel": sv.soft_travel_m, "hard_travel": sv.hard_travel_m, "max_velocity": sv.max_velocity_m_s,
        "max_accel": sv.max_accel_m_s2, "emergency_decel": sv.emergency_decel_m_s2,
        "max_force": sv.max_force_N, "max_speed_error": sv.max_speed_error_m_s,
        "deadline_tolerance": sv.deadline_tolerance_periods * T, "max_missed": sv.max_missed_deadlines,
        "max_stale": sv.max_stale_ticks, "stop_time": sv.stop_time_s, "lag": stop_lag_s(rig),
    }  # fmt: skip
    run = _core.TwinRun(
        phi, gamma, plant.C, plant.D, x0, substeps, T, delay_steps, _sensor_spec(L),
        exp.seed, faults, design.controller.sos, software_filter_sos(rig), hold if mode == "pluck" else 0.0,
        spec, limits, y_cmd0, 4 * CHUNK, _fluid(L),
    )  # fmt: skip
    constants = {
        "U": exp.tow.speed_m_s, "D": rig.cylinder.D, "L": rig.cylinder.L, "rho": rig.cylinder.rho,
        "mass_outside": rig.cylinder.M_c, "m_star": exp.structure.m_star, "omega_n": exp.structure.omega_n,
        # the flow the twin ran: its truth's viscosity, which twin.truth may change
        "nu": truth.cylinder.nu, "Re": exp.tow.speed_m_s * rig.cylinder.D / truth.cylinder.nu,
        "amplifier_cutoff_hz": rig.load_cells.filter_cutoff_hz,
        "amplifier_order": rig.load_cells.filter_order,
    }  # fmt: skip
    attrs = {
        "config": json.dumps(L.resolved, default=str),
        "mode": mode,
        "carriage": json.dumps(exp.carriage_profile()),
        "sample_rate_hz": rig.loop.log_rate_hz,
        "control_rate_hz": rig.loop.control_rate_hz,
        "twin_internal_rate_hz": rig.loop.control_rate_hz * substeps,
        "seed": exp.seed,
        "constants": json.dumps(constants),
        "design": json.dumps(
            {"sos": design.controller.sos.tolist(), "prewarp_rad_s": design.controller.prewarp}
        ),
    }
    return run, attrs


def verdict_for(outcome: dict[str, Any], realtime: bool, L: Loaded) -> tuple[str, str]:
    if outcome["trip"] is not None:
        reason = f"{outcome['trip']} at t = {outcome['trip_time']:.4f} s (value {outcome['trip_value']:.6g})"
        events = outcome["supervisor_events"]
        then = "".join(f"; then {e['action']} ({e['cause']}) at t = {e['t']:.4f} s" for e in events[1:])
        return "aborted", f"{reason}; {events[0]['action']}{then}"
    problems = []
    if outcome["dropped_records"]:
        problems.append(f"{outcome['dropped_records']} log records dropped")
    if realtime:
        tm = L.exp.timing
        if outcome["period_jitter_s"]["p99"] > tm.max_period_jitter_p99_s:
            problems.append(
                f"period jitter p99 {outcome['period_jitter_s']['p99']:.3g} s "
                f"> {tm.max_period_jitter_p99_s:g} s"
            )
        if outcome["overruns"] > tm.max_overruns:
            problems.append(f"{outcome['overruns']} overruns > {tm.max_overruns}")
        if outcome["missed_deadlines"] > tm.max_missed_deadlines:
            problems.append(f"{outcome['missed_deadlines']} missed deadlines > {tm.max_missed_deadlines}")
    return ("invalid", "; ".join(problems)) if problems else ("valid", "")


def execute(
    L: Loaded,
    out: str | Path,
    *,
    realtime: bool = False,
    progress: Callable[[float], None] | None = None,
    force: bool = False,
) -> RunResult:
    """Run the experiment and write its record; data are flushed as they arrive.

    `out` may replace an earlier vivrig record; any other file only with `force`, and never
    the experiment's own inputs."""
    guard_output(out, list(L.inputs.values()), force=force)
    run, attrs = build_run(L)
    attrs["clock"] = "realtime" if realtime else "simulated"
    rec = RunRecorder(out, attrs, list(_core.LOG_FIELDS), provenance=provenance(L.inputs))
    try:
        if realtime:
            run.start_realtime(80)
            while not run.is_done():
                time.sleep(0.05)
                _drain(run, rec, progress)
        else:
            more = True
            while more:
                more = run.run_chunk(CHUNK)
                _drain(run, rec, progress)
        _drain(run, rec, progress)
        outcome = dict(run.outcome())
        verdict, reason = verdict_for(outcome, realtime, L)
        outcome["clock"] = attrs["clock"]
        rec.finish(verdict, reason, outcome)
    finally:
        rec.close()
    return RunResult(Path(out), verdict, reason, outcome, rec.n)


def _drain(run, rec: RunRecorder, progress) -> None:
    while True:
        block = run.drain(CHUNK)
        if block.shape[0] == 0:
            return
        rec.append(block)
        if progress is not None:
            progress(float(block[-1, 0]))
