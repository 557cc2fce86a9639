"""Run a campaign's jobs: skip what is complete, batch the rest, catalogue each as it lands."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

from vivrig.analysis.record import record_complete
from vivrig.campaign.catalog import Catalog
from vivrig.campaign.executors import Executor, SerialExecutor
from vivrig.campaign.jobs import Job, run_batch
from vivrig.errors import ConfigError, VivrigError
from vivrig.provenance import provenance
from vivrig.runtime import interrupts

CATALOG = "catalog.sqlite"
LOCK = ".campaign.lock"


@contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold the campaign folder for one `campaign run` at a time: a second one on the same
    folder is refused at once, naming the process that holds it."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    fh = (out / LOCK).open("a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "another process"
        fh.close()
        raise ConfigError(
            f"{out}: another `vivrig campaign run` is using this campaign folder (pid {holder}); "
            "wait for it to finish, or give another --out"
        ) from None
    fh.seek(0)
    fh.truncate()
    fh.write(str(os.getpid()))
    fh.flush()
    try:
        yield
    finally:
        fh.close()


def _adopt_rows(cat: Catalog, runs_dir: Path) -> None:
    """Catalogue the rows workers left for runs that finished after the last catalog commit
    (a campaign killed while a batch was still running)."""
    for f in sorted(runs_dir.glob("*.row.json")):
        try:
            row = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # a row file is written atomically; an unreadable one is not ours
        prev = cat.get(row.get("hash", ""))
        if prev is None or (prev["status"] != "done" and row.get("status") == "done"):
            cat.record(row)


def _batches(items: list, workers: int, batch: int | None) -> list[list]:
    """Batches of about four per worker, so that tasks are neither too small (each task's
    scheduling and import cost is ~10–100 ms against ~0.1–0.5 s per run) nor too few to balance."""
    if not items:
        return []
    size = batch or max(1, round(len(items) / (4 * max(workers, 1))))
    return [items[i : i + size] for i in range(0, len(items), size)]


def run_jobs(
    jobs: list[Job],
    out_dir: str | Path,
    executor: Executor | None = None,
    *,
    batch: int | None = None,
    progress: Callable[[int, int, dict[str, Any]], None] | None = None,
    inputs: dict[str, str | Path] | None = None,
) -> list[dict[str, Any]]:
    """Execute every job not already complete; return all rows (in job order). `inputs` (the
    campaign file, by role) go into the catalog's provenance with the experiment."""
    if batch is not None and batch < 1:
        raise ConfigError(f"--batch {batch}: allowed 1 or more runs per task")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(
            f"--out {out}: is a file, not a campaign folder; give a folder, e.g. {out.with_suffix('')}"
        )
    files = {**(inputs or {}), **({"experiment": jobs[0].experiment} if jobs else {})}
    interrupts.clear()
    with folder_lock(out), interrupts.remembered():
        return _run_locked(jobs, out, executor or SerialExecutor(), batch, progress, provenance(files))


PLAN = "plan.json"


def _write_plan(out: Path, keyed: list[tuple[Job, str | None, str]]) -> None:
    """Every run this campaign means to have, by hash and name, for a watcher to count what
    is left (`vivrig monitor DIR`); written atomically before any run starts."""
    plan = [{"hash": k or "invalid-" + j.name, "name": j.name} for j, k, _ in keyed]
    tmp = out / f".{PLAN}.tmp"
    tmp.write_text(json.dumps({"runs": plan, "started_at": time.time()}))
    os.replace(tmp, out / PLAN)


def _run_locked(jobs, out: Path, ex: Executor, batch, progress, prov) -> list[dict[str, Any]]:
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    keyed = key_jobs(jobs)
    _write_plan(out, keyed)
    with Catalog(out / CATALOG) as cat:
        cat.add_provenance(prov)
        _adopt_rows(cat, runs_dir)
        rows = execute_keyed(keyed, cat, runs_dir, ex, batch, progress)
    return rows


def key_jobs(jobs: list[Job]) -> list[tuple[Job, str | None, str]]:
    """Each job with its hash, or None and why its configuration is broken."""
    keyed: list[tuple[Job, str | None, str]] = []
    for j in jobs:
        try:
            keyed.append((j, j.config_hash(), ""))
        except VivrigError as err:  # a broken run config: recorded, the others go on
            keyed.append((j, None, " ".join(str(err).split())))
    return keyed


def execute_keyed(
    keyed: list[tuple[Job, str | None, str]],
    cat: Catalog,
    runs_dir: Path,
    ex: Executor,
    batch: int | None,
    progress: Callable[[int, int, dict[str, Any]], None] | None,
) -> list[dict[str, Any]]:
    """Run every keyed job not already complete in `cat`, catalogue each row as it lands, and
    return one row per job in job order (`not-run` for what a stop signal kept from starting)."""
    rows: dict[str, dict[str, Any]] = {}
    todo = []
    for j, key, why in keyed:
        if key is None:
            key = "invalid-" + j.name
            row = {
                "hash": key,
                "name": j.name,
                "sets": j.labels(),
                "status": "failed",
                "reason": why,
                "path": "",
                "summary": {},
            }
            cat.record(row)
            rows[key] = row
            continue
        prev = cat.get(key)
        kept = record_complete(runs_dir.parent / prev["path"]) if prev and j.keep_record else True
        if prev and prev["status"] == "done" and kept:
            rows[key] = prev | {"skipped": True}
            continue
        # anything else runs (again): a record without its row, from a crash between the two, too
        todo.append((j.to_dict(), key))
    total, done = len(todo), 0

    def landed(result: list[dict[str, Any]]) -> None:
        nonlocal done
        for row in result:
            cat.record(row)
            rows[row["hash"]] = row
            done += 1
            if progress:
                progress(done, total, row)

    ex.map(partial(run_batch, runs_dir=str(runs_dir)), _batches(todo, ex.workers, batch), landed)
    order = [k if k is not None else "invalid-" + j.name for j, k, _ in keyed]
    stopped_by = interrupts.name_of(0)
    # a run a stop signal kept from starting: not catalogued, so a resume runs it
    never = {
        "status": "not-run",
        "reason": f"the campaign was interrupted by {stopped_by} first",
        "summary": {},
    }
    return [
        rows.get(k) or {"hash": k, "name": j.name, **never} for (j, _, _), k in zip(keyed, order, strict=True)
    ]
