"""The HDF5 run record (docs/run-format.md), written as the run goes.

The file is opened in SWMR mode: after every appended block the datasets are flushed, so a
reader can follow the run live, and a run killed or tripped mid-way leaves a valid file
holding everything up to the last flush (a fraction of a second).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vivrig import __version__

CHANNELS = (
    "t",
    "y",
    "y_cmd",
    "v_cmd",
    "lift_a",
    "lift_b",
    "lift",
    "drag",
    "f_ext",
    "f_ext_filtered",
    "u",
)
TRUTH = ("y", "y_c", "fluid_lift", "fluid_drag")
# Each channel is the Rust log record's field of the same name (vivrig._core.LOG_FIELDS), but
# `lift`, the sum of the two cells; each truth dataset is the field with the suffix `_true`.


class RunRecorder:
    def __init__(self, path: str | Path, attrs: dict[str, Any], log_fields: list[str], truth: bool = True):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.f = h5py.File(self.path, "w", libver="latest")
        self.col = {name: i for i, name in enumerate(log_fields)}
        g = self.f.create_group("channels")
        self.ds = {
            n: g.create_dataset(n, shape=(0,), maxshape=(None,), chunks=(4096,), dtype="f8") for n in CHANNELS
        }
        self.truth = {}
        if truth:
            gt = self.f.create_group("truth")
            self.truth = {
                n: gt.create_dataset(n, shape=(0,), maxshape=(None,), chunks=(4096,), dtype="f8")
                for n in TRUTH
            }
        for k, v in attrs.items():
            self.f.attrs[k] = v
        self.f.attrs["software_version"] = __version__
        self.f.attrs["verdict"] = "running"
        self.f.attrs["abort_reason"] = ""
        self.f.attrs["timing"] = "{}"
        self.f.swmr_mode = True
        self.n = 0

    def append(self, block: np.ndarray) -> None:
        k = block.shape[0]
        if k == 0:
            return
        cols = {n: block[:, self.col[n]] for n in CHANNELS if n != "lift"}
        cols["lift"] = cols["lift_a"] + cols["lift_b"]
        for n, d in self.ds.items():
            d.resize((self.n + k,))
            d[self.n :] = cols[n]
            d.flush()
        for n, d in self.truth.items():
            d.resize((self.n + k,))
            d[self.n :] = block[:, self.col[f"{n}_true"]]
            d.flush()
        self.n += k

    def finish(self, verdict: str, abort_reason: str, timing: dict[str, Any]) -> None:
        # attributes cannot change in SWMR write mode: reopen without it to finalize
        self.f.close()
        with h5py.File(self.path, "r+", libver="latest") as f:
            f.attrs["verdict"] = verdict
            f.attrs["abort_reason"] = abort_reason
            f.attrs["timing"] = json.dumps(timing)

    def close(self) -> None:
        if self.f.id.valid:
            self.f.close()
