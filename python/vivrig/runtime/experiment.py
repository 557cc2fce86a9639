"""Experiment configuration: what to run on the rig (or its twin), validated.

An experiment TOML names its rig file and the mode; `--set key=value` overrides any dotted
key. See docs/experiments.md for every key.
"""

from __future__ import annotations

import copy
import math
import tomllib
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from vivrig.config import Rig, _format_validation_error, read_toml, rig_from_dict
from vivrig.errors import ConfigError
from vivrig.runtime.channels import SensorName
from vivrig.runtime.limits import check_experiment, check_within_rig, rig_defaults

Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class _S(BaseModel):
    # strict: a boolean or a string is never a number (`seed = true` is no seed 1)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class SpringSpec(_S):
    """The restoring force r(y) (docs/structures.md); k₁ = M ω_n² is the linear stiffness
    `omega_n` sets, r'(0) for every kind but a table."""

    kind: Literal["linear", "cubic", "piecewise", "table"] = "linear"
    k3_over_k1_per_m2: float = Field(
        0.0, allow_inf_nan=False, description="cubic: r = k₁(y + (k₃/k₁) y³); > 0 hardening, < 0 softening"
    )
    breaks_m: list[Annotated[float, Field(allow_inf_nan=False)]] = Field(
        default_factory=list, description="piecewise: the breakpoints, increasing [m]"
    )
    stiffness_ratios: list[NonNeg] = Field(
        default_factory=list, description="piecewise: each segment's stiffness over k₁, one more than breaks"
    )
    table: str | None = Field(
        None, description="table: a CSV of position_m, force_N (relative to the experiment file)"
    )

    @model_validator(mode="after")
    def _kind(self) -> SpringSpec:
        if self.kind == "cubic" and self.k3_over_k1_per_m2 == 0.0:
            raise ValueError("structure.spring.k3_over_k1_per_m2: a cubic spring needs k₃/k₁ ≠ 0 [1/m²]")
        if self.kind != "cubic" and self.k3_over_k1_per_m2 != 0.0:
            raise ValueError('structure.spring.k3_over_k1_per_m2: only for kind = "cubic"')
        if self.kind == "piecewise":
            n = len(self.breaks_m)
            if n == 0 or len(self.stiffness_ratios) != n + 1:
                raise ValueError(
                    f"structure.spring.stiffness_ratios: {len(self.stiffness_ratios)} given for {n} "
                    f"breaks_m; a piecewise spring needs at least one break and one ratio more than breaks"
                )
            if any(b <= a for a, b in zip(self.breaks_m, self.breaks_m[1:], strict=False)):
                raise ValueError(f"structure.spring.breaks_m: {self.breaks_m} must increase strictly")
            if max(self.stiffness_ratios) <= 0:
                raise ValueError("structure.spring.stiffness_ratios: at least one segment must be > 0")
        elif self.breaks_m or self.stiffness_ratios:
            raise ValueError('structure.spring.breaks_m, stiffness_ratios: only for kind = "piecewise"')
        if (self.kind == "table") != (self.table is not None):
            raise ValueError('structure.spring.table: a CSV path for kind = "table", and only then')
        return self


class DamperSpec(_S):
    """Damping beyond the linear ζ_c (docs/structures.md); each term 0 by default."""

    quadratic_N_s2_m2: NonNeg = Field(0.0, description="c₂ of c₂|ẏ|ẏ")
    coulomb_N: NonNeg = Field(0.0, description="F_c of Coulomb friction F_c·ẏ/√(ẏ² + v_ε²)")
    coulomb_velocity_m_s: Pos = Field(1e-3, description="v_ε, the friction's smoothing of sign(ẏ)")
    zeta_harvester: NonNeg = Field(
        0.0, description="a harvester load c_h = 2 ζ_h ω_n M; its power c_h ẏ² is the p_harvest channel"
    )
    table: str | None = Field(
        None, description="a CSV of velocity_m_s, force_N added to the rest (relative to the experiment file)"
    )


