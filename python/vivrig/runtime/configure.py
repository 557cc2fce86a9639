"""A request's run configuration for the core (`core_config.RunConfig`) and its record's
attributes: the design (once), the law the loop runs, the supervisor's limits, the faults, and
the backend section the rig file's `[backend]` (or `twin.rig_free`) names. This is the one place
that maps an experiment onto the core's terms; `run.execute` hands the result to the core."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vivrig.config import Rig, inline_rig
from vivrig.design import Controller, checked_controller, from_nondimensional
from vivrig.design.closed_loop import software_filter_sos
from vivrig.design.nonlinear import NonlinearStructure, nonlinear_structure
from vivrig.errors import ConfigError, VivrigError
from vivrig.physics import potential_added_mass
from vivrig.runtime import core_config as cc
from vivrig.runtime.experiment import FLUIDS, RunRequest
from vivrig.runtime.limits import default_channel, stop_lag_s
from vivrig.twin import backlash_rest_state, build_twin_plant, static_state, with_added_mass, with_backlash

CHUNK = 16384  # log records per hand-over from the loop at most (41 s at 400 Hz; a record chunk)
SPIKE_S = 0.01  # a spike holds its reading for ten ticks at 1 kHz


def _fluid_spec(L: RunRequest) -> Any:
    """The experiment's table of its fluid model's parameters, or None for a fluid with none."""
    return getattr(L.exp, L.exp.fluid) if FLUIDS[L.exp.fluid] is not None else None


def added_mass(L: RunRequest) -> float:
    """Potential-flow added mass of the cylinder in the twin's fluid [kg] (none in air)."""
    coefficient = getattr(_fluid_spec(L), "added_mass_coefficient", 0.0)
    c = L.truth.cylinder
    return potential_added_mass(coefficient, c.rho, c.D, c.L)


def _sensor_spec(L: RunRequest) -> cc.Sensors:
    tw, truth = L.exp.twin, L.truth
    if tw.ideal:
        return cc.Sensors(encoder_step=0.0, adc_range=1e12, adc_step=0.0, adc_noise=0.0)
    return cc.Sensors(
        encoder_step=tw.encoder_step_m if tw.encoder_step_m is not None else 1.0 / truth.drive.kenc,
        adc_range=tw.adc_range_N, adc_step=2.0 * tw.adc_range_N / 2**tw.adc_bits, adc_noise=tw.adc_noise_N,
    )  # fmt: skip


def _backlash(L: RunRequest, truth: Rig, inline: bool) -> float:
    """The twin's backlash on an axis [m]: none on the ideal twin; `twin.backlash_m` changes
    the cross-flow drive's only."""
    tw = L.exp.twin
    if tw.ideal:
        return 0.0
    return tw.backlash_m if tw.backlash_m is not None and not inline else truth.drive.backlash


@dataclass(frozen=True)
class _Axis:
    """An axis's plant as the core takes it: discretized, with its backlash's open mode."""

    phi: list[list[float]]
    gamma: list[list[float]]
    c: list[list[float]]
    d: list[list[float]]
    x0: list[float]
    gap: cc.Gap | None


def _axis_plant(L: RunRequest, truth: Rig, y_d: float, h: float, inline: bool = False) -> _Axis:
    """An axis of the twin: the truth's plant with the fluid's added mass, discretized exactly
    over the internal step h and at rest at the board's command y_d; with a backlash, the
    engaged and open modes over (x, δ) (vivrig.twin.backlash)."""
    plant = build_twin_plant(with_added_mass(truth, added_mass(L)))
    gap = _backlash(L, truth, inline)
    if gap == 0.0:
        phi, gamma = plant.discretize(h)
        x0 = static_state(plant, y_d) if y_d != 0.0 else np.zeros(plant.n)
        return _Axis(phi.tolist(), gamma.tolist(), plant.C.tolist(), plant.D.tolist(), x0.tolist(), None)
    bp = with_backlash(plant, gap, truth.drive.backlash_damping)
    (phi, gamma), (phi_o, gamma_o) = bp.discretize(h)
    # at rest mid-gap, or held against the flank the hold pushes toward
    x0 = backlash_rest_state(plant, bp, y_d) if y_d != 0.0 else np.zeros(bp.n)
    open_mode = cc.Gap(phi=phi_o.tolist(), gamma=gamma_o.tolist(), rate_x=bp.rate_x.tolist(),
                       rate_u=tuple(bp.rate_u.tolist()), half_gap=bp.half_gap)  # fmt: skip
    return _Axis(phi.tolist(), gamma.tolist(), bp.C.tolist(), bp.D.tolist(), x0.tolist(), open_mode)


