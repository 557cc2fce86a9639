"""Adaptive campaigns: the next runs chosen by a Gaussian-process model of the results so far.

Round 0 is a scrambled Sobol design of `initial` runs; every round after refits the model on
the catalog and picks `batch` runs for the goal (vivrig.campaign.learner). Run i is seeded i, so
a repeat of a point is a run of its own. The choices depend only on the seed and the results
already catalogued: a killed campaign, run again, walks the same rounds, finds their runs done
in the catalog and goes on from where it stopped.

The domain is checked against the rig's limits before anything runs: every corner of the box
is built as a run configuration, so an amplitude, frequency or speed the supervisor would refuse
is refused here, naming the corner (for forced motion, travel, velocity and acceleration grow
with amplitude and frequency, so the corners bound the box).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vivrig.campaign.adaptive_spec import REDUCED, AdaptiveSpec, to_key_value
from vivrig.campaign.catalog import Catalog
from vivrig.campaign.executors import Executor, SerialExecutor
from vivrig.campaign.jobs import Job
from vivrig.campaign.learner import (
    Domain,
    Proposal,
    accuracy,
    fit_classifier,
    fit_regressor,
    p_fail,
    propose,
)
from vivrig.campaign.runner import CATALOG, PLAN, _adopt_rows, execute_keyed, folder_lock, key_jobs
from vivrig.errors import ConfigError
from vivrig.provenance import provenance
from vivrig.runtime import interrupts
from vivrig.runtime.experiment import load_experiment

FAILED = ("aborted", "no-steady-motion", "failed")  # what the trip classifier learns as a failure


@dataclass
class Sample:
    """One run of the campaign: its place in the order, its point (SI, by parameter), its unit
    point and its catalog row."""

    index: int
    point: dict[str, float]
    unit: np.ndarray
    row: dict[str, Any]


@dataclass
class AdaptiveResult:
    """What an adaptive campaign did: every run in order, the picks refused for their trip
    probability, the accuracy after each round, why it ended before its budget (if it did),
    and the last models fitted."""

    samples: list[Sample]
    refused: list[dict[str, Any]]
    accuracy: list[tuple[int, float]] = field(default_factory=list)  # (runs, accuracy) after each round
    stopped: str = ""  # why it ended before the budget, if it did
    gp: Any = None
    clf: Any = None  # the trip classifier of every run so far (None until both outcomes are seen)


class Problem:
    """An `[adaptive]` table bound to its experiment: the domain, and the job for a point."""

    def __init__(self, spec: AdaptiveSpec, experiment: str, sets: tuple[str, ...], analysis: dict[str, Any]):
        self.spec, self.experiment, self.sets, self.analysis = spec, experiment, sets, analysis
        self.domain = Domain.of(spec)
        base = load_experiment(experiment, list(sets))
        self.mode = base.exp.mode
        self.speed, self.D = float(base.exp.tow.speed_m_s), float(base.rig.cylinder.D)
        for name in spec.parameters:
            if name in REDUCED and REDUCED[name][1] != self.mode:
                raise ConfigError(
                    f"adaptive.parameters.{name}: {REDUCED[name][2]} belongs to {REDUCED[name][1]} runs; "
                    f"the experiment is {self.mode}"
                )
            if name in ("V_r", "V_rn") and self.speed <= 0:
                raise ConfigError(f"adaptive.parameters.{name}: needs a tow speed (tow.speed_m_s > 0)")

    def updates(self, point: dict[str, float], index: int) -> tuple[tuple[str, Any], ...]:
        kv = [to_key_value(n, v, self.speed, self.D) for n, v in point.items()]
        return (*((k, float(f"{v:.9g}")) for k, v in kv), ("seed", index + 1))

    @staticmethod
    def label(point: dict[str, float]) -> str:
        return " ".join(f"{n}={v:.4g}" for n, v in point.items())

    def job(self, point: dict[str, float], index: int) -> Job:
        name = f"#{index + 1:03d} {self.label(point)}"
        return Job(name, self.experiment, self.sets, self.analysis, self.updates(point, index))

    def point(self, unit: np.ndarray) -> dict[str, float]:
        x = self.domain.from_unit(unit[None, :])[0]
        return {n: float(f"{v:.6g}") for n, v in zip(self.domain.names, x, strict=True)}

    def check_domain(self) -> None:
        """Build every corner of the box as a run: one the rig's limits refuse is refused here."""
        for corner in itertools.product(*(p.bounds for p in self.domain.params)):
            point = dict(zip(self.domain.names, corner, strict=True))
            try:
                self.job(point, 0).request()
            except ConfigError as err:
                where = ", ".join(f"{n} = {v:g}" for n, v in point.items())
                raise ConfigError(
                    f"adaptive.parameters: the domain's corner {where} cannot run: {err}\n"
                    "allowed: a domain inside the rig's limits ([limits] and the supervisor's); "
                    "shrink the range"
                ) from None

    def value(self, row: dict[str, Any]) -> float | None:
        v = (row.get("summary") or {}).get(self.spec.learn)
        if row.get("status") != "done" or not v:
            return None
        x = float(v[0])
        return x if np.isfinite(x) else None