MStar = Annotated[float, Field(ge=0.01, le=1e4, allow_inf_nan=False)]
Zeta = Annotated[float, Field(ge=0, le=10, allow_inf_nan=False)]


class InlineSpec(_S):
    """The in-line axis x of a two-axis structure (docs/structures.md, "Two axes"): a linear
    structure of its own, driven by the drag; unset keys take the cross-flow axis's."""

    m_star: MStar | None = Field(None, description="in-line mass ratio m*_x (unset: structure.m_star)")
    zeta_c: Zeta | None = Field(None, description="in-line damping ratio ζ_x (unset: structure.zeta_c)")
    frequency_ratio: Annotated[float, Field(gt=0, le=20, allow_inf_nan=False)] = Field(
        1.0, description="ω_nx / ω_n, the in-line natural frequency over the cross-flow one"
    )


class StructureSpec(_S):
    m_star: MStar = 4.0
    zeta_c: Zeta = 0.01
    omega_n: Annotated[float, Field(gt=0, le=1e4, allow_inf_nan=False)] = 5.0
    spring: SpringSpec = Field(default_factory=SpringSpec)
    damper: DamperSpec = Field(default_factory=DamperSpec)
    inline: InlineSpec | None = Field(None, description="a second, in-line axis; none: cross-flow only")

    @property
    def nonlinear(self) -> bool:
        """Whether the loop runs the general structure instead of the linear one."""
        return self.spring.kind != "linear" or self.damper != DamperSpec()

    @property
    def axes(self) -> int:
        """How many axes move: 1 cross-flow, 2 with the in-line axis."""
        return 1 if self.inline is None else 2

    def inline_parameters(self) -> tuple[float, float, float]:
        """(m*_x, ζ_x, ω_nx) of the in-line axis."""
        x = self.inline or InlineSpec()
        m = x.m_star if x.m_star is not None else self.m_star
        z = x.zeta_c if x.zeta_c is not None else self.zeta_c
        return m, z, x.frequency_ratio * self.omega_n


class DesignSpec(_S):
    compensation: Literal["none", "lead", "filter-cutoff", "auto"] = "none"
    allow_unstable_controller: bool = False


class Forcing(_S):
    omega_rad_s: Pos = 5.0
    amplitude: Pos = Field(0.5, description="N for freqresp, m for forced")
    ramp_cycles: NonNeg = 3.0
    drift_m_s: float = Field(0.0, allow_inf_nan=False, description="forced: a steady drift under the sine")
    inline_amplitude_m: NonNeg = Field(
        0.0, description="forced, two axes: in-line x = A_x sin(r ω t + θ) under the same ramps [m]"
    )
    inline_frequency_ratio: Pos = Field(
        2.0, description="forced, two axes: r, the in-line over the cross-flow ω"
    )
    inline_phase_deg: float = Field(0.0, allow_inf_nan=False, description="forced, two axes: θ [deg]")


class Pluck(_S):
    displacement_m: float = Field(0.02, allow_inf_nan=False)
    inline_displacement_m: float = Field(
        0.0, allow_inf_nan=False, description="two axes: where the in-line axis is held, released with y [m]"
    )
    hold_s: NonNeg = 2.0
    release_s: Pos = Field(0.05, description="time the hold force takes to fall to zero")


class Tow(_S):
    speed_m_s: NonNeg = 0.0
    accel_m_s2: Pos = 0.5
    tank_length_m: Pos = 30.0