def steps(L: RunRequest) -> tuple[int, int]:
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


def _faults(L: RunRequest, K: float) -> list[cc.Fault]:
    """The experiment's faults as the core's fault list: each the kind of failure one
    supervisor check exists for (docs/runtime.md has the table)."""
    exp, sv = L.exp, L.exp.supervisor
    out: list[cc.Fault] = []
    for flt in exp.faults:
        ch = flt.channel or default_channel(flt.kind, exp.mode) or ""  # "": a fault of no channel
        at = flt.at_s
        if flt.kind == "nan":
            out.append(cc.NanFault(at=at, channel=ch))
        elif flt.kind == "spike":  # the channel reads past its own limit
            value = {
                "y": 1.2 * sv.hard_travel_m,
                "x": 1.2 * sv.inline_hard_travel_m,
                "u": exp.tow.speed_m_s + 4.0 * sv.max_speed_error_m_s,
            }.get(ch, 2.0 * sv.max_force_N)
            out.append(cc.SpikeFault(at=at, channel=ch, value=value, until=at + SPIKE_S))
        elif flt.kind == "stale":
            out.append(cc.StaleFault(at=at))
        elif flt.kind == "deadline":
            out.append(cc.LateFault(at=at, lateness=2.0 * L.rig.loop.period))
        elif flt.kind == "travel":  # a drifting encoder, or a drifting load cell pulling the virtual spring
            rate = {"y": sv.hard_travel_m, "x": sv.inline_hard_travel_m}.get(ch, K * sv.hard_travel_m)
            out.append(cc.DriftFault(at=at, channel=ch, rate=rate))
        elif flt.kind == "velocity":  # a command drifting faster, slowly enough not to trip acceleration
            out.append(cc.CommandFault(at=at, rate=0.3 * sv.max_accel_m_s2))
    return out


def _fluid(L: RunRequest) -> Any:
    """The fluid as the core takes it: the experiment's table for its model, on the truth's
    cylinder and flow, with its own seed or one drawn from the run's."""
    model, spec = cc.FLUID_MODELS[L.exp.fluid], _fluid_spec(L)
    if spec is None:
        return model()
    c = L.truth.cylinder
    seed = spec.seed if getattr(spec, "seed", None) is not None else (L.exp.seed * 7919 + 17) % 2**63
    return model(rho=c.rho, d=c.D, span=c.L, nu=c.nu, seed=seed, **spec.model_dump(exclude={"seed"}))


def _mode(L: RunRequest, hold: float, hold_x: float) -> cc.Free | cc.Forced | cc.FreqResp | cc.Pluck:
    exp = L.exp
    fr = exp.forcing
    ramp = fr.ramp_cycles * 2 * math.pi / fr.omega_rad_s
    if exp.mode == "forced":
        return cc.Forced(amplitude=fr.amplitude, omega=fr.omega_rad_s, ramp=ramp, t_end=exp.duration_s,
                         drift=fr.drift_m_s, inline_amplitude=fr.inline_amplitude_m,
                         inline_ratio=fr.inline_frequency_ratio,
                         inline_phase=math.radians(fr.inline_phase_deg))  # fmt: skip
    if exp.mode == "freqresp":
        return cc.FreqResp(amplitude=fr.amplitude, omega=fr.omega_rad_s, ramp=ramp)
    if exp.mode == "pluck":
        return cc.Pluck(hold=hold, hold_x=hold_x, t_release=exp.pluck.hold_s, release=exp.pluck.release_s)
    return cc.Free()


