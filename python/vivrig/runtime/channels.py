"""The core's channel table (`crates/vivrig-core/src/channels.rs`, `vivrig._core.CHANNELS`):
each logged channel's name, group, unit and description, in the order of a drained block's
columns. The recorder, the sinks and the docs' run-format table all read it from here."""

from __future__ import annotations

from dataclasses import dataclass

from vivrig import _core


@dataclass(frozen=True)
class Channel:
    name: str
    group: str  # "channels" (what the rig measures) or "truth" (what only the twin knows)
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


def column(key: str) -> int:
    """The column of a channel in a drained block, by its record path (`channels/lift`)."""
    return BY_KEY[key].column


def recorded(axes: int = 1, truth: bool = True) -> tuple[Channel, ...]:
    """The channels a run with `axes` moving axes records."""
    return tuple(c for c in CHANNELS if (c.axis is None or c.axis < axes) and (truth or c.group != "truth"))
