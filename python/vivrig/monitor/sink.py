"""The run's sink that feeds the monitor: on its own thread with a bounded queue (a
`LiveSink`), so a slow page can never slow the loop or the record."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from vivrig.monitor.store import RunStore
from vivrig.runtime.channels import Channel
from vivrig.runtime.sinks import LiveSink

ANALYSIS_EVERY_S = 2.0  # wall seconds between the per-cycle analyses of the run so far
ANALYSIS_SPAN_S = 120.0  # run seconds analysed: the latest, so an hour's run costs what a tow does


def steady_of(data: np.ndarray, keys: list[str], attrs: dict[str, Any]) -> dict[str, Any]:
    """The per-cycle analysis of a run so far (`data`: samples × the channels at record paths
    `keys`; its last `ANALYSIS_SPAN_S`): the last steady cycle's A/D and C_lv and the mean over
    the steady ones, or why there is none."""
    from vivrig.analysis import Options, analyze
    from vivrig.analysis.record import record_in_memory
    from vivrig.errors import DataError

    t = data[:, keys.index("channels/t")]
    data = data[t >= t[-1] - ANALYSIS_SPAN_S] if len(t) else data
    try:
        rec = record_in_memory({k: data[:, i] for i, k in enumerate(keys)}, attrs, "live run")
        a = analyze(rec, Options(skip_s=0.0))
    except (DataError, ValueError) as err:
        return {"cycles": 0, "why": str(err).splitlines()[0]}
    last = {k: float(a.cycles[k][-1]) for k in ("A_D", "C_lv") if len(a.cycles.get(k, ()))}
    mean = {k: a.summary[k][0] for k in ("A_D", "C_lv") if k in a.summary}
    return {"cycles": a.n_cycles, "last": last, "mean": mean}


class MonitorSink(LiveSink):
    """Hands a run's samples to a `RunStore`; the store learns how to stop the run. Every
    couple of seconds it also analyses the run so far (the paper's Eqs. 1–7, per cycle), on
    this sink's own thread, so the page can show A/D and C_lv once the motion is steady."""

    def __init__(self, store: RunStore, title: str = "", max_blocks: int = 64):
        super().__init__(max_blocks)
        self.store, self.title = store, title
        self._analysed_at = 0.0

    def open(self, channels: tuple[Channel, ...], attrs: dict[str, Any]) -> None:
        names = [c.key.split("/", 1)[1] if c.key.startswith("channels/") else c.key for c in channels]
        self.columns = [c.column for c in channels]  # a drained block holds every channel of the table
        self.keys = [c.key for c in channels]
        self.attrs = attrs
        self.store.start(names, {n: c.unit for n, c in zip(names, channels, strict=True)}, self.title)
        super().open(channels, attrs)

    def attach_stop(self, stop: Callable[[], None]) -> None:
        self.store.attach_stop(stop)

    def attach_timing(self, timing: Callable[[], dict[str, float]]) -> None:
        self.store.timing = timing

    def consume(self, block: np.ndarray) -> None:
        self.store.append(block[:, self.columns])
        if time.monotonic() - self._analysed_at > ANALYSIS_EVERY_S:
            self._analysed_at = time.monotonic()
            self.store.steady = self._steady()

    def _steady(self) -> dict[str, Any]:
        return steady_of(self.store.data(), self.keys, self.attrs)

    def behind(self, samples: int) -> None:
        super().behind(samples)
        self.store.behind(samples)

    def finished(self, verdict: str, reason: str, outcome: dict[str, Any]) -> None:
        super().finished(verdict, reason, outcome)
        self.store.steady = self._steady()  # the whole run's (last span's) analysis, once more
        self.store.finish(verdict, reason)
