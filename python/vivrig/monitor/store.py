"""What the monitor knows of a run: its samples as they arrive, its phase and trips, and how
to ask it to stop. Written by one feeding thread (a run's sink or a record follower), read by
the server's thread; a lock guards the hand-over, never the control loop."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vivrig.monitor.envelope import envelope

# the run's phases (the `state` channel) that mean it is being stopped or was
STOPPING = {3: "stopping", 4: "e-stopped", 6: "faulted"}


@dataclass
class Trip:
    """The run entering a stop (the supervisor's or a requested one), as the monitor saw it."""

    t: float  # run time [s]
    phase: str


@dataclass
class RunStore:
    """A run's samples and state for the monitor."""

    channels: list[str] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)
    title: str = ""
    limits: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._blocks: list[np.ndarray] = []
        self._data = np.zeros((0, max(len(self.channels), 1)))
        self._n = 0
        self.trips: list[Trip] = []
        self.verdict = ""
        self.reason = ""
        self.dropped_samples = 0
        self.version = 0  # grows with every change a client should see
        self._stop: Callable[[], None] | None = None
        self._phase = 0
        # wall-clock time of the run's t = 0, estimated as the earliest (arrival − t) over the
        # samples: in real time a sample is made at start + t and reaches us a drain later
        self.start_wall = float("inf")
        self.server_stats: dict[str, int] = {}
        self.steady: dict[str, Any] = {}  # the per-cycle analysis of the run so far (MonitorSink)
        self.timing: Callable[[], dict[str, float]] | None = None  # the loop's, as it accumulates

    def start(self, channels: list[str], units: dict[str, str], title: str) -> None:
        with self._lock:
            self.channels, self.units, self.title = list(channels), dict(units), title
            self._data, self._n = np.zeros((0, len(channels))), 0
            self.version += 1

    def append(self, block: np.ndarray) -> None:
        now = time.time()
        with self._lock:
            self._blocks.append(np.asarray(block, dtype=float))
            if "t" in self.channels and len(block):
                self.start_wall = min(self.start_wall, now - float(block[-1, self.channels.index("t")]))
            if "state" in self.channels:
                states = block[:, self.channels.index("state")].astype(int)
                ts = block[:, self.channels.index("t")]
                for i in np.flatnonzero(np.r_[states[0] != self._phase, np.diff(states) != 0]):
                    if int(states[i]) in STOPPING and self._phase not in STOPPING:
                        self.trips.append(Trip(float(ts[i]), STOPPING[int(states[i])]))
                    self._phase = int(states[i])
            self.version += 1

    def behind(self, samples: int) -> None:
        with self._lock:
            self.dropped_samples += samples
            self.version += 1

    def finish(self, verdict: str, reason: str) -> None:
        with self._lock:
            self.verdict, self.reason = verdict, reason
            self.version += 1

    def data(self) -> np.ndarray:
        """Every sample so far (a view: samples × channels). The buffer doubles when full, so a
        run of hours is copied a few times in all, not at every frame."""
        with self._lock:
            if self._blocks:
                add = sum(len(b) for b in self._blocks)
                if self._n + add > len(self._data):
                    grown = np.empty((max(2 * len(self._data), self._n + add, 4096), self._data.shape[1]))
                    grown[: self._n] = self._data[: self._n]
                    self._data = grown
                for b in self._blocks:
                    self._data[self._n : self._n + len(b)] = b
                    self._n += len(b)
                self._blocks.clear()
            return self._data[: self._n]

    def frame(self, window_s: float, bins: int) -> tuple[dict[str, Any], np.ndarray]:
        """The header and the envelope (centres, then min and max per channel) of the last
        `window_s` seconds of the run (0: the whole run) at `bins` points."""
        d = self.data()
        ti = self.channels.index("t") if "t" in self.channels else 0
        t = d[:, ti]
        t_end = float(t[-1]) if len(t) else 0.0
        t0 = max(0.0, t_end - window_s) if window_s > 0 else 0.0
        t1 = max(t_end, t0 + 1e-9)
        centres, mins, maxs = envelope(t, d, t0, t1, bins)
        latest = {c: float(d[-1, i]) for i, c in enumerate(self.channels)} if len(t) else {}
        following = None
        if len(t) and {"y", "y_cmd"} <= set(self.channels):  # the drive's: command less position
            err = d[:, self.channels.index("y_cmd")] - d[:, self.channels.index("y")]
            inside = (t >= t0) & (t <= t1)
            following = {"now": float(err[-1]), "max_abs_window": float(np.max(np.abs(err[inside])))}
        header = {
            "title": self.title, "channels": self.channels, "units": self.units, "limits": self.limits,
            "t_run": t_end, "window": [t0, t1], "bins": len(centres), "latest": latest,
            "trips": [{"t": tr.t, "phase": tr.phase} for tr in self.trips],
            "verdict": self.verdict, "reason": self.reason, "dropped_samples": self.dropped_samples,
            "samples": len(t), "start_wall": self.start_wall, "steady": self.steady,
            "following_error": following, "timing": self.timing() if self.timing else {},
            **self.server_stats,
        }  # fmt: skip
        # float32 on the wire: 7 significant figures, half the bytes of 20 Hz frames to every client
        payload = np.concatenate([centres, mins.T.ravel(), maxs.T.ravel()]).astype("<f4")
        return header, payload

    def attach_stop(self, stop: Callable[[], None]) -> None:
        self._stop = stop

    def request_stop(self) -> bool:
        """Ask the run for the supervisor's controlled stop; False if there is no run to stop."""
        if self._stop is None or self.verdict:
            return False
        self._stop()
        return True