def limits_for(L: RunRequest, inline: bool = False) -> cc.Limits:
    """The supervisor's limits for this request, in the core's terms (docs/runtime.md, Supervisor):
    the cross-flow axis's, or with `inline` the in-line axis's (its own travel and drive lag)."""
    sv, T = L.exp.supervisor, L.rig.loop.period
    prefix, rig = ("inline_", inline_rig(L.rig)) if inline else ("", L.rig)
    keys = ("soft_travel_m", "hard_travel_m", "max_velocity_m_s", "max_accel_m_s2", "max_following_error_m")
    soft, hard, v, a, fe = (getattr(sv, f"{prefix}{k}") for k in keys)
    return cc.Limits(
        soft_travel=soft, hard_travel=hard, max_velocity=v,
        max_accel=a, emergency_decel=sv.emergency_decel_m_s2, max_force=sv.max_force_N,
        max_speed_error=sv.max_speed_error_m_s, deadline_tolerance=sv.deadline_tolerance_periods * T,
        max_missed=sv.max_missed_deadlines, max_stale=sv.max_stale_ticks,
        max_following_error=fe, stop_time=sv.stop_time_s,
        lag=stop_lag_s(rig),
    )  # fmt: skip


def law_structure(L: RunRequest, ctrl: Controller) -> NonlinearStructure | None:
    """The request's structure as the loop runs it where it is not the linear one (the
    compensation around it stays the linear design's), else None."""
    if not L.exp.structure.nonlinear:
        return None
    return nonlinear_structure(L.exp, ctrl.structure, ctrl.loop_law.mass, L.tables)


def loop_law(L: RunRequest, ctrl: Controller) -> dict[str, Any]:
    """The law the loop runs, as the core takes it: the design's, with the request's
    structure where it is not the linear one."""
    law = ctrl.loop_law.config()
    if (structure := law_structure(L, ctrl)) is not None:
        law["structure"] = structure.config()
    return law


def controller_for(L: RunRequest) -> Controller:
    """The request's controller, checked (`vivrig.design.checked_controller`): what a run needs
    of the design, without its characterisation."""
    exp = L.exp
    st = from_nondimensional(L.rig, exp.structure.m_star, exp.structure.zeta_c, exp.structure.omega_n)
    comp, allow = exp.design.compensation, exp.design.allow_unstable_controller
    return checked_controller(L.rig, st, comp, allow_unstable_controller=allow)[0]


def inline_controller_for(L: RunRequest) -> Controller:
    """The in-line axis's controller: the same design method and compensation as the
    cross-flow axis's, for the in-line structure on the rig's in-line axis."""
    exp = L.exp
    m, z, w = exp.structure.inline_parameters()
    rig_x = inline_rig(L.rig)
    st = from_nondimensional(rig_x, m, z, w)
    comp, allow = exp.design.compensation, exp.design.allow_unstable_controller
    try:
        return checked_controller(rig_x, st, comp, allow_unstable_controller=allow)[0]
    except VivrigError as err:
        raise type(err)(f"structure.inline (m*_x = {m:g}, ζ_x = {z:g}, ω_nx = {w:g} rad/s): {err}") from None


@dataclass(frozen=True)
class _Inline:
    """What a two-axis run adds to the core's configuration."""

    law: cc.AxisLaw
    plant: cc.AxisTwin
    limits: cc.Limits
    x_cmd0: float
    hold: float


