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
from vivrig.runtime.channels import PHASES

# the run's phases (the `state` channel) that mean it is being stopped or was
STOPPING = {3: "stopping", 4: "e-stopped", 6: "faulted"}
# channels whose values are levels with names, drawn by the page as named steps
LEVELS: dict[str, tuple[str, ...]] = {"state": PHASES}

# Memory that does not grow with the run: every sample of the last RECENT_S run seconds (the
# page's 10 s and 60 s windows, the sink's 120 s analysis), and before that each channel's
# minimum and maximum per HISTORY_BIN_S, from which the whole-run view is drawn with every
# peak kept. A 30-minute soak grew the server's RSS by 45 % when every sample was kept.
RECENT_S = 300.0
HISTORY_BIN_S = 0.5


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
    record: str = ""  # the run record's path, shown by the page after the end

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._blocks: list[np.ndarray] = []
        self._data = np.zeros((0, max(len(self.channels), 1)))
        self._n = 0
        self._history = _History()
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
            self._data, self._n, self._history = np.zeros((0, len(channels))), 0, _History()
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
        """Every sample of the last `RECENT_S` run seconds or more (a view: samples × channels;
        the whole run while it is shorter). When the buffer is full, the samples older than
        `RECENT_S` go into the history, and only a buffer that holds no older ones doubles, so a
        run of hours costs the memory of its last few minutes."""
        with self._lock:
            if self._blocks:
                add = sum(len(b) for b in self._blocks)
                if self._n + add > len(self._data):
                    self._compact()
                if self._n + add > len(self._data):
                    grown = np.empty((max(2 * len(self._data), self._n + add, 4096), self._data.shape[1]))
                    grown[: self._n] = self._data[: self._n]
                    self._data = grown
                for b in self._blocks:
                    self._data[self._n : self._n + len(b)] = b
                    self._n += len(b)
                self._blocks.clear()
            return self._data[: self._n]

    @property
    def samples(self) -> int:
        """Samples the run has given, the summarised ones included."""
        return self._history.samples + self._n + sum(len(b) for b in self._blocks)

    def _compact(self) -> None:
        """Move the samples older than `RECENT_S` before the newest into the history, keeping
        the buffer's size (called with the lock held, when the buffer is full)."""
        if "t" not in self.channels or self._n == 0:
            return
        t = self._data[: self._n, self.channels.index("t")]
        cut = int(np.searchsorted(t, t[-1] - RECENT_S, "left"))
        if cut == 0:
            return
        self._history.add(t[:cut], self._data[:cut], self._fe(self._data[:cut]))
        self._data[: self._n - cut] = self._data[cut : self._n]
        self._n -= cut

    def _fe(self, d: np.ndarray) -> float:
        """The largest |y_cmd − y| in `d`, or 0 without those channels."""
        if not ({"y", "y_cmd"} <= set(self.channels)) or not len(d):
            return 0.0
        return float(np.max(np.abs(d[:, self.channels.index("y_cmd")] - d[:, self.channels.index("y")])))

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
        old = self._history
        if old.samples and t0 < old.t_end:  # the window reaches back into the summarised run
            mins, maxs = old.merge(centres, t0, t1, mins, maxs)
        latest = {c: float(d[-1, i]) for i, c in enumerate(self.channels)} if len(t) else {}
        following = None
        if len(t) and {"y", "y_cmd"} <= set(self.channels):  # the drive's: command less position
            err = d[:, self.channels.index("y_cmd")] - d[:, self.channels.index("y")]
            inside = (t >= t0) & (t <= t1)
            worst = float(np.max(np.abs(err[inside]))) if inside.any() else 0.0
            if old.samples and t0 < old.t_end:
                worst = max(worst, old.fe_max)
            following = {"now": float(err[-1]), "max_abs_window": worst}
        header = {
            "title": self.title, "channels": self.channels, "units": self.units, "limits": self.limits,
            "levels": {c: list(LEVELS[c]) for c in self.channels if c in LEVELS}, "record": self.record,
            "t_run": t_end, "window": [t0, t1], "bins": len(centres), "latest": latest,
            "trips": [{"t": tr.t, "phase": tr.phase} for tr in self.trips],
            "verdict": self.verdict, "reason": self.reason, "dropped_samples": self.dropped_samples,
            "samples": self.samples, "start_wall": self.start_wall, "steady": self.steady,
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


class _History:
    """A run's older samples as each channel's minimum and maximum per `HISTORY_BIN_S` of run
    time: what the whole-run view needs to draw every peak, at a fixed cost per run second."""

    def __init__(self) -> None:
        self.t: list[np.ndarray] = []  # bin centres [s], per added chunk
        self.lo: list[np.ndarray] = []
        self.hi: list[np.ndarray] = []
        self.samples = 0
        self.t_end = 0.0
        self.fe_max = 0.0

    def add(self, t: np.ndarray, d: np.ndarray, fe_max: float) -> None:
        k = np.floor(t / HISTORY_BIN_S).astype(np.int64)
        starts = np.flatnonzero(np.r_[True, np.diff(k) != 0])
        self.t.append((k[starts] + 0.5) * HISTORY_BIN_S)
        self.lo.append(np.minimum.reduceat(d, starts, axis=0))
        self.hi.append(np.maximum.reduceat(d, starts, axis=0))
        self.samples += len(t)
        self.t_end = float(t[-1])
        self.fe_max = max(self.fe_max, fe_max)

    def merge(self, centres: np.ndarray, t0: float, t1: float, mins: np.ndarray, maxs: np.ndarray):
        """`mins` and `maxs` (display bins × channels over [t0, t1]) widened by the history's
        bins that fall in each display bin."""
        tc, lo, hi = np.concatenate(self.t), np.concatenate(self.lo), np.concatenate(self.hi)
        inside = (tc >= t0) & (tc <= t1)
        if not inside.any():
            return mins, maxs
        bins = len(centres)
        which = np.minimum(((tc[inside] - t0) / (t1 - t0) * bins).astype(np.int64), bins - 1)
        mins, maxs = mins.copy(), maxs.copy()
        old_lo, old_hi = np.full_like(mins, np.nan), np.full_like(maxs, np.nan)
        np.fmin.at(old_lo, which, lo[inside])
        np.fmax.at(old_hi, which, hi[inside])
        return np.fmin(mins, old_lo), np.fmax(maxs, old_hi)
