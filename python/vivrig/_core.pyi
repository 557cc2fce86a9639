"""Type stub of the compiled module `vivrig._core` (crates/vivrig-py/src/lib.rs). The
documents that cross are typed by `vivrig._core_types`, generated from the core's own schemas;
`python -m mypy.stubtest vivrig._core` holds this stub to the module."""

from typing import Any, Literal, final

import numpy as np
from numpy.typing import NDArray

from vivrig._core_types import (
    BusScan,
    ChannelRow,
    CommissionConfig,
    CommissionReport,
    EmulatorConfig,
    EmulatorStats,
    LatencyReport,
    LiveTiming,
    OutcomeRecord,
    RunConfig,
    StructureConfig,
)

__version__: str
__all__ = [
    "CHANNELS",
    "PHASES",
    "BusEmulator",
    "Runner",
    "__version__",
    "bus_commission",
    "bus_scan",
    "latency_test",
    "linear_structure_sections",
    "require_stable",
    "schemas",
    "sosfilt",
    "stop_distance",
    "structure_forces",
]  # fmt: skip
# The one channel table, in the order of a drained block's columns.
CHANNELS: list[ChannelRow]
# The run's phases by code, as the `state` channel logs them.
PHASES: list[str]

@final
class Runner:
    """One run, from its configuration to its outcome (`vivrig_core::runner::Runner`). Raises
    ValueError naming the field of a configuration the core refuses."""

    def __new__(cls, config: RunConfig) -> Runner: ...
    def start(self) -> None: ...
    def drain(self, max_records: int) -> NDArray[np.float64]: ...
    def request_stop(self) -> None: ...
    def request_estop(self) -> None: ...
    def phase(self) -> str: ...
    @property
    def clock(self) -> Literal["simulated", "realtime"]: ...
    @property
    def backend(self) -> Literal["twin", "rig_free", "ethercat"]: ...
    def is_done(self) -> bool: ...
    def live(self) -> LiveTiming: ...
    def outcome(self) -> OutcomeRecord: ...

@final
class BusEmulator:
    """The rig's emulated EtherCAT SubDevices (a CiA 402 drive, an analog terminal) serving on
    one interface from construction, with the twin of `config` as their load; events print as
    JSON lines."""

    def __new__(cls, iface: str, config: EmulatorConfig) -> BusEmulator: ...
    def stop(self) -> None: ...
    def is_done(self) -> bool: ...
    def join(self) -> EmulatorStats: ...

def sosfilt(sos: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]: ...
def require_stable(sos: NDArray[np.float64]) -> None: ...
def bus_scan(iface: str) -> BusScan: ...
def bus_commission(config: CommissionConfig) -> CommissionReport: ...
def latency_test(period: float, duration: float, priority: int) -> LatencyReport: ...
def stop_distance(v: float, decel: float, lag: float, period: float) -> float: ...
def linear_structure_sections(
    mass: float, damping: float, stiffness: float, period: float, prewarp: float
) -> NDArray[np.float64]: ...
def structure_forces(
    structure: StructureConfig, y: NDArray[np.float64], v: NDArray[np.float64]
) -> tuple[list[float], list[float], list[float], list[float]]: ...

# The JSON Schema of every document that crosses, by its type's name.
def schemas() -> dict[str, dict[str, Any]]: ...