def _inline(L: RunRequest, ctrl_x: Controller, substeps: int) -> _Inline:
    """The in-line axis: its law, the twin's in-line plant (with the fluid's added mass, as the
    cross-flow plant has it), its limits and its pluck's hold."""
    exp, T = L.exp, L.rig.loop.period
    x_cmd0 = exp.pluck.inline_displacement_m if exp.mode == "pluck" else 0.0
    ax = _axis_plant(L, inline_rig(L.truth), x_cmd0, T / substeps, inline=True)
    return _Inline(
        law=cc.AxisLaw(prewarp=ctrl_x.prewarp, **ctrl_x.loop_law.config()),
        plant=cc.AxisTwin(phi=ax.phi, gamma=ax.gamma, c=ax.c, d=ax.d, x0=ax.x0,
                          encoder_step=_sensor_spec(L).encoder_step, gap=ax.gap),
        limits=limits_for(L, inline=True), x_cmd0=x_cmd0, hold=ctrl_x.structure.K * x_cmd0,
    )  # fmt: skip


@dataclass(frozen=True)
class _Start:
    """Where a run starts: the drive's integrated command, the twin's state, the pluck's hold."""

    y_cmd0: float
    hold: float


def _start(L: RunRequest, ctrl: Controller) -> _Start:
    if L.exp.mode != "pluck":
        return _Start(0.0, 0.0)
    y0 = L.exp.pluck.displacement_m
    structure = law_structure(L, ctrl)
    # the force that holds the structure there: its spring's, which need not be linear
    hold = structure.restoring(y0) if structure is not None else ctrl.structure.K * y0
    return _Start(y0, hold)


def twin_backend(
    L: RunRequest, start: _Start, x: _Inline | None, substeps: int, delay: int
) -> cc.TwinBackend:
    """The digital twin: the truth's plant with the fluid's added mass, discretized exactly."""
    ax = _axis_plant(L, L.truth, start.y_cmd0, L.rig.loop.period / substeps)
    return cc.TwinBackend(phi=ax.phi, gamma=ax.gamma, c=ax.c, d=ax.d, x0=ax.x0, substeps=substeps,
                          delay_substeps=delay, sensors=_sensor_spec(L), gap=ax.gap, seed=L.exp.seed,
                          fluid=_fluid(L), inline=x.plant if x else None)  # fmt: skip


def ethercat_backend(L: RunRequest) -> cc.EthercatBackend:
    """The rig file's `[backend]` as the core's MainDevice takes it. An e-stop goes through the
    drive's own quick stop, so that ramp must brake at least as hard as the supervisor's hardest
    planned braking, or a stop could end beyond the hard travel: refused."""
    from vivrig.bus.config import SubDevice
    from vivrig.bus.emulate import bus_of

    b, sv = bus_of(L), L.exp.supervisor
    if b.quick_stop_decel_m_s2 < sv.emergency_decel_m_s2:
        raise ConfigError(
            f"{L.rig_source}: backend.quick_stop_decel_m_s2 = {b.quick_stop_decel_m_s2:g} m/s² is below "
            f"supervisor.emergency_decel_m_s2 = {sv.emergency_decel_m_s2:g} m/s²: an e-stop through the "
            f"drive's quick stop would brake less hard than the supervisor plans; allowed: >= "
            f"{sv.emergency_decel_m_s2:g} m/s²"
        )

    def ident(s: SubDevice, role: str) -> cc.SubDevice:
        startup = tuple(cc.StartupSdo(**e.model_dump()) for e in s.startup)
        vendor, product = s.identity(Path(L.rig_source).parent, role)
        return cc.SubDevice(position=s.position, vendor=vendor, product=product, startup=startup)

    return cc.EthercatBackend(
        interface=b.interface, drive=ident(b.drive, "drive"), analog=ident(b.analog, "analog"),
        scaling=cc.Scaling(counts_per_metre=b.counts_per_m or 0.0,
                           velocity_counts_per_metre_per_second=b.velocity_scale or 0.0,
                           channels=b.channels, volts_per_unit=b.volts_per_unit),
        mode=b.mode, lead=b.lead_m_per_rev,
        homing=cc.Homing(method=b.homing.method, position=b.homing.position_m) if b.homing else None,
        max_velocity=b.max_velocity_m_s, quick_stop_decel=b.quick_stop_decel_m_s2, watchdog=b.watchdog_s,
        wkc_limit=b.wkc_limit, frame_timeout=b.frame_timeout_s, following_window=b.following_window_m,
        delay=L.rig.loop.delay_s, lockstep=b.exchange == "lockstep", distributed_clocks=b.distributed_clocks,
    )  # fmt: skip


