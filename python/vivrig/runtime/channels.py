"""The core's channel table (`crates/vivrig-core/src/channels.rs`, `vivrig._core.CHANNELS`):
each logged channel's name, group, source, unit and description, in the order of a drained
block's columns. The recorder, the sinks, the analysis, a lab's CSV mapping, the monitor's page
and the docs' run-format table all read it from here; nothing else lists channels."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from vivrig import _core


@dataclass(frozen=True)
class Channel:
    name: str
    group: str  # "channels" (what the rig measures) or "truth" (what only the twin knows)
    source: str  # "sensor" (the hardware reads it), "loop" (the loop computes it) or "truth"
    unit: str
    axis: int | None  # the axis a channel belongs to; None for channels of every run
    compress: bool  # whether its values compress (the core's table says why)
    description: str
    column: int  # its column in a drained block

    @property
    def key(self) -> str:
        """The channel's path in a run record, e.g. channels/y or truth/y."""
        return f"{self.group}/{self.name}"


CHANNELS: tuple[Channel, ...] = tuple(Channel(column=i, **c) for i, c in enumerate(_core.CHANNELS))
BY_KEY = {c.key: c for c in CHANNELS}
PHASES: tuple[str, ...] = tuple(_core.PHASES)
# what a fault acts on and an analog input carries: the sensor channels, by their table names
SENSORS: tuple[str, ...] = tuple(c.name for c in CHANNELS if c.source == "sensor")

if TYPE_CHECKING:
    SensorName = str
else:
    SensorName = Literal[SENSORS]


def column(key: str) -> int:
    """The column of a channel in a drained block, by its record path (`channels/lift`)."""
    return BY_KEY[key].column


def recorded(axes: int = 1, truth: bool = True) -> tuple[Channel, ...]:
    """The channels a run with `axes` moving axes records."""
    return tuple(c for c in CHANNELS if (c.axis is None or c.axis < axes) and (truth or c.group != "truth"))


def markdown_table() -> str:
    """The table as docs/run-format.md shows it (a test holds the page to it)."""
    rows = ["| record path | unit | written by | description |", "|---|---|---|---|"]
    for c in CHANNELS:
        axis = " (two-axis runs)" if c.axis == 1 else ""
        rows.append(f"| `{c.key}` | {c.unit} | {c.source} | {c.description}{axis} |")
    return "\n".join(rows)
