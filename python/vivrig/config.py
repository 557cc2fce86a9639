"""Typed, validated rig configuration (TOML).

Every quantity is SI. Symbols follow the paper (Eqs. 8–20, 28–29): see docs/config.md and,
for where each reference value comes from, docs/reference-rig.md.

A missing, non-finite or physically impossible value is rejected with a `ConfigError`
naming the dotted key and the allowed range; unknown keys are rejected too, so a typo
cannot silently fall back to a default.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from vivrig.bus.config import Backend, TwinBackend
from vivrig.errors import ConfigError
from vivrig.physics import displaced_mass

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


def Ranged(lo: float, hi: float, *, lo_open: bool = False) -> Any:
    """The constraint of a float in a physically sensible range (`Annotated[float, Ranged(…)]`):
    outside it, the model and design lose meaning (a 1e-300 encoder gain, a 5e-324 m
    cylinder) before they lose precision."""
    if lo_open:
        return Field(gt=lo, le=hi, allow_inf_nan=False)
    return Field(ge=lo, le=hi, allow_inf_nan=False)


# masses, stiffnesses and damping of a towing-tank rig, with orders of magnitude to spare
Mass = Annotated[float, Ranged(1e-3, 1e5)]
Stiffness = Annotated[float, Ranged(0.0, 1e12)]
Damping = Annotated[float, Ranged(0.0, 1e9)]


# the sampled closed loop carries one state per control period of delay: beyond this its exact
# analysis (eigenvalues of a dense matrix) outgrows a lab PC
MAX_DELAY_SAMPLES = 1000


class _Section(BaseModel):
    # strict: a boolean or a string is never a number (TOML `D = true` is no 1 m cylinder)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Cylinder(_Section):
    """The test cylinder and the fluid it displaces (∇ = π D² L / 4)."""

    D: Annotated[float, Ranged(1e-3, 10.0)] = Field(description="diameter [m]")
    L: Annotated[float, Ranged(1e-3, 100.0)] = Field(description="wetted length between the end plates [m]")
    M_c: Mass = Field(description="rigid-body mass outside the load cells, M_c [kg]")
    rho: Annotated[float, Ranged(0.1, 2e4)] = Field(
        1000.0, description="fluid density used for m* and ∇ [kg/m³]"
    )
    nu: Annotated[float, Ranged(1e-8, 1e-2)] = Field(1.0e-6, description="kinematic viscosity [m²/s]")

    @property
    def displaced_mass(self) -> float:
        """ρ∇ [kg]."""
        return displaced_mass(self.rho, self.D, self.L)


class Structure(_Section):
    """Three-mass equivalent of the rig (paper Fig. 1, Eqs. 10–17)."""

    M0: Mass = Field(description="bracket and slide mass [kg]")
    B0: Damping = Field(description="slide damping [N s/m]")
    K0: Stiffness = Field(description="support spring, F_s + G = K0 y [N/m]")
    Mb1: Mass = Field(description="supporting-beam end mass, one side [kg]")
    Bb1: Damping = Field(description="supporting-beam damping, one side [N s/m]")
    Kb1: Annotated[float, Ranged(1.0, 1e12)] = Field(description="supporting-beam stiffness, one side [N/m]")
    Mc1: Mass = Field(description="cylinder vibrational (modal) mass [kg]")
    Bc1: Damping = Field(description="cylinder bending damping [N s/m]")
    Kc1: Annotated[float, Ranged(1.0, 1e12)] = Field(description="cylinder bending stiffness [N/m]")
    Mc1_prime: Mass = Field(description="cylinder vibrational mass seen by the load cells, M'_c1 [kg]")


class Drive(_Section):
    """MEI PD servo, motor and linear drive (Eq. 8)."""

    kv: Annotated[float, Ranged(1e-6, 1e6)] = Field(description="torque per servo volt [N m/V]")
    kenc: Annotated[float, Ranged(1e2, 1e10)] = Field(description="encoder counts per metre of travel [1/m]")
    km: Annotated[float, Ranged(1e-6, 1.0)] = Field(description="gear ratio, travel per motor radian [m/rad]")
    Kp: Annotated[float, Ranged(1e-9, 1e6, lo_open=True)] = Field(
        description="MEI proportional gain [V/count]"
    )
    Kd_dt: Annotated[float, Ranged(0.0, 1e6)] = Field(description="MEI derivative gain K_d δt [V s/count]")
    Tm: Annotated[float, Ranged(1e-9, 10.0)] = Field(description="motor/amplifier time constant T_m [s]")
    backlash: Annotated[float, Ranged(0.0, 0.05)] = Field(1.0e-3, description="linear-drive backlash [m]")
    backlash_damping: Annotated[float, Ranged(1.0, 1e9)] = Field(
        1.0e6,
        description="viscous coupling across the backlash gap: the force the motor passes to the slide "
        "per m/s of lost motion while the gap is open [N s/m]",
    )

    @property
    def stiffness(self) -> float:
        """Servo stiffness k_v k_enc K_p / k_m [N/m]."""
        return self.kv * self.kenc * self.Kp / self.km

    @property
    def damping(self) -> float:
        """Servo damping k_v k_enc K_d δt / k_m [N s/m]."""
        return self.kv * self.kenc * self.Kd_dt / self.km


class LoadCells(_Section):
    """Kistler load cells and charge amplifiers (Eq. 20): a Butterworth low-pass."""

    filter_cutoff_hz: Positive = Field(description="amplifier cut-off [Hz]")
    filter_order: Annotated[int, Field(ge=1, le=8)] = Field(3, description="Butterworth order")
    count: Annotated[int, Field(ge=1, le=2)] = Field(2, description="load cells (one per end)")


class Loop(_Section):
    """The real-time control loop and its lag."""

    control_rate_hz: Annotated[float, Ranged(10.0, 1e5)] = Field(description="control-loop rate [Hz]")
    log_rate_hz: Annotated[float, Ranged(1.0, 1e5)] = Field(400.0, description="logging rate [Hz]")
    delay_s: Annotated[float, Ranged(0.0, 1.0)] = Field(
        description="τ of Eq. 9: all lag from force sample to motion command, including the "
        "zero-order hold's half sample [s]"
    )
    delay_uncertainty_s: Annotated[float, Ranged(0.0, 1.0)] = Field(
        0.002,
        description="how much longer than delay_s the drive may take: every stop is planned for "
        "delay_s plus this [s]",
    )
    priority: Annotated[int, Field(ge=0, le=88, strict=True)] = Field(
        80,
        description="SCHED_FIFO priority of a real-time loop (an EtherCAT bus's threads run 5 and 10 "
        "above it); 0: ordinary scheduling",
    )

    @property
    def period(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def nyquist_hz(self) -> float:
        return 0.5 * self.control_rate_hz

    @property
    def delay_samples(self) -> int:
        """Whole control periods in τ once the ZOH's half period is taken out."""
        return math.floor((self.delay_s - 0.5 * self.period) / self.period + 1e-9)

    @property
    def delay_remainder_s(self) -> float:
        """Sub-sample part of τ left after the ZOH and the whole samples (a transport lag)."""
        rem = self.delay_s - 0.5 * self.period - self.delay_samples * self.period
        return 0.0 if abs(rem) < 1e-12 else rem


