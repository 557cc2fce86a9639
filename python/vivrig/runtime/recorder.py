"""The HDF5 run record (docs/run-format.md), written as the run goes.

The file is opened in SWMR mode: after every appended block the datasets are flushed, so a
reader can follow the run live, and a run killed or tripped mid-way leaves a valid file
holding everything up to the last flush (a fraction of a second).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from vivrig import __version__
from vivrig.errors import ConfigError, VivrigError
from vivrig.runtime.channels import Channel

# Chunked, each chunk written once: the recorder keeps the samples of a chunk not yet full
# and writes whole chunks as they fill (a partial chunk written and then extended would be
# compressed again at every extension). A channel the core's channel table marks (a clock, a
# code, signals that are often zero or constant) is stored with byte shuffle and deflate
# (gzip) level 1, filters every HDF5 build has; the others are stored plain (the table says
# why). Every chunk carries a Fletcher32 checksum.
CHUNK_SAMPLES = 16384  # 41 s at 400 Hz
COMPRESSED = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
# a partial chunk waits at most this long in memory (wall time) before it is written: what a
# killed writer can lose, beside at most one chunk of a simulated run between two drains
MAX_UNWRITTEN_S = 1.0


def _series(group: h5py.Group, channels: tuple[Channel, ...]) -> dict[str, h5py.Dataset]:
    """Growing float64 datasets, each stating its unit and long name; where the group holds
    `t`, it is the dimension scale of the others, so netCDF readers (xarray with h5netcdf)
    index them by time."""
    out = {}
    for c in channels:
        filters = COMPRESSED if c.compress else {}
        d = group.create_dataset(
            c.name, shape=(0,), maxshape=(None,), chunks=(CHUNK_SAMPLES,), dtype="f8", fletcher32=True,
            **filters,
        )  # fmt: skip
        d.attrs["units"] = c.unit
        d.attrs["long_name"] = c.description
        out[c.name] = d
    if "t" in out:
        out["t"].make_scale("t")
        for name, d in out.items():
            if name != "t":
                d.dims[0].attach_scale(out["t"])
    return out


MAX_NAME_BYTES = 255


def guard_output(
    out: str | Path,
    inputs: list[str | Path],
    *,
    force: bool = False,
    option: str = "--out",
    replaceable: Callable[[Path], bool] | None = None,
) -> None:
    """The one guard every file a command writes goes through, before anything is written:
    never one of the command's own inputs, never an existing file that is not one of ours
    (`replaceable`; a vivrig run record unless told otherwise) without `force`, never a
    directory, a path under a file or a name the file system cannot hold. `option` names the
    path in the message as the user gave it."""
    from vivrig.analysis.record import is_run_record

    ours = replaceable or is_run_record
    p = Path(out)
    text = str(out)
    if "\0" in text:
        raise ConfigError(f"{option} {text!r}: a path cannot hold a NUL character")
    long = [part for part in p.parts if len(part.encode("utf-8", "surrogateescape")) > MAX_NAME_BYTES]
    if long:
        raise ConfigError(f"{option}: the name {long[0][:40]!r}… is longer than {MAX_NAME_BYTES} bytes")
    try:
        target = p.resolve()
    except OSError as err:
        raise ConfigError(f"{option} {p}: {err.strerror}") from None
    for i in inputs:
        if target == Path(i).resolve():
            raise ConfigError(f"{option} {p}: that is this command's own input {i}; choose another file")
    if p.is_dir():
        raise ConfigError(
            f"{option} {p}: is a directory; give a file name such as {p / ('run' + (p.suffix or '.h5'))}"
        )
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"{option} {p}: {parent} is a file, not a directory")
            break
    if p.exists() and not force and not ours(p):
        raise ConfigError(
            f"{option} {p}: exists and is not a file vivrig wrote; refusing to overwrite it "
            "(--force to replace it anyway)"
        )
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{option} {p}: cannot create {p.parent} ({err.strerror})") from None
    if not os.access(p.parent, os.W_OK):
        raise ConfigError(f"{option} {p}: {p.parent} is not writable")


# kept free on the record's disk for sealing it (sample count, verdict, timing, metadata)
RESERVE_BYTES = 1 << 20


class RecordFull(VivrigError):
    """The record's disk cannot take the next block: nothing more is written, and the record
    keeps every block written so far."""


def keep_record(record: Path, folder: Path | None) -> Path:
    """A record moved out of a temporary folder into `folder` (made if need be), so that it
    outlives the series that wrote it; where `folder` is None it stays where it is."""
    if folder is None:
        return record
    folder.mkdir(parents=True, exist_ok=True)
    return Path(shutil.move(str(record), folder / record.name))


def record_bytes(n_samples: int, n_columns: int) -> int:
    """Bytes a record of `n_samples` needs at most: every column as float64 before compression
    (compression takes a free-vibration record to about half: 25.8 against 52.5 MB per 1 000 s)."""
    return n_samples * n_columns * 8


def check_free_space(out: str | Path, n_samples: int, n_columns: int) -> None:
    """Refuse a run whose record cannot fit on its disk before it starts, with the numbers."""
    p = Path(out)
    need = record_bytes(n_samples, n_columns) + RESERVE_BYTES
    free = shutil.disk_usage(p.parent if p.parent.exists() else Path.cwd()).free
    if free < need:
        raise ConfigError(
            f"--out {p}: the record needs up to {need / 1e6:.3g} MB ({n_samples} samples × {n_columns} "
            f"channels × 8 B before compression, and {RESERVE_BYTES / 1e6:.3g} MB to seal it), but its disk "
            f"has {free / 1e6:.3g} MB free; free some space, write elsewhere, or shorten duration_s"
        )


class RunRecorder:
    def __init__(
        self,
        path: str | Path,
        attrs: dict[str, Any],
        channels: tuple[Channel, ...],
        provenance: dict[str, str] | None = None,
    ):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            # a chunk cache of two chunks per dataset: the one being filled stays cached between
            # flushes, and memory stays bounded. HDF5 2.0's default kept every chunk written, up
            # to its much larger cache per dataset: +110 MB over a 30-minute real-time run
            self.f = h5py.File(self.path, "w", libver="latest", rdcc_nbytes=2 * CHUNK_SAMPLES * 8)
        except OSError as err:
            raise ConfigError(f"{self.path}: cannot be written ({err})") from None
        self.columns: list[tuple[h5py.Dataset, int]] = []
        for group in dict.fromkeys(c.group for c in channels):
            mine = tuple(c for c in channels if c.group == group)
            ds = _series(self.f.create_group(group), mine)
            self.columns += [(ds[c.name], c.column) for c in mine]
        self._t = next(i for i, (d, _) in enumerate(self.columns) if d.name == "/channels/t")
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
        self.n = 0  # samples received
        self.written = 0  # samples in the file
        # the chunk being filled, a row per dataset; `start` is where its unwritten part begins
        self.buf = np.empty((len(self.columns), CHUNK_SAMPLES))
        self.fill = self.start = 0
        self.last_write = time.monotonic()

    def append(self, block: np.ndarray) -> None:
        """Take a drained block (samples × channels, any layout)."""
        i, k = 0, block.shape[0]
        while i < k:
            m = min(CHUNK_SAMPLES - self.fill, k - i)
            for row, (_, col) in enumerate(self.columns):
                self.buf[row, self.fill : self.fill + m] = block[i : i + m, col]
            self.fill += m
            self.n += m
            i += m
            if self.fill == CHUNK_SAMPLES:
                self._write()
        if self.fill > self.start and time.monotonic() - self.last_write > MAX_UNWRITTEN_S:
            self._write()

    def _write(self) -> None:
        """Write the chunk's unwritten samples, flushed (visible to SWMR readers, and on disk
        should the writer die); a full chunk starts the next."""
        lo, hi = self.written, self.written + self.fill - self.start
        free = shutil.disk_usage(self.path.parent).free
        need = record_bytes(hi - lo, len(self.columns)) + RESERVE_BYTES
        if free < need:  # before HDF5 meets a full disk, which leaves its file in a state it cannot close
            t_end = float(self.columns[self._t][0][lo - 1]) if lo else 0.0
            raise RecordFull(
                f"{self.path}: its disk has {free / 1e6:.3g} MB free, less than the next block's "
                f"{(need - RESERVE_BYTES) / 1e6:.3g} MB and the {RESERVE_BYTES / 1e6:.3g} MB kept to seal "
                f"it; the record keeps the {lo} samples written (t <= {t_end:.3f} s)"
            )
        # every dataset extended and written, then one flush: a reader sees them all grow
        # together, each as long as `t` (the dimension scale netCDF readers pad the others to);
        # only a writer killed inside the flush leaves them unequal, which `vivrig repair` cuts
        for row, (d, _) in enumerate(self.columns):
            d.resize((hi,))
            d[lo:hi] = self.buf[row, self.start : self.fill]
        self.f.flush()
        self.written = hi
        self.start = self.fill
        if self.fill == CHUNK_SAMPLES:
            self.fill = self.start = 0
        self.last_write = time.monotonic()

    def finish(self, verdict: str, abort_reason: str, timing: dict[str, Any], flush: bool = True) -> None:
        """Seal the record: the sample count, then the verdict, last, so that a record with a
        final verdict is one whose every dataset was written to its end. Without `flush` (its
        disk is full) the samples not yet written are left out and the count is what was."""
        if flush and self.fill > self.start:
            self._write()
        if not flush:
            self.n = self.written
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