@dataclass(frozen=True)
class Configured:
    """A request in the core's terms: the configuration, its record's attributes, and what the
    caller's sinks need to know of it."""

    config: cc.RunConfig
    attrs: dict[str, Any]
    axes: int


def _common(L: RunRequest, realtime: bool) -> dict[str, Any]:
    exp, rig = L.exp, L.rig
    u = exp.tow.speed_m_s
    tm = exp.timing
    return dict(
        period=rig.loop.period, duration=exp.duration_s, log_period=1.0 / rig.loop.log_rate_hz,
        after_stop=0.5, time_every=64, ring_capacity=4 * CHUNK,
        driver="realtime" if realtime else "thread", priority=rig.loop.priority,
        verdict=cc.Verdict(max_period_jitter_p99=tm.max_period_jitter_p99_s, max_overruns=tm.max_overruns,
                           max_missed_deadlines=tm.max_missed_deadlines),
        carriage=(cc.Carriage(speed=u, accel=exp.tow.accel_m_s2, t_stop=exp.tow_stop_s) if u > 0
                  else cc.Carriage()),
        limits=limits_for(L), soft_filter_sos=software_filter_sos(rig).tolist(),
    )  # fmt: skip


def configure(
    L: RunRequest, controller: Controller | None = None, *, realtime: bool = False, twin: bool = False
) -> Configured:
    """The core's configuration for `L` (its controller designed once, unless given), on the
    backend its rig names; `twin` puts the twin there whatever the rig file says (the bus
    emulator's load). A rig on a bus runs in real time whatever `realtime` says."""
    if L.exp.twin.rig_free:
        return _rig_free(L, realtime)
    ctrl = controller or controller_for(L)
    ctrl_x = inline_controller_for(L) if L.exp.structure.inline is not None else None
    backend_kind = "twin" if twin else L.rig.backend.kind
    if backend_kind == "ethercat":
        substeps, delay = 1, 0
    else:
        if abs(L.truth.loop.period - L.rig.loop.period) > 1e-15:
            raise ConfigError(
                "twin.truth cannot change loop.control_rate_hz: the loop runs at the rig's rate"
            )
        substeps, delay = steps(L)
    x = _inline(L, ctrl_x, substeps) if ctrl_x is not None else None
    start = _start(L, ctrl)
    backends: dict[str, Callable[[], cc.TwinBackend | cc.EthercatBackend]] = {
        "twin": lambda: twin_backend(L, start, x, substeps, delay),
        "ethercat": lambda: ethercat_backend(L),
    }
    config = cc.RunConfig(
        **_common(L, realtime), mode=_mode(L, start.hold, x.hold if x else 0.0),
        inline_limits=x.limits if x else None,
        law=cc.Law(prewarp=ctrl.prewarp, inline=x.law if x else None, **loop_law(L, ctrl)),
        y_cmd0=start.y_cmd0, x_cmd0=x.x_cmd0 if x else 0.0,
        faults=_faults(L, ctrl.structure.K), backend=backends[backend_kind](),
    )  # fmt: skip
    design: dict[str, Any] = {
        "sos": ctrl.sos.tolist(),
        "prewarp_rad_s": ctrl.prewarp,
        "law": loop_law(L, ctrl),
    }
    if ctrl_x is not None:
        design["inline"] = {"sos": ctrl_x.sos.tolist(), "prewarp_rad_s": ctrl_x.prewarp,
                            "law": ctrl_x.loop_law.config()}  # fmt: skip
    attrs = record_attrs(L, design, substeps, rig_mass_outside=L.rig.cylinder.M_c, amplifier=True)
    return Configured(config, attrs, L.exp.structure.axes)


