"""The run's sink that feeds the monitor: on its own thread with a bounded queue (a
`LiveSink`), so a slow page can never slow the loop or the record."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from vivrig.monitor.store import RunStore
from vivrig.runtime.channels import Channel
from vivrig.runtime.sinks import LiveSink


class MonitorSink(LiveSink):
    """Hands a run's samples to a `RunStore`; the store learns how to stop the run."""

    def __init__(self, store: RunStore, title: str = "", max_blocks: int = 64):
        super().__init__(max_blocks)
        self.store, self.title = store, title

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None:
        names = [c.key.split("/", 1)[1] if c.key.startswith("channels/") else c.key for c in channels]
        self.columns = [c.column for c in channels]  # a drained block holds every channel of the table
        self.store.start(names, {n: c.unit for n, c in zip(names, channels, strict=True)}, self.title)
        super().open(channels, attrs)

    def attach_stop(self, stop: Callable[[], None]) -> None:
        self.store.attach_stop(stop)

    def consume(self, block: np.ndarray) -> None:
        self.store.append(block[:, self.columns])

    def behind(self, samples: int) -> None:
        super().behind(samples)
        self.store.behind(samples)

    def finished(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        super().finished(verdict, reason, outcome)
        self.store.finish(verdict, reason)