class TwinSpec(_S):
    ideal: bool = False
    # None: the fewest internal steps per control period that make the truth's delay whole
    substeps: Annotated[int, Field(ge=1, le=64)] | None = None
    adc_range_N: Pos = 100.0
    adc_bits: Annotated[int, Field(ge=8, le=32)] = 16
    adc_noise_N: NonNeg = 0.02
    encoder_step_m: NonNeg | None = None  # default 1/kenc of the rig
    backlash_m: NonNeg | None = None  # default drive.backlash of the rig
    truth: dict[str, Any] = Field(
        default_factory=dict, description="dotted rig keys the twin's truth overrides"
    )
    rig_free: bool = Field(
        False, description="the fluid on an ideal structure: no drive, controller or load cells"
    )
    rig_free_step_s: Annotated[float, Field(gt=0, le=1e-3, allow_inf_nan=False)] = 1e-4
    start_displacement_m: float = Field(
        0.0, allow_inf_nan=False, description="rig-free: where the structure starts, at rest [m]"
    )


class WaterSpec(_S):
    """Parameters of the water model (docs/fluid-models.md); the defaults are its calibration."""

    added_mass_coefficient: NonNeg = Field(1.0, description="C_A, potential flow: 1 for a circle")
    strouhal: NonNeg = Field(0.0, description="0: Roshko's St = 0.198 (1 - 19.7/Re)")
    cl0: NonNeg = Field(0.3, description="lift amplitude on a fixed cylinder")
    excitation_scale: Pos = 0.6
    excitation_small: Pos = 0.78
    amplitude_scale: Pos = 1.04
    sync_band_slow: Annotated[float, Field(gt=0, lt=1)] = 0.7
    sync_band_fast: Annotated[float, Field(gt=0, lt=1)] = 0.3
    limit_v_start: Pos = 3.5
    limit_v_full: Pos = 5.3
    limit_floor: Annotated[float, Field(gt=0, le=1)] = 0.3
    wake_added_mass: NonNeg = 1.6
    wake_added_mass_low: NonNeg = 0.5
    wake_added_mass_v_start: Pos = 4.5
    wake_added_mass_v_end: Pos = 7.0
    effective_added_mass_min: float = Field(
        -0.54, allow_inf_nan=False, description="the least C_EA the locked wake gives (lower branch)"
    )
    lower_branch_onset: float = Field(
        0.0, allow_inf_nan=False, description="C_EA below which the response takes the lower branch"
    )
    lower_branch_limit: Annotated[float, Field(gt=0, le=1)] = Field(
        0.5, description="the lower branch's amplitude limit, as a share of the upper branch's"
    )
    sync_end_v: Pos = Field(9.25, description="U/(f D) at which the wake lets go of the motion")
    sync_amplitude: Pos = 0.1
    flow_damping: NonNeg = 0.2
    cd0: Pos = 1.15
    drag_fluctuation_fixed: NonNeg = Field(
        0.05, description="the in-line wake: C_x' at 2f_s on a fixed cylinder, phased to the lift's wakes"
    )
    drag_fluctuation: NonNeg = Field(0.15, description="the in-line wake: C_x' added per unit A*")
    phase_diffusion: NonNeg = 0.05
    span_coupling: NonNeg = 0.1
    amplitude_noise: Annotated[float, Field(ge=0, le=0.5)] = 0.08
    seed: Annotated[int, Field(ge=0, lt=2**63)] | None = Field(None, description="None: from the run's seed")

    @model_validator(mode="after")
    def _band(self) -> WaterSpec:
        if self.wake_added_mass_v_end <= self.wake_added_mass_v_start:
            raise ValueError(
                f"water.wake_added_mass_v_end: {self.wake_added_mass_v_end} must exceed "
                f"water.wake_added_mass_v_start = {self.wake_added_mass_v_start}"
            )
        if self.effective_added_mass_min >= self.added_mass_coefficient:
            raise ValueError(
                f"water.effective_added_mass_min: {self.effective_added_mass_min} must lie below "
                f"water.added_mass_coefficient = {self.added_mass_coefficient} (the wake's part is negative)"
            )
        if self.limit_v_full <= self.limit_v_start:
            raise ValueError(
                f"water.limit_v_full: {self.limit_v_full} must exceed "
                f"water.limit_v_start = {self.limit_v_start}"
            )
        return self