def _rig_free(L: RunRequest, realtime: bool) -> Configured:
    """The fluid on an ideal structure (`twin.rig_free`): no design, no loop; the structure is
    the request's with its own mass, the potential added mass beside it."""
    exp = L.exp
    if L.rig.backend.kind == "ethercat":
        raise ConfigError(
            f"{L.source}: twin.rig_free = true has no rig to run on a bus; allowed: a rig whose [backend] "
            "is the twin"
        )
    sp = exp.structure
    st = from_nondimensional(L.truth, sp.m_star, sp.zeta_c, sp.omega_n)
    structure = nonlinear_structure(exp, st, st.M, L.tables).config()
    backend = cc.RigFreeBackend(step=exp.twin.rig_free_step_s, added_mass=added_mass(L),
                                y0=exp.twin.start_displacement_m, fluid=_fluid(L))  # fmt: skip
    config = cc.RunConfig(
        **_common(L, realtime), mode=cc.Free(),
        law=cc.Law(structure=structure, prewarp=sp.omega_n, compensation=cc.Compensation.none()),
        y_cmd0=0.0, faults=[], backend=backend,
    )  # fmt: skip
    design = {"rig_free": {"structure": structure, "prewarp": sp.omega_n, **backend.model_dump(mode="json")}}
    attrs = record_attrs(L, design, 1, rig_mass_outside=0.0, amplifier=False)
    return Configured(config, attrs, 1)


def record_attrs(
    L: RunRequest, design: dict[str, Any], substeps: int, *, rig_mass_outside: float, amplifier: bool
) -> dict[str, Any]:
    """The run record's attributes (docs/run-format.md); a rig-free run has no rig mass outside
    the fluid's force and no amplifier in its force's path."""
    exp, rig, truth = L.exp, L.rig, L.truth
    constants = {
        "U": exp.tow.speed_m_s, "D": rig.cylinder.D, "L": rig.cylinder.L, "rho": rig.cylinder.rho,
        "mass_outside": rig_mass_outside, "m_star": exp.structure.m_star, "omega_n": exp.structure.omega_n,
        # the flow the twin ran: its truth's viscosity, which twin.truth may change
        "nu": truth.cylinder.nu, "Re": exp.tow.speed_m_s * rig.cylinder.D / truth.cylinder.nu,
    }  # fmt: skip
    if amplifier:
        constants |= {"amplifier_cutoff_hz": rig.load_cells.filter_cutoff_hz,
                      "amplifier_order": rig.load_cells.filter_order}  # fmt: skip
    attrs: dict[str, Any] = {}
    if exp.fluid == "water" and rig.backend.kind != "ethercat":  # simulated water, not a tank's
        from vivrig.experiments.fidelity_card import conditions_of, record_attribute

        forcing = exp.forcing.model_dump() if exp.mode == "forced" else None
        c = conditions_of(exp.mode, constants, exp.structure.inline is not None, forcing)
        attrs["water_fidelity"] = record_attribute(c)
    if exp.structure.inline is not None:
        m, z, w = exp.structure.inline_parameters()
        attrs["inline"] = json.dumps({"m_star": m, "zeta_c": z, "omega_n": w,
                                      "frequency_ratio": exp.structure.inline.frequency_ratio})  # fmt: skip
    return attrs | {
        "config": json.dumps(L.resolved, default=str),
        "mode": exp.mode,
        "carriage": json.dumps(exp.carriage_profile()),
        "sample_rate_hz": rig.loop.log_rate_hz,
        "control_rate_hz": rig.loop.control_rate_hz,
        "twin_internal_rate_hz": rig.loop.control_rate_hz * substeps,
        "seed": exp.seed,
        "constants": json.dumps(constants),
        "design": json.dumps(design),
    }