def learned(samples: list[Sample], problem: Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(U, y) of the runs with a result, and (U_all, failed) of every finished run."""
    d = problem.domain.d
    good = [(s.unit, problem.value(s.row)) for s in samples]
    U = np.array([u for u, v in good if v is not None]).reshape(-1, d)
    y = np.array([v for _, v in good if v is not None], float)
    U_all = np.array([s.unit for s in samples]).reshape(-1, d)
    failed = np.array([s.row.get("status") in FAILED for s in samples], bool)
    return U, y, U_all, failed


def run_adaptive(
    problem: Problem,
    out: Path,
    executor: Executor | None = None,
    *,
    progress: Callable[[int, int, float | None], None] | None = None,
    inputs: dict[str, str | Path] | None = None,
) -> AdaptiveResult:
    """Run the adaptive campaign into `out` (catalog, records, map.nc, map.json)."""
    from vivrig.campaign.adaptive_map import write_outputs

    spec, ex = problem.spec, executor or SerialExecutor()
    problem.check_domain()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file, not a campaign folder; give a folder")
    interrupts.clear()
    res = AdaptiveResult([], [])
    runs_dir, unlearnable = out / "runs", ""
    with folder_lock(out), interrupts.remembered(), Catalog(out / CATALOG) as cat, ex.kept_open():
        runs_dir.mkdir(parents=True, exist_ok=True)
        cat.add_provenance(provenance({**(inputs or {}), "experiment": problem.experiment}))
        _adopt_rows(cat, runs_dir)
        units, round_no = problem.domain.sobol(min(spec.initial_runs, spec.budget), spec.seed), 0
        while True:
            res.samples += _run_round(problem, units, res, out, cat, runs_dir, ex, progress)
            if res.stopped:  # interrupted: the last round's map stands
                break
            U, y, U_all, failed = learned(res.samples, problem)
            res.gp = fit_regressor(U, y, spec.seed) if len(y) >= 2 else None
            res.clf = fit_classifier(U_all, failed, spec.seed)  # once a round: the map and the picks
            if res.gp is not None:
                acc = accuracy(res.gp, spec.goal, spec.level, problem.domain.sobol(256, 10_000 + spec.seed))
                res.accuracy.append((len(res.samples), acc))
                if progress:
                    progress(len(res.samples), spec.budget, acc)
                if spec.target is not None and acc <= spec.target:
                    res.stopped = f"the accuracy {acc:.3g} reached the target {spec.target:g}"
            ran = sum(s.row.get("status") == "done" for s in res.samples)
            if ran >= 2 and len(y) == 0:  # e.g. C_lv of runs without a tow: all NaN, nothing to learn
                res.stopped = unlearnable = (
                    f"adaptive.learn = {spec.learn!r}: none of the {ran} runs done gave a value; "
                    "C_lv, C_la, C_d and the reduced velocities need a towing speed (tow.speed_m_s), "
                    "A_x_D and the other orbit results a two-axis run"
                )
            done = bool(res.stopped) or len(res.samples) >= spec.budget
            write_outputs(out, problem, res, final=done)
            if done:
                break
            round_no += 1
            n = min(spec.batch, spec.budget - len(res.samples))
            if res.gp is None:  # nothing to model yet: the Sobol design goes on, away from trips
                prop = explore(problem, res, failed, n)
            else:
                prop = propose(
                    problem.domain, spec, U, y, U_all, failed, n, spec.seed * 7919 + round_no, res.gp, res.clf
                )
            units = _refuse(cat, res, problem, prop, round_no)
            if len(units) == 0:
                res.stopped = "every candidate is above the trip probability allowed"
                write_outputs(out, problem, res, final=True)
                break
    if unlearnable:  # the runs are catalogued; the campaign file asks for what they cannot give
        raise ConfigError(unlearnable)
    return res


def explore(problem: Problem, res: AdaptiveResult, failed: np.ndarray, n: int) -> Proposal:
    """Before two runs have given a result: the next points of the seed's Sobol sequence (the
    continuation of round 0's design), those the trip classifier puts above the allowed
    probability refused."""
    spec, done = problem.spec, len(res.samples)
    seq = problem.domain.sobol(done + 64 * n, spec.seed)[done:]
    pf = p_fail(res.clf, seq, failed)
    ok = pf <= spec.max_trip_probability
    refused = [(u, float(p)) for u, p in zip(seq[:n][~ok[:n]], pf[:n][~ok[:n]], strict=True)]
    return Proposal(seq[ok][:n], refused)


def _refuse(cat: Catalog, res: AdaptiveResult, problem: Problem, prop: Proposal, round_no: int) -> np.ndarray:
    """Catalogue the proposal's refused picks; the points to run, snapped."""
    for unit, p in prop.refused:
        row = _refused_row(problem, unit, p, round_no)
        cat.record(row)
        res.refused.append(row)
    return problem.domain.snap(prop.points)


def _run_round(
    problem: Problem, units, res: AdaptiveResult, out: Path, cat, runs_dir, ex, progress
) -> list[Sample]:
    """Run one round's points (catalogued as each lands); sets `res.stopped` when a stop signal
    interrupted it."""
    first, budget = len(res.samples), problem.spec.budget
    batch = [(first + i, problem.point(u)) for i, u in enumerate(units)]
    keyed = key_jobs([problem.job(pt, i) for i, pt in batch])  # each job's hash, once
    _write_plan(out, res.samples, keyed, budget)
    rows = execute_keyed(keyed, cat, runs_dir, ex, 1, _tick(progress, first, budget))
    if any(r["status"] in ("not-run", "interrupted") for r in rows):
        res.stopped = f"interrupted by {interrupts.name_of(0)}"
    return [Sample(i, pt, u, r) for (i, pt), u, r in zip(batch, units, rows, strict=True)]


def _tick(progress, first: int, budget: int):
    if progress is None:
        return None
    return lambda done, total, row: progress(first + done, budget, None)


def _refused_row(problem: Problem, unit: np.ndarray, p: float, round_no: int) -> dict[str, Any]:
    point, thr = problem.point(unit), problem.spec.max_trip_probability
    label = problem.label(point)
    return {
        "hash": f"refused-{round_no}-{label.replace(' ', '-')}",
        "name": f"refused {label}",
        "sets": [f"{k}={v}" for k, v in problem.updates(point, 0)[:-1]],
        "status": "refused",
        "reason": f"P(trip) = {p:.2f} above adaptive.max_trip_probability = {thr:g}",
        "path": "",
        "summary": {},
    }


def _write_plan(
    out: Path, samples: list[Sample], keyed: list[tuple[Job, str | None, str]], budget: int
) -> None:
    """The runs so far and this round's (by hash), then the budget's rest as still to choose,
    for `vivrig monitor DIR` to count."""
    runs = [{"hash": s.row["hash"], "name": s.row["name"]} for s in samples]
    for j, key, _ in keyed:
        runs.append({"hash": key or "invalid-" + j.name, "name": j.name})
    runs += [{"hash": f"to-choose-{i}", "name": "to be chosen"} for i in range(len(runs), budget)]
    tmp = out / f".{PLAN}.tmp"
    started = time.time()
    if (out / PLAN).is_file():
        with contextlib.suppress(json.JSONDecodeError, OSError, ValueError):
            started = float(json.loads((out / PLAN).read_text()).get("started_at", started))
    tmp.write_text(json.dumps({"runs": runs, "started_at": started, "adaptive": True}))
    os.replace(tmp, out / PLAN)
