"""The run configuration the core takes, as pydantic models: the Python side of
`vivrig_core::config::RunConfig`. One `model_dump(mode="json")` crosses the boundary as a dict
(`vivrig._core.Runner`); both sides refuse unknown and missing fields, the core's error names
the field's path, and `tests/unit/test_schema.py` holds these models against the JSON Schema the
core generates from its own types (`vivrig._core.run_config_schema()`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, cast

from pydantic import BaseModel, ConfigDict, Field, create_model

from vivrig import _core_types as core_types
from vivrig.runtime.channels import SensorName
from vivrig.runtime.experiment import FLUIDS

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
    max_following_error: float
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
    adc_range: float
    adc_step: float
    adc_noise: float


def _fluid_model(kind: str, spec: type[BaseModel] | None) -> type[_M]:
    """The core's configuration of a fluid: its kind, and for a model with parameters the
    cylinder and flow (ρ, D, span, ν, the model's seed) with every parameter of the
    experiment's table for it (`experiment.FLUIDS`), which is where they are declared."""
    fields: dict[str, Any] = {"kind": (Literal[kind], kind)}
    if spec is not None:
        fields |= {k: (float, ...) for k in ("rho", "d", "span", "nu")} | {"seed": (int, ...)}
        fields |= {n: (f.annotation, ...) for n, f in spec.model_fields.items() if n != "seed"}
    return create_model(kind.capitalize(), __base__=_M, __doc__=f"The {kind} as the core takes it.", **fields)


FLUID_MODELS: dict[str, Any] = {kind: _fluid_model(kind, spec) for kind, spec in FLUIDS.items()}
if TYPE_CHECKING:
    Fluid = Any
else:
    Fluid = Annotated[Union[tuple(FLUID_MODELS.values())], Field(discriminator="kind")]  # noqa: UP007


class _Plant(_M):
    """A discretized plant of the twin: Φ, Γ for one internal step, its outputs C, D and its
    initial state."""

    phi: list[list[float]]
    gamma: list[list[float]]
    c: list[list[float]]
    d: list[list[float]]
    x0: list[float]


class Gap(_M):
    """A drive's backlash (vivrig.twin.backlash): the open mode's Φ, Γ over the engaged
    plant's state (x, δ), its δ̇ = F_m / c_g as weights on that state and the inputs, b/2."""

    phi: list[list[float]]
    gamma: list[list[float]]
    rate_x: list[float]
    rate_u: tuple[float, float, float, float]  # one per twin input
    half_gap: float


class AxisTwin(_Plant):
    """The twin's in-line axis: its plant in the cross-flow plant's form, its encoder and its
    drive's backlash."""

    encoder_step: float
    gap: Gap | None = None


class TwinBackend(_Plant):
    kind: Literal["twin"] = "twin"
    substeps: int
    delay_substeps: int
    sensors: Sensors
    gap: Gap | None = None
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


class StartupSdo(_M):
    index: int
    sub: int
    type: Literal["u8", "i8", "u16", "i16", "u32", "i32"]
    value: int


class Homing(_M):
    method: int
    position: float


class SubDevice(_M):
    position: int
    vendor: int
    product: int
    startup: tuple[StartupSdo, ...] = ()


class Scaling(_M):
    counts_per_metre: float
    velocity_counts_per_metre_per_second: float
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
    mode: Literal["csv", "csp"] = "csv"
    homing: Homing | None = None
    lead: float | None = None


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

    def to_core(self) -> core_types.RunConfig:
        """What `vivrig._core.Runner` takes: a dict of the core's own type, which
        `tests/unit/test_schema.py` holds these models to."""
        return cast("core_types.RunConfig", self.model_dump(mode="json"))