# The fluids an experiment may name, each with the table of its model's parameters (the
# experiment's section of the same name), or None for a fluid with none. Adding a model: its
# Rust module and its variant in `crates/vivrig-core/src/fluid/mod.rs`, its spec here with an
# entry below and a section of `Experiment`; the core's configuration takes it from this table.
FLUIDS: dict[str, type[_S] | None] = {"air": None, "water": WaterSpec}


class SupervisorSpec(_S):
    """The supervisor's limits for one experiment. Where a key is not given it is the rig's
    (`[limits]` of the rig file, `rig_defaults`); a value beyond the rig's is refused."""

    soft_travel_m: Pos = 0.24
    hard_travel_m: Pos = 0.30
    max_velocity_m_s: Pos = 1.5
    max_accel_m_s2: Pos = Field(30.0, description="the drive's acceleration limit; stops brake within it")
    emergency_decel_m_s2: Pos = Field(60.0, description="hardest braking when the margin needs it")
    max_force_N: Pos = 400.0
    max_speed_error_m_s: Pos = Field(0.05, description="carriage speed against its planned profile")
    max_following_error_m: Pos = Field(0.015, description="|integrated command − measured position|")
    stop_time_s: Annotated[float, Field(gt=0, le=2.0, allow_inf_nan=False)] = 0.25
    deadline_tolerance_periods: Pos = 0.5
    max_missed_deadlines: Annotated[int, Field(ge=0)] = 20
    max_stale_ticks: Annotated[int, Field(ge=0)] = 10
    inline_soft_travel_m: Pos = Field(0.09, description="two axes: the in-line soft travel [m]")
    inline_hard_travel_m: Pos = Field(0.15, description="two axes: the in-line hard travel [m]")
    inline_max_velocity_m_s: Pos = Field(1.5, description="two axes: the in-line velocity limit")
    inline_max_accel_m_s2: Pos = Field(30.0, description="two axes: the in-line drive's acceleration limit")
    inline_max_following_error_m: Pos = Field(0.015, description="two axes: the in-line following error")

    @model_validator(mode="after")
    def _order(self) -> SupervisorSpec:
        for soft, hard in (
            ("soft_travel_m", "hard_travel_m"),
            ("inline_soft_travel_m", "inline_hard_travel_m"),
        ):
            if getattr(self, hard) <= getattr(self, soft):
                raise ValueError(
                    f"supervisor.{hard}: {getattr(self, hard)} must exceed "
                    f"supervisor.{soft} = {getattr(self, soft)}"
                )
        return self


class TimingSpec(_S):
    """Validity thresholds for real-time runs (simulated time is valid by construction)."""

    max_period_jitter_p99_s: Pos = 2e-4
    max_overruns: Annotated[int, Field(ge=0)] = 0
    max_missed_deadlines: Annotated[int, Field(ge=0)] = 0


class Fault(_S):
    """One injected fault; each kind trips the check it exists to test (docs/runtime.md)."""

    kind: Literal["nan", "spike", "stale", "deadline", "travel", "velocity"]
    at_s: NonNeg
    channel: SensorName | None = Field(
        None,
        description="a sensor channel (y, x, lift_a, lift_b, drag, u): nan and spike default to lift_a; "
        "travel to lift_a, or y if forced",
    )