class Rolloff(_Section):
    """One second-order rolloff of the controller (Eq. 28): frequency [Hz] and damping ratio."""

    freq_hz: Positive = Field(description="rolloff natural frequency ω_r/2π [Hz]")
    zeta: Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)] = Field(
        description="rolloff damping ratio ζ_r"
    )


class Controller(_Section):
    """Loopshaping controller settings (Eqs. 29 and 32)."""

    inertia_mass: Positive | None = Field(
        None, description="M̂_c, inertia compensation [kg]; defaults to cylinder.M_c"
    )
    rolloff: list[Rolloff] = Field(
        default_factory=lambda: [Rolloff(freq_hz=100.0, zeta=0.5), Rolloff(freq_hz=120.0, zeta=0.3)]
    )
    lead_W: Positive = Field(180.0, description="lead (s+W)/W of Eq. 32 [rad/s]")
    filter_model_cutoff_hz: Positive = Field(
        23.5, description="filter-model cut-off of the 'filter-cutoff' compensation [Hz]"
    )


class Inline(_Section):
    """The in-line axis: a second drive of the cross-flow drive's type on a slide of its own,
    carrying the same cylinder, beams and load cells (docs/reference-rig.md, "The in-line
    axis"). What is not given here is the cross-flow axis's."""

    M0: Mass = Field(
        description="in-line slide mass, what the in-line drive moves besides the structure [kg]"
    )
    B0: Damping = Field(description="in-line slide damping [N s/m]")
    K0: Annotated[float, Ranged(0.0, 1e12)] = Field(description="in-line support spring [N/m]")
    backlash: Annotated[float, Ranged(0.0, 0.05)] = Field(1.0e-3, description="in-line drive backlash [m]")


