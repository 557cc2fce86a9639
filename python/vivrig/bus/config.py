"""The rig file's `[backend]` table: the in-process twin (the default), or a rig on an
EtherCAT bus, with what the bus must hold and how its counts and volts become SI units
(docs/bus.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from vivrig.errors import ConfigError
from vivrig.runtime.channels import SENSORS, SensorName

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _B(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TwinBackend(_B):
    """The digital twin in this process."""

    kind: Literal["twin"] = "twin"


# each CoE type a start-up SDO may have, and its range
SDO_TYPES = {
    "u8": (0, 2**8 - 1),
    "i8": (-(2**7), 2**7 - 1),
    "u16": (0, 2**16 - 1),
    "i16": (-(2**15), 2**15 - 1),
    "u32": (0, 2**32 - 1),
    "i32": (-(2**31), 2**31 - 1),
}


class StartupSdo(_B):
    """One object written at start-up in PRE-OP, after the mapping, and read back, as every
    commercial MainDevice allows (a current limit, a filter setting)."""

    index: Annotated[int, Field(ge=0x1000, le=0xFFFF)]
    sub: Annotated[int, Field(ge=0, le=255)] = 0
    type: Literal["u8", "i8", "u16", "i16", "u32", "i32"]
    value: int

    @model_validator(mode="after")
    def _fits(self) -> StartupSdo:
        lo, hi = SDO_TYPES[self.type]
        if not lo <= self.value <= hi:
            raise ValueError(
                f"startup {self.index:#06x}:{self.sub}: value {self.value} does not fit {self.type}; "
                f"allowed {lo} to {hi}"
            )
        return self


class SubDevice(_B):
    """One SubDevice the rig needs: its position on the bus (0 next to the MainDevice), the
    identity its SII must show (stated, or from its ESI file), and the SDOs written to it at
    start-up."""

    position: Annotated[int, Field(ge=0, le=7)]
    vendor: Annotated[int, Field(ge=0, lt=2**32)] | None = None
    product: Annotated[int, Field(ge=0, lt=2**32)] | None = None
    esi: str | None = Field(
        None, description="the device's ESI file, relative to the rig file: its identity (and PDOs)"
    )
    startup: tuple[StartupSdo, ...] = ()

    @model_validator(mode="after")
    def _identity(self) -> SubDevice:
        if self.esi is None and (self.vendor is None or self.product is None):
            raise ValueError("give vendor and product, or esi (the device's ESI file) for the identity")
        return self

    def identity(self, rig_dir: Path, role: str) -> tuple[int, int]:
        """Vendor and product codes: as stated, else from the ESI file; where both are there
        they must agree."""
        if self.esi is None:
            assert self.vendor is not None and self.product is not None
            return self.vendor, self.product
        from vivrig.bus.esi import read_esi

        esi = read_esi(rig_dir / self.esi, self.product)
        if self.vendor is not None and self.vendor != esi.vendor:
            raise ConfigError(
                f"backend.{role}.vendor = {self.vendor:#010x}, but its ESI ({esi.source}) says "
                f"{esi.vendor:#010x}"
            )
        return esi.vendor, esi.product


# the emulated devices' identities (crates/vivrig-emulator/src/devices.rs)
EMULATED_VENDOR = 0x0F1D
EMULATED_DRIVE = 0x0402_0009
EMULATED_FIXED_PDO_DRIVE = 0x0402_0109
EMULATED_ANALOG = 0x0031_0004


class Homing(_B):
    """CiA 402 homing before a run (mode 6), unless the drive shows itself homed in this power
    cycle already."""

    method: Annotated[int, Field(ge=-128, le=127)] = Field(
        37,
        description="homing method (0x6098): 35 or 37 take the position where the slide stands as the home",
    )
    position_m: float = Field(
        0.0,
        description="what the position reads at the home (0x607C): where the slide stands for 35 or 37 [m]",
    )


class EthercatBackend(_B):
    """A CiA 402 drive in mode 9 (CSV) or 8 (CSP) and a 4-channel ±10 V input terminal on one
    EtherCAT bus."""

    kind: Literal["ethercat"]
    interface: str = Field(min_length=1, description="network interface of the bus")
    drive: SubDevice = SubDevice(position=0, vendor=EMULATED_VENDOR, product=EMULATED_DRIVE)
    analog: SubDevice = SubDevice(position=1, vendor=EMULATED_VENDOR, product=EMULATED_ANALOG)
    counts_per_m: Positive | None = Field(
        None, description="drive position units per metre of slide travel; or state lead_m_per_rev"
    )
    lead_m_per_rev: Positive | None = Field(
        None,
        description="slide travel per revolution of the drive's output shaft (screw lead, pulley "
        "circumference) [m]: the position scale is then read from the drive's feed constant (0x6092)",
    )
    velocity_counts_per_m_s: Positive | None = Field(
        None,
        description="drive velocity units per m/s (0x60FF, 0x606C, 0x607F; its deceleration 0x6085 in "
        "these per second); default the position scale per second, a drive whose velocity unit is a "
        "position unit per s",
    )
    encoder: Literal["absolute", "incremental"] = Field(
        "absolute",
        description="incremental: the drive's position reads 0 wherever it powered on; a homing is required",
    )
    homing: Homing | None = Field(None, description="the homing before a run, where the drive needs one")
    mode: Literal["csv", "csp"] = Field(
        "csv",
        description="csv: the loop's velocity command is the target (mode 9); csp: it is integrated "
        "into the target position (mode 8)",
    )
    channels: tuple[SensorName, SensorName, SensorName, SensorName] = Field(
        ("lift_a", "lift_b", "drag", "u"), description="the sensor channel each input carries, in order"
    )
    volts_per_unit: tuple[float, float, float, float] = Field(
        description="each input's sensitivity, in order: V/N for forces, V/(m/s) for the carriage"
    )
    max_velocity_m_s: Positive = Field(1.5, description="the drive's velocity limit (0x607F)")
    quick_stop_decel_m_s2: Positive = Field(
        60.0, description="the drive's quick-stop deceleration (0x6085), >= the supervisor's emergency_decel"
    )
    watchdog_s: Annotated[float, Field(ge=1e-4, le=6.5)] = Field(
        0.1, description="sync-manager watchdog: the drive stops when process data stop this long"
    )
    wkc_limit: Annotated[int, Field(ge=1, le=1000)] = Field(
        3, description="trip after this many consecutive cycles with a wrong working counter or no frame"
    )
    frame_timeout_s: Annotated[float, Field(gt=0, le=0.1)] = 0.002
    following_window_m: Positive = Field(
        0.005, description="largest |position commanded loop.delay_s ago − measured position|"
    )
    distributed_clocks: bool = Field(
        True,
        description="run SYNC0 at the control period on every SubDevice that offers distributed clocks",
    )
    exchange: Literal["async", "lockstep"] = Field(
        "async",
        description="async: the loop never waits for its frame; lockstep: each tick waits for it "
        "(rehearsals on an emulated drive, which then cycles on frames)",
    )

    @property
    def velocity_scale(self) -> float | None:
        """The drive's velocity units per m/s: as stated, else its position units per second;
        None where both come from the drive's factor group at start-up."""
        return self.velocity_counts_per_m_s if self.velocity_counts_per_m_s is not None else self.counts_per_m

    @model_validator(mode="after")
    def _channels(self) -> EthercatBackend:
        roles = list(self.channels)
        if sorted(roles) != sorted(set(roles)) or not {"lift_a", "lift_b"} <= set(roles):
            raise ValueError(
                f"backend.channels {roles}: each channel once, lift_a and lift_b required; "
                f"allowed: {', '.join(c for c in SENSORS if c not in ('y', 'x'))}"
            )
        if any(v == 0 for v in self.volts_per_unit):
            raise ValueError("backend.volts_per_unit: every sensitivity must be non-zero")
        if (self.counts_per_m is None) == (self.lead_m_per_rev is None):
            raise ValueError(
                "backend.counts_per_m, backend.lead_m_per_rev: state one of them: counts_per_m (the "
                "drive's position units per metre), or lead_m_per_rev (the slide's travel per output-"
                "shaft revolution [m], with the scale read from the drive's feed constant 0x6092)"
            )
        if self.drive.position == self.analog.position:
            raise ValueError("backend.drive.position and backend.analog.position must differ")
        if self.encoder == "incremental" and self.homing is None:
            raise ValueError(
                "backend.homing: an incremental encoder reads 0 wherever the drive powered on, so the "
                "travel limits mean nothing unhomed; set homing, e.g. { method = 37, position_m = 0.0 } "
                "with the slide placed by hand"
            )
        return self


Backend = Annotated[TwinBackend | EthercatBackend, Field(discriminator="kind")]
