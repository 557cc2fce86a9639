"""`vivrig repair RUN.h5`: seal a record its writer left open (killed, or out of power).

A killed writer leaves the file's superblock marked "open for write", so plain h5py, xarray
and MATLAB refuse it, and only an SWMR reader opens it. Repair reads what the writer flushed
(in SWMR mode, in a child process with a time limit: `bounded_read`), keeps the samples every
channel holds with `t` still increasing, and writes them as a sealed record with verdict
`aborted` and the reason, beside the original, which it keeps as `RUN.h5.unrepaired`. The
datasets keep their filters (checksums, compression), units and the `t` dimension scale.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vivrig.analysis.record import being_written, bounded_read, json_table, open_h5
from vivrig.errors import DataError


@dataclass(frozen=True)
class Repaired:
    """What `repair` did: the sealed record, where the original went, and the samples kept."""

    path: Path
    backup: Path
    kept: int  # samples in the sealed record
    found: int  # the longest channel the writer left
    t_end: float  # the last kept sample's time [s]


# the dimension-scale bookkeeping HDF5 keeps as attributes: made again, never copied
SCALE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")


def _read_all(path: Path) -> dict[str, Any]:
    """Every group's datasets (data, filters, attributes) and the file's and groups' attributes."""
    with open_h5(path) as f:
        out: dict[str, Any] = {"attrs": dict(f.attrs), "groups": {}}
        for gname, g in f.items():
            entry: dict[str, Any] = {"attrs": dict(g.attrs), "datasets": {}}
            for dname, d in g.items():
                entry["datasets"][dname] = {
                    "data": d[...],
                    "attrs": {k: v for k, v in d.attrs.items() if k not in SCALE_ATTRS},
                    "filters": {
                        "chunks": d.chunks,
                        "compression": d.compression,
                        "compression_opts": d.compression_opts,
                        "shuffle": d.shuffle,
                        "fletcher32": d.fletcher32,
                    },
                }  # fmt: skip
            out["groups"][gname] = entry
        return out


def complete_samples(t: np.ndarray, lengths: list[int]) -> int:
    """How many samples every channel holds with `t` increasing: a writer killed inside its
    flush may leave channels of unequal length, or a tail that reads as zeros."""
    n = min([len(t), *lengths])
    if n > 1:
        bad = np.flatnonzero(np.diff(t[:n]) <= 0)
        if len(bad):
            n = int(bad[0]) + 1
    return n


def repair(path: str | Path) -> Repaired:
    """Seal the record at `path` that its writer left open; refuse one that was sealed."""
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{p}: no such file")
    if not being_written(p):
        raise DataError(f"{p}: its writer closed it; nothing to repair (`vivrig info {p}` shows its verdict)")
    content = bounded_read(_read_all, p)
    groups = content["groups"]
    if "channels" not in groups or "t" not in groups["channels"]["datasets"]:
        raise DataError(f"{p}: no channels/t; not a vivrig run record")
    series = [d for g in groups.values() for d in g["datasets"].values() if d["data"].ndim == 1]
    t = groups["channels"]["datasets"]["t"]["data"]
    found = max(len(d["data"]) for d in series)
    n = complete_samples(t, [len(d["data"]) for d in series])
    tmp = p.with_name(f".{p.name}.repairing")
    _write(tmp, content, n, found)
    backup = p.with_name(p.name + ".unrepaired")
    os.replace(p, backup)
    os.replace(tmp, p)
    return Repaired(p, backup, n, found, float(t[n - 1]) if n else 0.0)


def _write(path: Path, content: dict[str, Any], n: int, found: int) -> None:
    import h5py

    with h5py.File(path, "w", libver="latest") as f:
        for gname, g in content["groups"].items():
            grp = f.create_group(gname)
            for k, v in g["attrs"].items():
                grp.attrs[k] = v
            made = {}
            for dname, d in g["datasets"].items():
                data = d["data"][:n] if d["data"].ndim == 1 else d["data"]
                fl = d["filters"]
                kw = {} if data.ndim != 1 else {"maxshape": (None,), "chunks": fl["chunks"] or None}
                ds = grp.create_dataset(
                    dname, data=data, compression=fl["compression"], compression_opts=fl["compression_opts"],
                    shuffle=fl["shuffle"], fletcher32=fl["fletcher32"], **kw,
                )  # fmt: skip
                for k, v in d["attrs"].items():
                    ds.attrs[k] = v
                made[dname] = ds
            if "t" in made:  # the dimension scale netCDF readers index the channels by
                made["t"].make_scale("t")
                for dname, ds in made.items():
                    if dname != "t" and ds.shape == made["t"].shape:
                        ds.dims[0].attach_scale(made["t"])
        for k, v in content["attrs"].items():
            f.attrs[k] = v
        try:
            timing = json_table(content["attrs"], "timing", str(path))
        except DataError:  # a repair keeps what it can: a damaged timing becomes an empty one
            timing = {}
        timing["repaired"] = {"kept_samples": n, "found_samples": found}
        f.attrs["timing"] = json.dumps(timing)
        f.attrs["n_samples"] = n
        f.attrs["abort_reason"] = (
            f"repaired: the writer stopped without sealing the record (killed, or out of power); "
            f"{n} complete samples kept of the {found} it left"
        )
        f.flush()
        f.attrs["verdict"] = "aborted"