class RigLimits(_Section):
    """What the rig itself can do, as LinuxCNC keeps a joint's limits in the machine's INI
    file: an experiment's `[supervisor]` may tighten each one and never exceed it, and takes
    it where it names none (docs/config.md, "The rig's limits")."""

    soft_travel_m: Annotated[float, Ranged(1e-3, 10.0)] = Field(
        0.24, description="where a controlled stop begins unless an experiment asks for less [m]"
    )
    hard_travel_m: Annotated[float, Ranged(1e-3, 10.0)] = Field(
        0.30, description="the slide's end stops, |y| from the centre [m]"
    )
    velocity_m_s: Annotated[float, Ranged(1e-3, 20.0)] = Field(
        1.5, description="the drive's velocity limit [m/s]"
    )
    accel_m_s2: Annotated[float, Ranged(1e-2, 1e3)] = Field(
        30.0, description="the drive's acceleration limit, within which a controlled stop brakes [m/s²]"
    )
    emergency_decel_m_s2: Annotated[float, Ranged(1e-2, 1e4)] = Field(
        60.0, description="the hardest braking the drive and the structure stand [m/s²]"
    )
    following_error_m: Annotated[float, Ranged(1e-5, 1.0)] = Field(
        0.015, description="largest |integrated command − measured position| while running [m]"
    )
    tank_length_m: Annotated[float, Ranged(0.1, 5000.0)] = Field(
        30.0, description="the tank's usable length for a tow [m]"
    )
    inline_soft_travel_m: Annotated[float, Ranged(1e-3, 10.0)] = Field(
        0.09, description="in-line soft travel [m]"
    )
    inline_hard_travel_m: Annotated[float, Ranged(1e-3, 10.0)] = Field(
        0.15, description="the in-line slide's end stops [m]"
    )
    inline_velocity_m_s: Annotated[float, Ranged(1e-3, 20.0)] = Field(
        1.5, description="the in-line drive's velocity limit [m/s]"
    )
    inline_accel_m_s2: Annotated[float, Ranged(1e-2, 1e3)] = Field(
        30.0, description="the in-line drive's acceleration limit [m/s²]"
    )
    inline_following_error_m: Annotated[float, Ranged(1e-5, 1.0)] = Field(
        0.015, description="the in-line axis's largest following error [m]"
    )

    @model_validator(mode="after")
    def _order(self) -> RigLimits:
        for soft, hard in (
            ("soft_travel_m", "hard_travel_m"),
            ("inline_soft_travel_m", "inline_hard_travel_m"),
        ):
            if getattr(self, hard) <= getattr(self, soft):
                raise ValueError(
                    f"limits.{hard}: {getattr(self, hard)} m must exceed "
                    f"limits.{soft} = {getattr(self, soft)} m"
                )
        if self.emergency_decel_m_s2 < self.accel_m_s2:
            raise ValueError(
                f"limits.emergency_decel_m_s2: {self.emergency_decel_m_s2} m/s² is below limits.accel_m_s2 = "
                f"{self.accel_m_s2} m/s²; allowed: >= accel_m_s2"
            )
        return self