class Experiment(_S):
    rig: str
    mode: Literal["free", "forced", "freqresp", "pluck", "tow"]
    # at least 1 s (a shorter run holds no cycle to analyse: 1e-9 s once gave a "valid" record
    # of one sample), at most a day (1e300 s once wrote 746 MB in 20 s before anything stopped it)
    duration_s: Annotated[float, Field(ge=1.0, le=86_400.0, allow_inf_nan=False)] = 60.0
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 1
    fluid: str = "air"
    structure: StructureSpec = Field(default_factory=StructureSpec)
    design: DesignSpec = Field(default_factory=DesignSpec)
    forcing: Forcing = Field(default_factory=Forcing)
    pluck: Pluck = Field(default_factory=Pluck)
    tow: Tow = Field(default_factory=Tow)
    twin: TwinSpec = Field(default_factory=TwinSpec)
    water: WaterSpec = Field(default_factory=WaterSpec)
    supervisor: SupervisorSpec = Field(default_factory=SupervisorSpec)
    timing: TimingSpec = Field(default_factory=TimingSpec)
    faults: list[Fault] = Field(default_factory=list)

    @model_validator(mode="after")
    def _consistent(self) -> Experiment:
        if self.fluid not in FLUIDS:
            raise ValueError(f"fluid: '{self.fluid}' is not available; allowed: {', '.join(FLUIDS)}")
        if self.mode == "tow" and self.tow.speed_m_s <= 0:
            raise ValueError("tow.speed_m_s: a tow needs a speed > 0")
        u, a, tank = self.tow.speed_m_s, self.tow.accel_m_s2, self.tow.tank_length_m
        if u > 0:
            if u * u / a > tank:
                raise ValueError(
                    f"tow.speed_m_s: {u} m/s with {a} m/s² ramps needs {u * u / a:.4g} m of tank to "
                    f"accelerate and brake, more than tow.tank_length_m = {tank} m; allowed: "
                    f"speed_m_s <= {math.sqrt(a * tank):.4g} m/s at this acceleration, or "
                    f"accel_m_s2 >= {u * u / tank:.4g} m/s² at this speed"
                )
            t_max = tank / u + u / a
            if self.duration_s > t_max + 1e-9:
                raise ValueError(
                    f"duration_s: {self.duration_s} s exceeds what the {tank} m tank "
                    f"allows at {u} m/s with {a} m/s² ramps; allowed: "
                    f"duration_s <= {t_max:.4g}"
                )
            if self.duration_s <= u / a:
                raise ValueError(
                    f"duration_s: {self.duration_s} s ends before the carriage reaches tow.speed_m_s = "
                    f"{u} m/s ({u / a:.4g} s at {a} m/s²); allowed: duration_s > {u / a:.4g}"
                )
        if self.mode == "forced":
            period = 2 * math.pi / self.forcing.omega_rad_s
            need = (2 * self.forcing.ramp_cycles + 1) * period
            if self.duration_s < need:
                raise ValueError(
                    f"duration_s: {self.duration_s} s is too short for forced motion with "
                    f"{self.forcing.ramp_cycles} ramp cycles in and out at {self.forcing.omega_rad_s} rad/s; "
                    f"allowed: duration_s >= {need:.4g}"
                )
        if self.forcing.drift_m_s != 0.0:
            travel = abs(self.forcing.drift_m_s) * self.duration_s + self.forcing.amplitude
            if self.mode != "forced":
                raise ValueError("forcing.drift_m_s: a drift is for forced motion only (mode = forced)")
            if travel > self.supervisor.soft_travel_m:
                raise ValueError(
                    f"forcing.drift_m_s: {self.forcing.drift_m_s} m/s over {self.duration_s} s travels "
                    f"{travel:.3g} m, beyond supervisor.soft_travel_m = {self.supervisor.soft_travel_m}; "
                    "allowed: |drift| · duration + amplitude within the soft travel"
                )
        if self.twin.rig_free and self.mode not in ("free", "tow"):
            raise ValueError(
                f'twin.rig_free: a rig-free run is free vibration (mode = "free" or "tow"), not '
                f"mode = {self.mode!r}"
            )
        if not self.twin.rig_free and self.twin.start_displacement_m != 0.0:
            raise ValueError("twin.start_displacement_m: only for a rig-free run (twin.rig_free = true)")
        if self.twin.rig_free and abs(self.twin.start_displacement_m) >= self.supervisor.soft_travel_m:
            raise ValueError(
                f"twin.start_displacement_m: {self.twin.start_displacement_m} m; allowed: inside "
                f"supervisor.soft_travel_m = {self.supervisor.soft_travel_m} m"
            )
        if self.mode == "pluck" and self.pluck.hold_s >= self.duration_s:
            raise ValueError("pluck.hold_s: the hold must end before duration_s")
        self._two_axis_consistent()
        return self

    def _two_axis_consistent(self) -> None:
        two = self.structure.inline is not None
        if self.forcing.inline_amplitude_m > 0 and not (two and self.mode == "forced"):
            raise ValueError(
                'forcing.inline_amplitude_m: in-line forced motion needs mode = "forced" and a two-axis '
                "structure ([structure.inline])"
            )
        if self.pluck.inline_displacement_m != 0.0 and not two:
            raise ValueError(
                "pluck.inline_displacement_m: an in-line pluck needs a two-axis structure "
                "([structure.inline])"
            )
        if two and self.twin.rig_free:
            raise ValueError(
                "structure.inline: a rig-free run is cross-flow only; allowed: twin.rig_free = false, or no "
                "[structure.inline]"
            )

    @property
    def tow_stop_s(self) -> float:
        u = self.tow.speed_m_s
        return self.tow.tank_length_m / u + u / self.tow.accel_m_s2 if u > 0 else math.inf

    def carriage_profile(self) -> dict[str, float]:
        """The carriage's speed over the run as it is driven: accelerate, steady, brake."""
        u, a = self.tow.speed_m_s, self.tow.accel_m_s2
        if u <= 0:
            return {"speed_m_s": 0.0}
        t_up, t_stop, end = u / a, self.tow_stop_s, self.duration_s
        t_down = t_stop - t_up
        if end <= t_down:
            dist = u * (end - 0.5 * t_up)
        else:
            left = t_stop - end
            dist = u * (t_stop - t_up) - 0.5 * a * left * left
        return {
            "speed_m_s": u, "accel_m_s2": a, "steady_from_s": t_up, "steady_until_s": min(t_down, end),
            "brake_done_s": t_stop, "distance_m": dist, "tank_length_m": self.tow.tank_length_m,
        }  # fmt: skip


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word such as lead or air


