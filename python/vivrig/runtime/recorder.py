"""The HDF5 run record (docs/run-format.md), written as the run goes.

The file is opened in SWMR mode: after every appended block the datasets are flushed, so a
reader can follow the run live, and a run killed or tripped mid-way leaves a valid file
holding everything up to the last flush (a fraction of a second).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vivrig import __version__
from vivrig.errors import ConfigError

# every dataset's unit and long name, as the record states them (docs/run-format.md's table is
# checked against this one by the tests)
CHANNEL_INFO = {
    "t": ("s", "time since the start of the run"),
    "y": ("m", "measured position (encoder)"),
    "y_cmd": ("m", "commanded position, the integrated velocity command"),
    "v_cmd": ("m/s", "velocity command after the supervisor"),
    "lift_a": ("N", "load cell at end a, after amplifier and A/D"),
    "lift_b": ("N", "load cell at end b, after amplifier and A/D"),
    "lift": ("N", "total measured lift, lift_a + lift_b (fluid force plus inertia)"),
    "drag": ("N", "in-line force"),
    "f_ext": ("N", "software force, unfiltered"),
    "f_ext_filtered": ("N", "software force after the amplifier's filter model"),
    "u": ("m/s", "carriage speed"),
}
TRUTH_INFO = {
    "y": ("m", "true bracket position"),
    "y_c": ("m", "true cylinder position at mid-span"),
    "fluid_lift": ("N", "true fluid cross-flow force (the wake's, potential added mass excluded)"),
    "fluid_drag": ("N", "true fluid in-line force"),
}
CHANNELS = tuple(CHANNEL_INFO)
TRUTH = tuple(TRUTH_INFO)
# Each channel is the Rust log record's field of the same name (vivrig._core.LOG_FIELDS), but
# `lift`, the sum of the two cells; each truth dataset is the field with the suffix `_true`.


def _series(group: h5py.Group, info: dict[str, tuple[str, str]]) -> dict[str, h5py.Dataset]:
    """Growing float64 datasets with a Fletcher32 checksum per chunk (checked on every read),
    each stating its unit and long name; where the group holds `t`, it is the dimension scale
    of the others, so netCDF readers (xarray with h5netcdf) index them by time."""
    out = {}
    for name, (unit, long_name) in info.items():
        d = group.create_dataset(
            name, shape=(0,), maxshape=(None,), chunks=(4096,), dtype="f8", fletcher32=True
        )
        d.attrs["units"] = unit
        d.attrs["long_name"] = long_name
        out[name] = d
    if "t" in out:
        out["t"].make_scale("t")
        for name, d in out.items():
            if name != "t":
                d.dims[0].attach_scale(out["t"])
    return out


MAX_NAME_BYTES = 255


def guard_output(out: str | Path, inputs: list[str | Path], *, force: bool = False) -> None:
    """Refuse an output path that would lose data or cannot be written, before a run starts:
    one of the run's own inputs (always), a file that is not a vivrig record (unless `force`),
    a directory, a path under a file, a name the file system cannot hold."""
    from vivrig.analysis.record import is_run_record

    p = Path(out)
    text = str(out)
    if "\0" in text:
        raise ConfigError(f"--out {text!r}: a path cannot hold a NUL character")
    long = [part for part in p.parts if len(part.encode("utf-8", "surrogateescape")) > MAX_NAME_BYTES]
    if long:
        raise ConfigError(f"--out: the name {long[0][:40]!r}… is longer than {MAX_NAME_BYTES} bytes")
    target = p.resolve()
    for i in inputs:
        if target == Path(i).resolve():
            raise ConfigError(f"--out {p}: that is this run's own input {i}; choose another file")
    if p.is_dir():
        raise ConfigError(f"--out {p}: is a directory; give a file name such as {p / 'run.h5'}")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"--out {p}: {parent} is a file, not a directory")
            break
    if p.exists() and not force and not is_run_record(p):
        raise ConfigError(
            f"--out {p}: exists and is not a vivrig run record; refusing to overwrite it "
            "(--force to replace it anyway)"
        )
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"--out {p}: cannot create {p.parent} ({err.strerror})") from None
    if not os.access(p.parent, os.W_OK):
        raise ConfigError(f"--out {p}: {p.parent} is not writable")


class RunRecorder:
    def __init__(
        self,
        path: str | Path,
        attrs: dict[str, Any],
        log_fields: list[str],
        truth: bool = True,
        provenance: dict[str, str] | None = None,
    ):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.f = h5py.File(self.path, "w", libver="latest")
        except OSError as err:
            raise ConfigError(f"{self.path}: cannot be written ({err})") from None
        self.col = {name: i for i, name in enumerate(log_fields)}
        self.ds = _series(self.f.create_group("channels"), CHANNEL_INFO)
        self.truth = _series(self.f.create_group("truth"), TRUTH_INFO) if truth else {}
        for k, v in attrs.items():
            self.f.attrs[k] = v
        # the constants as typed attributes too, for tools that read no JSON
        gc = self.f.create_group("constants")
        for k, v in json.loads(attrs.get("constants", "{}")).items():
            if v is not None:
                gc.attrs[k] = v
        gp = self.f.create_group("provenance")
        for k, v in (provenance or {}).items():
            gp.attrs[k] = v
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
        """Seal the record: the sample count, then the verdict, last, so that a record with a
        final verdict is one whose every dataset was written to its end."""
        # attributes cannot change in SWMR write mode: reopen without it to finalize
        self.f.close()
        with h5py.File(self.path, "r+", libver="latest") as f:
            f.attrs["n_samples"] = self.n
            f.attrs["abort_reason"] = abort_reason
            f.attrs["timing"] = json.dumps(timing)
            f.flush()
            f.attrs["verdict"] = verdict

    def close(self) -> None:
        if self.f.id.valid:
            self.f.close()
