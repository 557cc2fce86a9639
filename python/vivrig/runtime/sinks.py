"""Where a run's samples go as they are drained from the loop: any number of sinks.

The drain hands every block to each sink. A *recording* sink (the HDF5 record) is written in
the drain itself and never drops a sample; the loop never waits for it either (the ring
between them absorbs a slow disk, and a ring overflow is counted and makes the run invalid).
A *live* sink (a monitor, a plot) gets blocks through a bounded queue served by its own
thread: when it falls behind, the newest blocks it cannot take are dropped for it alone,
counted, and it is told how many (`behind`); nothing it does can slow the drain or the loop.
"""

from __future__ import annotations

import queue
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from vivrig.errors import DataError
from vivrig.runtime.channels import Channel

if TYPE_CHECKING:
    from vivrig.runtime.recorder import RunRecorder


class Sink(Protocol):
    """What a sink implements. `live` sinks are served through a queue (module docs)."""

    live: bool

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None: ...

    def write(self, block: np.ndarray) -> None: ...

    def close(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None: ...


class RecordSink:
    """The HDF5 run record (docs/run-format.md)."""

    live = False

    def __init__(self, path: str | Path, provenance: dict[str, str] | None = None):
        self.path = Path(path)
        self.provenance = provenance
        self.rec: RunRecorder | None = None
        # why the record stopped taking samples (a full disk), if it did; the run stops with it
        self.failed: str | None = None
        self._stop: Callable[[], None] | None = None

    def attach_stop(self, stop: Callable[[], None]) -> None:
        """A record that cannot be written on asks the supervisor to stop the run."""
        self._stop = stop

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None:
        from vivrig.runtime.recorder import RunRecorder

        self.rec = RunRecorder(self.path, attrs, channels, provenance=self.provenance)

    def write(self, block: np.ndarray) -> None:
        from vivrig.runtime.recorder import RecordFull

        assert self.rec is not None, "opened before it is written"
        if self.failed is not None:
            return
        try:
            self.rec.append(block)
        except RecordFull as err:
            self.failed = str(err)
            if self._stop is not None:
                self._stop()

    def close(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        assert self.rec is not None, "opened before it is closed"
        try:
            self.rec.finish(verdict, reason, outcome, flush=self.failed is None)
        except (OSError, RuntimeError) as err:
            raise DataError(
                f"{self.path}: the record could not be sealed ({err}); `vivrig repair {self.path}` keeps "
                "every block written"
            ) from None

    def abort(self) -> None:
        if self.rec is not None:
            self.rec.close()


class ArraySink:
    """Every sample in memory, for a notebook or an analysis that needs no file:
    `sink[key]` is the channel's array by its record path (`channels/y`, `truth/y_c`)."""

    live = False

    def __init__(self) -> None:
        self.blocks: list[np.ndarray] = []
        self.channels: tuple[Channel, ...] = ()
        self.outcome: dict[str, Any] = {}

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None:
        self.channels, self.attrs = channels, attrs

    def write(self, block: np.ndarray) -> None:
        self.blocks.append(block)

    def close(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        self.verdict, self.reason, self.outcome = verdict, reason, outcome

    @property
    def data(self) -> np.ndarray:
        return np.vstack(self.blocks) if self.blocks else np.zeros((0, len(self.channels)))

    def record(self, source: str = "<run in memory>"):
        """The run as an analysis record, as `load_record` would read it from its file."""
        from vivrig.analysis.record import record_in_memory

        data = self.data
        channels = {c.key: data[:, c.column] for c in self.channels}
        return record_in_memory(channels, {**self.attrs, "verdict": self.verdict}, source)

    def __getitem__(self, key: str) -> np.ndarray:
        for c in self.channels:
            if c.key == key:
                return self.data[:, c.column]
        raise KeyError(f"{key}: no such channel; allowed: {', '.join(c.key for c in self.channels)}")


class LiveSink(ABC):
    """Base for a sink fed through a bounded queue on its own thread (module docs). A
    subclass implements `consume(block)` and may override `behind(n)`, told each time blocks
    were dropped for it."""

    live = True

    def __init__(self, max_blocks: int = 16):
        self.q: queue.Queue = queue.Queue(maxsize=max_blocks)
        self.dropped_blocks = 0
        self.dropped_samples = 0
        self._lost_since_told = 0
        self.told_samples = 0
        self.error: Exception | None = None
        self._thread: threading.Thread | None = None

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None:
        self.channels = channels
        self._thread = threading.Thread(target=self._serve, name=f"{type(self).__name__}", daemon=True)
        self._thread.start()

    def write(self, block: np.ndarray) -> None:
        """Called by the drain: never blocks."""
        try:
            self.q.put_nowait(block)
        except queue.Full:
            self.dropped_blocks += 1
            self.dropped_samples += block.shape[0]
            self._lost_since_told += block.shape[0]

    def _serve(self) -> None:
        # a consumer that fails stops consuming but keeps emptying its queue, so that neither
        # the drain nor the end of the run ever waits on it; the error is kept for the caller
        while (block := self.q.get()) is not None:
            if self.error is not None:
                continue
            try:
                if self._lost_since_told:
                    lost, self._lost_since_told = self._lost_since_told, 0
                    self.behind(lost)
                self.consume(block)
            except Exception as err:  # a live view must never end a run
                self.error = err

    @abstractmethod
    def consume(self, block: np.ndarray) -> None:
        """Take one block (samples × channels), on this sink's own thread."""

    def behind(self, samples: int) -> None:
        """Told that `samples` samples were dropped for this sink since it was last told (a
        subclass may show it; by default it is counted in `told_samples`)."""
        self.told_samples += samples

    def close(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        self.q.put(None)  # may wait for the consumer: the loop is over by now
        if self._thread is not None:
            self._thread.join()
        self.finished(verdict, reason, outcome)

    def finished(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        """Called once the run is over, after the last block was consumed (by default the
        verdict is kept on the sink)."""
        self.verdict, self.reason = verdict, reason