def apply_sets(data: dict[str, Any], sets: list[str]) -> dict[str, Any]:
    """Apply `key=value` overrides on dotted keys (TOML values; bare words as strings)."""
    out = copy.deepcopy(data)
    for item in sets:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key=value, e.g. structure.zeta_c=0.02")
        key, text = item.split("=", 1)
        parts = key.strip().split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {key}: '{p}' is not a table")
        node[parts[-1]] = _parse_value(text.strip())
    return out


def _set_updates(data: dict[str, Any], updates: dict[str, Any]) -> dict[str, Any]:
    """A copy of an experiment's data with dotted keys set to typed values."""
    out = copy.deepcopy(data)
    for key, value in updates.items():
        node = out
        *parents, leaf = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{key}: '{p}' is not a table")
        node[leaf] = value
    return out


def _dotted_keys(truth: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """`twin.truth` as dotted rig keys: `--set twin.truth.drive.Tm=2e-5` arrives as the table
    {"drive": {"Tm": 2e-5}}, which sets one key of the drive, not the whole table."""
    out: dict[str, Any] = {}
    for k, v in truth.items():
        if isinstance(v, dict):
            out |= _dotted_keys(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out


def _set_dotted(d: dict[str, Any], key: str, value: Any) -> None:
    """Set a truth key of the rig's data; a key the rig file leaves at its default is a key too."""
    parts = key.split(".")
    node: dict[str, Any] = d
    model: type[BaseModel] | None = Rig
    for p in parts[:-1]:
        if p not in node or not isinstance(node[p], dict):
            raise ConfigError(f"twin.truth.{key}: no rig table '{p}'")
        node = node[p]
        field = model.model_fields.get(p) if model is not None else None
        model = _section_model(field.annotation) if field is not None else None
    if parts[-1] not in node and (model is None or parts[-1] not in model.model_fields):
        raise ConfigError(f"twin.truth.{key}: the rig has no key '{parts[-1]}' in '{'.'.join(parts[:-1])}'")
    node[parts[-1]] = value


def _section_model(annotation: Any) -> type[BaseModel] | None:
    """The rig section's model behind a field's annotation (`Inline | None` → Inline)."""
    for t in (annotation, *typing.get_args(annotation)):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
    return None


class RunRequest:
    """The unit of work: an experiment with its updates applied, its resolved rig (nominal,
    for the design) and the twin's truth. `--set key=value` text ends at the CLI and
    campaign-file edge (`load_experiment`); inside the package a request changes by
    `with_updates`, with typed values."""

    def __init__(self, data: dict[str, Any], source: str, rig_data: dict[str, Any], rig_source: str):
        rig = rig_from_dict(rig_data, source=rig_source)
        try:
            exp = Experiment.model_validate(rig_defaults(data, rig))
        except ValidationError as err:
            raise ConfigError(_format_validation_error(source, err, Experiment)) from None
        check_within_rig(exp, rig, rig_source)
        check_experiment(exp, rig)
        self.tables = _tables(exp, Path(source).parent)
        truth_data = copy.deepcopy(rig_data)
        if not exp.twin.ideal:
            for k, v in _dotted_keys(exp.twin.truth).items():
                _set_dotted(truth_data, k, v)
        self.exp, self.rig = exp, rig
        self.truth = rig_from_dict(truth_data, source=f"{rig_source} with twin.truth")
        self.source, self.rig_source = source, rig_source
        self._data, self._rig_data = data, rig_data

    def with_updates(self, updates: dict[str, Any]) -> RunRequest:
        """This request with dotted keys set to typed values, checked as a whole again."""
        return RunRequest(_set_updates(self._data, updates), self.source, self._rig_data, self.rig_source)

    @property
    def resolved(self) -> dict[str, Any]:
        return {
            "experiment": self.exp.model_dump(),
            "rig": self.rig.model_dump(),
            "truth": self.truth.model_dump(),
        }

    @property
    def inputs(self) -> dict[str, str]:
        """The files this experiment was read from, by role."""
        return {"experiment": self.source, "rig": self.rig_source} | {
            f"structure_{role}_table": t.source for role, t in self.tables.items()
        }


def _tables(exp: Experiment, folder: Path) -> dict[str, Any]:
    """The structure's CSV tables (`vivrig.design.nonlinear.Table`), read when it has any:
    only then is the design package (and python-control) loaded here."""
    if exp.structure.spring.table is None and exp.structure.damper.table is None:
        return {}
    from vivrig.design.nonlinear import structure_tables

    return structure_tables(exp, folder)


def load_experiment(
    path: str | Path, sets: list[str] | None = None, updates: dict[str, Any] | None = None
) -> RunRequest:
    """Read an experiment file and its rig; `sets` are the CLI's `key=value` overrides and
    `updates` typed ones, both applied before the experiment is checked as a whole (a file may
    need them to be valid, as a procedure's template does)."""
    p = Path(path)
    data = _set_updates(apply_sets(read_toml(p), sets or []), updates or {})
    rig_name = data.get("rig")
    if not isinstance(rig_name, str):  # validated whole (with the rig's limits) once the rig is read
        try:
            Experiment.model_validate(data)
        except ValidationError as err:
            raise ConfigError(_format_validation_error(str(p), err, Experiment)) from None
        raise ConfigError(f'{p}: rig: missing; the experiment names its rig file, e.g. rig = "rig.toml"')
    if "\0" in rig_name:
        raise ConfigError(f"{p}: rig: {rig_name!r}: a path cannot hold a NUL character")
    try:
        rig_path = (p.parent / rig_name).resolve()
    except OSError as err:
        raise ConfigError(f"{p}: rig: {rig_name[:80]!r}: {err.strerror}") from None
    return RunRequest(data, str(p), read_toml(rig_path), str(rig_path))
