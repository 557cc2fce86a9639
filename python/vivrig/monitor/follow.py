"""Follow a run record as it is written (SWMR) and feed what it gains to a `RunStore`.

The follower opens the file for each poll and closes it again, without a file lock, so the
writer is never kept from sealing its record: a reader only reads, and a poll that meets the
writer mid-change is retried at the next one.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import h5py
import numpy as np

from vivrig.monitor.store import RunStore

FINAL = {"valid", "invalid", "aborted"}


class RecordFollower(threading.Thread):
    """Poll `path` every `poll_s` seconds until its verdict is final (or `stop()`)."""

    def __init__(self, path: str | Path, store: RunStore, poll_s: float = 0.1):
        super().__init__(name="vivrig-follow", daemon=True)
        self.path, self.store, self.poll_s = Path(path), store, poll_s
        self.have = 0
        self.names: list[str] = []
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
                self.store.finish(verdict, str(f.attrs.get("abort_reason", "")))
                return True
        return False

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
        self.store.start(names, units, f"record {self.path.name} ({f.attrs.get('mode', '?')})")

    @staticmethod
    def _path(name: str) -> str:
        return name if "/" in name else f"channels/{name}"


def follow(path: str | Path, store: RunStore, timeout_s: float = 30.0) -> RecordFollower:
    """Start following `path`, waiting up to `timeout_s` for it to appear."""
    deadline = time.time() + timeout_s
    while not Path(path).exists() and time.time() < deadline:
        time.sleep(0.1)
    follower = RecordFollower(path, store)
    follower.start()
    return follower
