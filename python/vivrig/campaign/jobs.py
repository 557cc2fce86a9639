"""One run of a campaign: what to execute, its identity, and the worker that executes it.

A job's identity is the hash of its complete resolved configuration (experiment, rig and the
twin's truth after every override), so two jobs that would run the same thing share a record
and a rerun recognises work already done whatever the matrix was called.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vivrig.analysis import Options, analyze, load_record
from vivrig.analysis.orbit import analyze_orbit
from vivrig.errors import DataError, VivrigError
from vivrig.runtime import interrupts
from vivrig.runtime.experiment import RunRequest, load_experiment
from vivrig.runtime.run import execute
from vivrig.runtime.sinks import ArraySink


@dataclass(frozen=True)
class Job:
    """A run of `experiment` with `sets` (the campaign file's `key=value` text) and then
    `updates` (typed values, as a procedure gives them) applied."""

    name: str
    experiment: str
    sets: tuple[str, ...]
    analysis: dict[str, Any] = field(default_factory=dict)  # vivrig.analysis.Options fields
    updates: tuple[tuple[str, Any], ...] = ()
    # False: run and analyse in memory and keep only the catalog row (the demo's water series,
    # 0.6 GB of records otherwise); the row is the result, and a resume does not rerun it
    keep_record: bool = True

    def request(self) -> RunRequest:
        return load_experiment(self.experiment, list(self.sets), dict(self.updates))

    def resolved(self) -> dict[str, Any]:
        return self.request().resolved

    def labels(self) -> list[str]:
        """What the catalog says was set, `key=value` each (its `sets` column)."""
        return [*self.sets, *(f"{k}={v}" for k, v in self.updates)]

    def config_hash(self) -> str:
        blob = json.dumps({"config": self.resolved(), "analysis": self.analysis}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _row(job: Job, key: str, path: Path) -> dict[str, Any]:
    # the record's path relative to the campaign folder, so the folder can move
    rel = str(Path(path.parent.name) / path.name) if job.keep_record else ""
    return {"hash": key, "name": job.name, "sets": job.labels(), "path": rel, "summary": {}}


def row_file(runs_dir: Path, key: str) -> Path:
    """Where a worker leaves a run's row the moment it is done, before its batch returns."""
    return runs_dir / f"{key}.row.json"


def _leave_row(runs_dir: Path, row: dict[str, Any]) -> None:
    tmp = runs_dir / f".{row['hash']}.row.tmp"
    tmp.write_text(json.dumps(row, default=str))
    os.replace(tmp, row_file(runs_dir, row["hash"]))  # atomic: a reader never sees half a row


def run_job(job: Job, key: str, runs_dir: Path) -> dict[str, Any]:
    """Execute and analyse one job. Never raises: a failure is a row with its reason, so that
    one broken run does not stop a campaign."""
    path = runs_dir / f"{key}.h5"
    row = _row(job, key, path)
    t0 = time.perf_counter()
    try:
        memory = ArraySink()
        # the campaign owns runs/: whatever a killed run left there is replaced
        res = execute(job.request(), path if job.keep_record else None, sinks=[memory], force=True)
        row.update(verdict=res.verdict, reason=res.abort_reason)
        if res.interrupted is not None:  # stopped under its supervisor; a resume runs it again
            row["status"] = "interrupted"
        elif res.verdict == "aborted":
            row["status"] = "aborted"
        else:
            rec = load_record(path) if job.keep_record else memory.record(str(path))
            a = analyze(rec, Options(**job.analysis))
            row["summary"] = {k: [v[0], v[1]] for k, v in a.summary.items()}
            row["summary"]["n_cycles"] = [a.n_cycles, 0.0]
            if rec.x is not None:  # a two-axis run: its orbit over the steady window
                o = analyze_orbit(rec, *a.steady_window_s)
                for k, v in (("A_x_D", o.A_x_D), ("x_mean_D", o.x_mean_D),
                             ("f_x_over_f_y", o.frequency_ratio), ("theta_deg", o.phase_deg)):  # fmt: skip
                    row["summary"][k] = [v, 0.0]
            row["status"] = "done"
    except DataError as err:  # ran, but nothing steady to analyse: the record stays, with why
        row.update(status="no-steady-motion", reason=str(err).splitlines()[0])
    except VivrigError as err:
        row.update(status="failed", reason=" ".join(str(err).split()))
    except Exception as err:  # a bug must not cost the rest of the campaign; keep where it was
        tb = traceback.extract_tb(err.__traceback__)[-1]
        row.update(
            status="failed", reason=f"{type(err).__name__}: {err} ({Path(tb.filename).name}:{tb.lineno})"
        )
    row["wall_s"] = time.perf_counter() - t0
    _leave_row(runs_dir, row)
    return row


def run_batch(batch: list[tuple[dict[str, Any], str]], runs_dir: str) -> list[dict[str, Any]]:
    """Worker entry point: a batch of (job as dict, hash); plain data in and out, so any
    executor (a process pool, Dask) can ship it."""
    out = Path(runs_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for jd, key in batch:
        if interrupts.count():  # this worker was asked to stop: the rest of its batch waits
            break
        updates = tuple((k, v) for k, v in jd.get("updates", ()))
        job = Job(
            jd["name"], jd["experiment"], tuple(jd["sets"]), dict(jd.get("analysis", {})), updates,
            jd.get("keep_record", True),
        )  # fmt: skip
        rows.append(run_job(job, key, out))
    return rows
