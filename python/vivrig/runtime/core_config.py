"""The run configuration the core takes, as pydantic models: the Python side of
`vivrig_core::config::RunConfig`. One `model_dump(mode="json")` crosses the boundary as a dict
(`vivrig._core.Runner`); both sides refuse unknown and missing fields, the core's error names
the field's path, and `tests/unit/test_schema.py` holds these models against the JSON Schema the
core generates from its own types (`vivrig._core.run_config_schema()`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from vivrig.runtime.channels import SensorName

Sos = list[Annotated[list[float], Field(min_length=6, max_length=6)]]


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Free(_M):
    kind: Literal["free"] = "free"


class Forced(_M):
    kind: Literal["forced"] = "forced"
    amplitude: float
    omega: float
    ramp: float
    t_end: float
    drift: float
    inline_amplitude: float = 0.0
    inline_ratio: float = 0.0
    inline_phase: float = 0.0


class FreqResp(_M):
    kind: Literal["freqresp"] = "freqresp"
    amplitude: float
    omega: float
    ramp: float


class Pluck(_M):
    kind: Literal["pluck"] = "pluck"
    hold: float
    hold_x: float = 0.0
    t_release: float
    release: float


class Carriage(_M):
    speed: float = 0.0
    accel: float = 1.0
    t_stop: float = 0.0


class Limits(_M):
    soft_travel: float
    hard_travel: float
    max_velocity: float
    max_accel: float
    emergency_decel: float
    max_force: float
    max_speed_error: float
    deadline_tolerance: float
    max_missed: int
    max_stale: int
    stop_time: float
    lag: float


class LinearStructure(_M):
    kind: Literal["linear"] = "linear"
    mass: float
    damping: float
    stiffness: float


class NonlinearStructure(_M):
    """M ÿ + d(ẏ) + r(y) = F: the spring's and damper's fields are the core's to check
    (`crates/vivrig-core/src/structure/nonlinear.rs`, `SpringConfig`, `DamperConfig`)."""

    kind: Literal["nonlinear"] = "nonlinear"
    mass: float
    spring: dict[str, Any]
    damper: dict[str, Any]


Structure = Annotated[LinearStructure | NonlinearStructure, Field(discriminator="kind")]


class Compensation(_M):
    output_sos: Sos
    d1: float
    inertia_sos: Sos

    @classmethod
    def none(cls) -> Compensation:
        """No compensation: the command is the structure's velocity (a rig-free run's law)."""
        return cls(output_sos=[], d1=0.0, inertia_sos=[])


class AxisLaw(_M):
    """One more axis's structure and compensation (the in-line axis of a two-axis run)."""

    structure: Structure
    prewarp: float
    compensation: Compensation


class Law(_M):
    structure: Structure
    prewarp: float
    compensation: Compensation
    inline: AxisLaw | None = None


class NanFault(_M):
    kind: Literal["nan"] = "nan"
    at: float
    channel: SensorName


class SpikeFault(_M):
    kind: Literal["spike"] = "spike"
    at: float
    channel: SensorName
    value: float
    until: float


class DriftFault(_M):
    kind: Literal["drift"] = "drift"
    at: float
    channel: SensorName
    rate: float


class StaleFault(_M):
    kind: Literal["stale"] = "stale"
    at: float


class LateFault(_M):
    kind: Literal["late"] = "late"
    at: float
    lateness: float


class CommandFault(_M):
    kind: Literal["command"] = "command"
    at: float
    rate: float


Fault = Annotated[
    NanFault | SpikeFault | DriftFault | StaleFault | LateFault | CommandFault, Field(discriminator="kind")
]


class Sensors(_M):
    encoder_step: float
    backlash: float
    adc_range: float
    adc_step: float
    adc_noise: float


class Air(_M):
    kind: Literal["air"] = "air"


class Water(_M):
    """The water model's parameters (docs/fluid-models.md) with the cylinder and flow; the
    experiment's `[water]` table (`runtime/experiment.py`, `WaterSpec`) gives every one."""

    kind: Literal["water"] = "water"
    rho: float
    d: float
    span: float
    nu: float
    strouhal: float
    cl0: float
    excitation_scale: float
    excitation_small: float
    amplitude_scale: float
    limit_v_start: float
    limit_v_full: float
    limit_floor: float
    sync_band_slow: float
    sync_band_fast: float
    wake_added_mass: float
    wake_added_mass_low: float
    wake_added_mass_v_start: float
    wake_added_mass_v_end: float
    added_mass_coefficient: float
    effective_added_mass_min: float
    lower_branch_onset: float
    lower_branch_limit: float
    sync_end_v: float
    sync_amplitude: float
    flow_damping: float
    cd0: float
    drag_fluctuation_fixed: float
    drag_fluctuation: float
    phase_diffusion: float
    span_coupling: float
    amplitude_noise: float
    seed: int


Fluid = Annotated[Air | Water, Field(discriminator="kind")]


class _Plant(_M):
    """A discretized plant of the twin: Φ, Γ for one internal step, its outputs C, D and its
    initial state."""

    phi: list[list[float]]
    gamma: list[list[float]]
    c: list[list[float]]
    d: list[list[float]]
    x0: list[float]


class AxisTwin(_Plant):
    """The twin's in-line axis: its plant in the cross-flow plant's form, and its encoder."""

    encoder_step: float
    backlash: float


class TwinBackend(_Plant):
    kind: Literal["twin"] = "twin"
    substeps: int
    delay_substeps: int
    sensors: Sensors
    seed: int
    fluid: Fluid
    inline: AxisTwin | None = None


class RigFreeBackend(_M):
    """The fluid on an ideal structure (`law.structure`, its own mass): no drive, no loop."""

    kind: Literal["rig_free"] = "rig_free"
    step: float
    added_mass: float
    y0: float
    fluid: Fluid


class SubDevice(_M):
    position: int
    vendor: int
    product: int


class Scaling(_M):
    counts_per_metre: float
    channels: tuple[SensorName, SensorName, SensorName, SensorName]
    volts_per_unit: tuple[float, float, float, float]


class EthercatBackend(_M):
    kind: Literal["ethercat"] = "ethercat"
    interface: str
    drive: SubDevice
    analog: SubDevice
    scaling: Scaling
    max_velocity: float
    quick_stop_decel: float
    watchdog: float
    wkc_limit: int
    frame_timeout: float
    following_window: float
    delay: float
    lockstep: bool
    distributed_clocks: bool


Backend = Annotated[TwinBackend | RigFreeBackend | EthercatBackend, Field(discriminator="kind")]


class Verdict(_M):
    max_period_jitter_p99: float
    max_overruns: int
    max_missed_deadlines: int


class RunConfig(_M):
    period: float
    duration: float
    log_period: float
    after_stop: float
    time_every: int
    ring_capacity: int
    driver: Literal["inline", "thread", "realtime"]
    priority: int
    verdict: Verdict
    mode: Annotated[Free | Forced | FreqResp | Pluck, Field(discriminator="kind")]
    carriage: Carriage
    limits: Limits
    inline_limits: Limits | None = None
    law: Law
    soft_filter_sos: Sos
    y_cmd0: float
    x_cmd0: float = 0.0
    faults: list[Fault]
    backend: Backend

    def to_core(self) -> dict[str, Any]:
        """What `vivrig._core.Runner` takes."""
        return self.model_dump(mode="json")