def inline_rig(rig: Rig) -> Rig:
    """The rig as its in-line axis sees it: the same model with the in-line slide and drive."""
    if rig.inline is None:
        raise ConfigError(
            f"rig {rig.name!r} has no [inline] table: a two-axis experiment (structure.inline) needs "
            "the rig's in-line axis (M0, B0, K0, backlash; docs/reference-rig.md)"
        )
    x = rig.inline
    structure = rig.structure.model_copy(update={"M0": x.M0, "B0": x.B0, "K0": x.K0})
    drive = rig.drive.model_copy(update={"backlash": x.backlash})
    return rig.model_copy(update={"structure": structure, "drive": drive, "inline": None})


class Rig(_Section):
    """A complete rig: everything the model, the design and the twin need."""

    name: str = "rig"
    cylinder: Cylinder
    structure: Structure
    drive: Drive
    load_cells: LoadCells
    loop: Loop
    controller: Controller = Field(default_factory=Controller)
    backend: Backend = Field(default_factory=TwinBackend)
    inline: Inline | None = Field(None, description="the in-line axis, where the rig has one")
    limits: RigLimits = Field(default_factory=RigLimits)

    @property
    def inertia_mass(self) -> float:
        """M̂_c used by the controller."""
        m = self.controller.inertia_mass
        return self.cylinder.M_c if m is None else m

    @model_validator(mode="after")
    def _physically_consistent(self) -> Rig:
        nyq = self.loop.nyquist_hz
        problems: list[tuple[str, str]] = []
        for i, r in enumerate(self.controller.rolloff):
            if r.freq_hz >= nyq:
                problems.append(
                    (
                        f"controller.rolloff[{i}].freq_hz",
                        f"{r.freq_hz} Hz is at or above the Nyquist frequency; allowed: "
                        f"0 < freq_hz < {nyq:g} Hz (half of loop.control_rate_hz)",
                    )
                )
        if self.load_cells.filter_cutoff_hz >= nyq:
            problems.append(
                (
                    "load_cells.filter_cutoff_hz",
                    f"{self.load_cells.filter_cutoff_hz} Hz must lie below the Nyquist frequency {nyq:g} Hz",
                )
            )
        if self.controller.filter_model_cutoff_hz >= nyq:
            problems.append(
                (
                    "controller.filter_model_cutoff_hz",
                    f"must lie below the Nyquist frequency {nyq:g} Hz",
                )
            )
        if self.loop.log_rate_hz > self.loop.control_rate_hz:
            problems.append(
                (
                    "loop.log_rate_hz",
                    f"{self.loop.log_rate_hz} Hz exceeds loop.control_rate_hz "
                    f"{self.loop.control_rate_hz} Hz; allowed: 0 < log_rate_hz <= control rate",
                )
            )
        half = 0.5 * self.loop.period
        if self.loop.delay_samples > MAX_DELAY_SAMPLES:
            problems.append(
                (
                    "loop.delay_s",
                    f"{self.loop.delay_s} s is {self.loop.delay_samples} control periods at "
                    f"{self.loop.control_rate_hz:g} Hz; the sampled closed loop is analysed exactly, one "
                    f"state per period of delay, so allowed: at most {MAX_DELAY_SAMPLES} periods "
                    f"(delay_s <= {(MAX_DELAY_SAMPLES + 0.5) * self.loop.period:.4g} s at this rate)",
                )
            )
        if self.loop.delay_s < half - 1e-12:
            problems.append(
                (
                    "loop.delay_s",
                    f"{self.loop.delay_s} s is shorter than the zero-order hold's half period "
                    f"{half:g} s, which every sampled loop has; allowed: delay_s >= {half:g}",
                )
            )
        if self.structure.Mc1 > self.cylinder.M_c:
            problems.append(
                (
                    "structure.Mc1",
                    f"modal mass {self.structure.Mc1} kg exceeds the cylinder mass "
                    f"cylinder.M_c = {self.cylinder.M_c} kg; allowed: 0 < Mc1 <= M_c",
                )
            )
        if problems:
            raise ValueError("; ".join(f"{k}: {m}" for k, m in problems))
        return self


