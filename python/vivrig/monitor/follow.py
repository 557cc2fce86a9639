"""Follow a run record as it is written (SWMR) and feed what it gains to a `RunStore`, with
the per-cycle analysis of the run so far, and at the seal the loop's timing the record keeps:
a finished record shows what its live run showed.

The follower opens the file for each poll and closes it again, without a file lock, so the
writer is never kept from sealing its record: a reader only reads, and a poll that meets the
writer mid-change is retried at the next one.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vivrig.monitor.sink import ANALYSIS_EVERY_S, steady_of
from vivrig.monitor.store import RunStore

FINAL = {"valid", "invalid", "aborted"}


class RecordFollower(threading.Thread):
    """Poll `path` every `poll_s` seconds until its verdict is final (or `stop()`)."""

    def __init__(self, path: str | Path, store: RunStore, poll_s: float = 0.1):
        super().__init__(name="vivrig-follow", daemon=True)
        self.path, self.store, self.poll_s = Path(path), store, poll_s
        self.have = 0
        self.names: list[str] = []
        self.attrs: dict[str, Any] = {}
        self._analysed_at = -float("inf")
        self._halt = threading.Event()

    def stop(self) -> None:
        self._halt.set()
        self.join(5.0)

    def run(self) -> None:
        while not self._halt.is_set():
            try:
                if self._poll():
                    return
            except (OSError, KeyError, ValueError):
                pass  # the writer is mid-change, or the file is not there yet: next poll
            self._halt.wait(self.poll_s)

    def _poll(self) -> bool:
        """Read what was added since the last poll; True once the record is sealed."""
        with h5py.File(self.path, "r", swmr=True, locking=False) as f:
            if not self.names:
                self._discover(f)
            verdict = str(f.attrs.get("verdict", ""))
            ds = [f[self._path(name)] for name in self.names]
            for d in ds:
                d.refresh()
            n = min(len(d) for d in ds)  # mid-flush, some may have grown before the others
            if n > self.have:
                cols = [np.asarray(d[self.have : n], dtype=float) for d in ds]
                self.store.append(np.column_stack(cols))
                self.have = n
            if verdict in FINAL:
                self.attrs = dict(f.attrs)
                timing = _live_timing(f.attrs.get("timing", ""))
                self.store.timing = lambda: timing
                self._analyse(force=True)
                self.store.finish(verdict, str(f.attrs.get("abort_reason", "")))
                return True
        self._analyse()
        return False

    def _analyse(self, force: bool = False) -> None:
        """The per-cycle analysis of what has been read, every `ANALYSIS_EVERY_S` (and at the seal)."""
        if not force and time.monotonic() - self._analysed_at < ANALYSIS_EVERY_S:
            return
        self._analysed_at = time.monotonic()
        if self.have:
            keys = [self._path(name) for name in self.names]
            self.store.steady = steady_of(self.store.data(), keys, self.attrs)

    def _discover(self, f: h5py.File) -> None:
        names, units = [], {}
        for group in ("channels", "truth"):
            if group not in f:
                continue
            for key, d in f[group].items():
                name = key if group == "channels" else f"{group}/{key}"
                names.append(name)
                units[name] = str(d.attrs.get("units", ""))
        names.sort(key=lambda n: n != "t")  # t first, as a run's sink gives it
        self.names = names
        self.attrs = dict(f.attrs)  # the constants the analysis needs are there from the start
        self.store.limits = _limits(str(f.attrs.get("config", "")))
        self.store.start(names, units, f"record {self.path.name} ({f.attrs.get('mode', '?')})")

    @staticmethod
    def _path(name: str) -> str:
        return name if "/" in name else f"channels/{name}"


# the page's limit lines, from the supervisor table the record's run was held to
LIMIT_KEYS = {
    "soft_travel": "soft_travel_m",
    "hard_travel": "hard_travel_m",
    "max_velocity": "max_velocity_m_s",
    "inline_soft_travel": "inline_soft_travel_m",
    "inline_hard_travel": "inline_hard_travel_m",
}


def _limits(config: str) -> dict[str, float]:
    """The travel and velocity limits a record's run was held to (its `config` attribute's
    experiment.supervisor, the rig's limits already in it), as the live page draws them; the
    in-line ones only for a two-axis run. Empty where the record does not say."""
    try:
        exp = json.loads(config).get("experiment", {}) if config else {}
    except (json.JSONDecodeError, AttributeError):
        return {}
    sup = exp.get("supervisor") or {}
    two_axis = (exp.get("structure") or {}).get("inline") is not None
    return {
        name: float(sup[key])
        for name, key in LIMIT_KEYS.items()
        if isinstance(sup.get(key), int | float) and (two_axis or not name.startswith("inline"))
    }


def _live_timing(text: str) -> dict[str, float]:
    """A sealed record's loop timing (its `timing` attribute) in the live run's terms
    (`LiveTiming`), for the page's timing line; empty where the record has none."""
    try:
        tm = json.loads(text) if text else {}
    except json.JSONDecodeError:
        return {}
    if not isinstance(tm, dict) or not tm.get("ticks"):
        return {}
    compute, late = tm.get("compute_s") or {}, tm.get("lateness_s") or {}
    live = {
        "ticks": tm["ticks"], "overruns": tm.get("overruns", 0),
        "missed_deadlines": tm.get("missed_deadlines", 0),
        "compute_p50_s": compute.get("p50", 0.0), "compute_p99_s": compute.get("p99", 0.0),
        "lateness_p99_s": late.get("p99", 0.0), "lateness_max_s": late.get("max", 0.0),
    }  # fmt: skip
    bus = tm.get("bus")
    if isinstance(bus, dict) and "frames" in bus:
        kept = bus.get("emergencies") or []
        last = f"{kept[-1]['code']} ({kept[-1]['meaning']})" if kept else None
        live |= {"bus_frames": bus["frames"], "bus_frames_lost": bus.get("frames_lost", 0),
                 "bus_wkc_errors": bus.get("wkc_errors", 0),
                 "bus_emergencies": bus.get("emergencies_seen", 0), "bus_last_emergency": last}  # fmt: skip
    return live


def follow(path: str | Path, store: RunStore, timeout_s: float = 30.0) -> RecordFollower:
    """Start following `path`, waiting up to `timeout_s` for it to appear."""
    deadline = time.time() + timeout_s
    while not Path(path).exists() and time.time() < deadline:
        time.sleep(0.1)
    follower = RecordFollower(path, store)
    follower.start()
    return follower