def _fields_at(model: type[BaseModel] | None, loc: tuple) -> list[str]:
    """The keys a table at `loc` inside `model` allows ([] where that is not a model's table)."""
    import types
    import typing

    for part in loc:
        if model is None:
            return []
        if isinstance(part, int):  # an item of a list of tables: the same model
            continue
        field = model.model_fields.get(str(part))
        if field is None:
            return []
        kinds = [field.annotation]
        while kinds:  # the first model inside Optional, a union or a list
            kind = kinds.pop(0)
            if isinstance(kind, type) and issubclass(kind, BaseModel):
                model = kind
                break
            if typing.get_origin(kind) in (typing.Union, types.UnionType, list, tuple, typing.Annotated):
                kinds = list(typing.get_args(kind)) + kinds
        else:
            model = None
    return list(model.model_fields) if model is not None else []


def unknown_key_hint(key: str, allowed: list[str]) -> str:
    """ "; did you mean zeta_c?" for a key close to an allowed one (difflib), and the allowed
    keys, for an unknown key's message."""
    import difflib

    last = key.rsplit(".", 1)[-1]
    close = difflib.get_close_matches(last, allowed, n=2, cutoff=0.6)
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    return f"{hint} allowed here: {', '.join(allowed)}" if allowed else hint


def _format_validation_error(source: str, err: ValidationError, model: type[BaseModel] | None = None) -> str:
    lines = [f"{source}: invalid configuration"]
    for e in err.errors():
        key = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "missing":
            lines.append(f"  {key}: missing; this key is required")
        elif e["type"] == "extra_forbidden":
            hint = unknown_key_hint(key, _fields_at(model, tuple(e["loc"][:-1])))
            lines.append(f"  {key}: unknown key{hint} (docs/config.md)")
        elif key:
            got = e.get("input")
            got_txt = "" if isinstance(got, dict | list) else f" (got {got!r})"
            lines.append(f"  {key}: {msg}{got_txt}")
        else:
            lines.extend(f"  {part}" for part in msg.split("; "))
    return "\n".join(lines)


def rig_from_dict(data: dict[str, Any], source: str = "<rig>") -> Rig:
    """Validate a parsed TOML table as a rig, raising ConfigError with every problem named."""
    try:
        return Rig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_validation_error(source, err, Rig)) from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is a `ConfigError` that says where."""
    p = Path(path)
    text = str(path)
    if "\0" in text:
        raise ConfigError(f"{text!r}: a path cannot hold a NUL character")
    if any(len(part.encode("utf-8", "surrogateescape")) > 255 for part in p.parts):
        raise ConfigError(f"{text[:80]!r}…: a name in this path is longer than 255 bytes")
    if not p.is_file():
        from vivrig.shipped import did_you_mean

        raise ConfigError(f"{p}: no such file{did_you_mean(p)}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{p}: not valid TOML: {err}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a UTF-8 text file") from None


def load_rig(path: str | Path) -> Rig:
    """Read and validate a rig TOML file."""
    return rig_from_dict(read_toml(path), source=str(path))


def reference_rig_path() -> Path:
    """The built-in VCTA reference rig shipped with the package."""
    from vivrig.shipped import example

    return example("vcta/rig.toml")


def reference_rig() -> Rig:
    """The built-in VCTA reference rig (docs/reference-rig.md), loaded and checked."""
    return load_rig(reference_rig_path())
