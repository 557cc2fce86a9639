"""`benchmarks/run.py adaptive`: adaptive campaigns against a uniform grid and a Sobol design of
the same sizes, every design fitted with the same GP, on the twin.

Forced case (examples/vcta/adaptive-forced-map.toml and adaptive-clv-zero.toml): a reference
grid of 15 A* × 13 V_r = 195 tows; for each design and size n, the RMS error of the GP's C_lv
over the reference points and the RMS error in A* of its C_lv = 0 contour against the
reference's (per V_r column of the reference, the first crossing in A*). Free case
(adaptive-free-response.toml): a reference of 31 V_rn × 2 ζ_c; the RMS error of A/D.
The contour in A* at each V_r is clipped to the domain (the top of the range where C_lv stays
positive), so a contour leaving the domain is compared as the domain's edge.

Beside the designs, the best possible (`_oracle`): n of the reference's own points chosen with
every result known, for the RMS and, forced, for the contour. It says whether any design of n
runs can reach a target on this surface with this GP at all.

Every run goes through one shared campaign folder, so a point two designs share runs once.
VIVRIG_ADAPTIVE_SEEDS (5) seeds, and VIVRIG_ADAPTIVE_WORKERS (2) worker processes.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import tempfile
from pathlib import Path

import numpy as np

from vivrig.campaign import ProcessExecutor, load_adaptive, run_adaptive, run_jobs
from vivrig.campaign.adaptive import Problem
from vivrig.campaign.learner import fit_regressor
from vivrig.shipped import example

FORCED_SIZES = [9, 16, 25, 36, 49, 64, 81, 100]
FREE_SIZES = [6, 10, 14, 20, 26, 32, 40, 50]
# the sizes at which the best possible design is sought: 12 is the grid's 36 runs over 3
ORACLE_SIZES = [9, 12, 16, 20]
ORACLE_CONTOUR_SIZES = [9, 12]
ORACLE_FREE_SIZES = [6, 10, 14, 20]


def _values(problem: Problem, points: np.ndarray, folder: Path, ex) -> np.ndarray:
    """The learned quantity at each point (SI by parameter), run through the shared folder with
    the experiment's own seed (NaN where a run gave none)."""
    jobs = []
    for p in points:
        point = dict(zip(problem.domain.names, (float(f"{v:.6g}") for v in p), strict=True))
        j = problem.job(point, 0)
        jobs.append(dataclasses.replace(j, updates=j.updates[:-1], keep_record=False))  # the file's seed
    rows = run_jobs(jobs, folder, ex)
    return np.array([np.nan if (v := problem.value(r)) is None else v for r in rows])


def _grid(problem: Problem, n: int) -> np.ndarray:
    """A uniform grid of about n points over the domain (k per range; a list's values each)."""
    d = problem.domain
    free = [p for p in d.params if p.values is None]
    per_value = int(np.prod([len(p.values) for p in d.params if p.values is not None])) or 1
    k = max(2, round((n / per_value) ** (1 / max(len(free), 1))))
    axes = [np.asarray(p.values, float) if p.values is not None else np.linspace(*p.bounds, k)
            for p in d.params]  # fmt: skip
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def _rms_against(problem: Problem, ref_X, ref_y):
    """The RMS error of a GP's mean over the reference points that gave a result."""
    good = np.isfinite(ref_y)
    U_ref, y_ref = problem.domain.to_unit(ref_X[good]), ref_y[good]

    def rms(gp) -> float:
        return float(np.sqrt(np.mean((gp.predict(U_ref) - y_ref) ** 2)))

    return rms


def _fit_error(problem: Problem, X, y, ref_X, ref_y, seed: int):
    """The GP fitted on (X, y), and its RMS error over the reference points."""
    ok = np.isfinite(y)
    gp = fit_regressor(problem.domain.to_unit(X[ok]), y[ok], seed)
    return gp, _rms_against(problem, ref_X, ref_y)(gp)


def _contour_at(a_axis: np.ndarray, values: np.ndarray) -> float:
    """Where C_lv first falls through zero along A* (linearly between points), clipped to the
    domain: the top of the range when it stays positive (the contour lies beyond it), the
    bottom when it is never positive."""
    for i in range(len(a_axis) - 1):
        v0, v1 = values[i], values[i + 1]
        if np.isfinite(v0) and np.isfinite(v1) and v0 > 0 >= v1:
            return float(a_axis[i] + (a_axis[i + 1] - a_axis[i]) * v0 / (v0 - v1))
    return float(a_axis[-1] if np.nanmax(values) > 0 else a_axis[0])


def _contour_error(problem: Problem, gp, a_ref: np.ndarray, v_ref: np.ndarray, ref: np.ndarray) -> float:
    """RMS over the reference's 13 V_r columns of the GP's C_lv = 0 contour in A* against the
    reference's (each clipped to the domain)."""
    fine = np.linspace(a_ref[0], a_ref[-1], 400)
    errs = []
    for j, vr in enumerate(v_ref):
        mu = gp.predict(problem.domain.to_unit(np.column_stack([fine, np.full_like(fine, vr)])))
        errs.append(_contour_at(fine, mu) - _contour_at(a_ref, ref[:, j]))
    return float(np.sqrt(np.mean(np.square(errs))))


def _first(ns: list[int], errs: list[float], target: float) -> int | None:
    for n, e in zip(ns, errs, strict=True):
        if np.isfinite(e) and e <= target:
            return n
    return None


def _oracle(problem: Problem, ref_X, ref_y, sizes: list[int], criterion, score) -> dict:
    """What the best design of n runs could reach, found with every answer known: n of the
    reference's own points, chosen greedily and then improved by exchange (each chosen point
    swapped for each other one while that lowers `criterion(gp)`, Fedorov's exchange), the GP
    only conditioned on them with the kernel fitted to the whole reference. A design has to
    run a point to learn its result and to fit its kernel, so where this does not reach a
    target with n runs, no design of n runs can be expected to (it is a local optimum over the
    reference's lattice, not a proof). Each size gives the criterion so found ("known") and
    the same points scored as the designs are, the GP refitted on them ("refit")."""
    ok = np.isfinite(ref_y)
    X, y = ref_X[ok], ref_y[ok]
    U = problem.domain.to_unit(X)
    kernel = fit_regressor(U, y, 1).kernel_

    def value(S: list[int]) -> float:
        return criterion(fit_regressor(U[S], y[S], 1, kernel))

    greedy: list[int] = []
    out = {}
    for n in range(1, max(sizes) + 1):
        found, pick = min((value([*greedy, i]), i) for i in range(len(y)) if i not in greedy)
        greedy.append(pick)
        if n not in sizes:
            continue
        S, best = list(greedy), found
        improved = True
        while improved:
            improved = False
            for pos, i in itertools.product(range(n), range(len(y))):
                if i not in S and (v := value([*S[:pos], i, *S[pos + 1 :]])) < best - 1e-6:
                    S[pos], best, improved = i, v, True
        refit = [round(float(e), 4) for e in score(problem, X[S], y[S], 1) if np.isfinite(e)]
        out[n] = {"known": round(best, 4), "refit": refit}
    return out


def _adaptive_curve(campaign: str, seed: int, budget: int, folder: Path, ex, sizes, score) -> dict:
    spec, problem = load_adaptive(example(campaign))
    assert spec.adaptive is not None
    a = spec.adaptive.model_copy(update={"seed": seed, "budget": budget})
    problem = Problem(a, problem.experiment, problem.sets, problem.analysis)
    res = run_adaptive(problem, folder / f"{Path(campaign).stem}-seed{seed}", ex)
    X = problem.domain.from_unit(np.array([s.unit for s in res.samples]))
    vals = np.array([np.nan if (v := problem.value(s.row)) is None else v for s in res.samples])
    out = {}
    for n in [s for s in sizes if s <= len(res.samples)]:
        out[n] = score(problem, X[:n], vals[:n], seed)
    return out


def _forced(seeds: list[int], folder: Path, ex) -> dict:
    _, problem = load_adaptive(example("vcta/adaptive-forced-map.toml"))
    a_ref, v_ref = np.linspace(0.1, 1.2, 15), np.linspace(4.0, 8.0, 13)
    ref_X = np.array([[a, v] for a in a_ref for v in v_ref])
    ref_y = _values(problem, ref_X, folder / "shared", ex)
    ref = ref_y.reshape(len(a_ref), len(v_ref))

    def score(prob: Problem, X: np.ndarray, y: np.ndarray, seed: int) -> tuple[float, float]:
        gp, rms = _fit_error(prob, X, y, ref_X, ref_y, seed)
        return rms, _contour_error(prob, gp, a_ref, v_ref, ref)

    table: dict[str, dict] = {}
    grid = {n: score(problem, (X := _grid(problem, n)), _values(problem, X, folder / "shared", ex), 1)
            for n in FORCED_SIZES}  # fmt: skip
    table["grid"] = {"per_seed": [grid]}
    sob, amap, acon = [], [], []
    for seed in seeds:
        X = problem.domain.from_unit(problem.domain.sobol(max(FORCED_SIZES), 1000 + seed))
        y = _values(problem, X, folder / "shared", ex)
        sob.append({n: score(problem, X[:n], y[:n], seed) for n in FORCED_SIZES})
        for out, campaign in ((amap, "adaptive-forced-map"), (acon, "adaptive-clv-zero")):
            out.append(_adaptive_curve(f"vcta/{campaign}.toml", seed, 64, folder, ex, FORCED_SIZES, score))
    table["sobol"], table["adaptive_map"], table["adaptive_contour"] = (
        {"per_seed": sob}, {"per_seed": amap}, {"per_seed": acon},
    )  # fmt: skip
    rms_of = _rms_against(problem, ref_X, ref_y)

    def contour_of(gp) -> float:
        return _contour_error(problem, gp, a_ref, v_ref, ref)

    oracle = {"rms": _oracle(problem, ref_X, ref_y, ORACLE_SIZES, rms_of, score),
              "contour": _oracle(problem, ref_X, ref_y, ORACLE_CONTOUR_SIZES, contour_of, score)}  # fmt: skip
    summary = {"reference_runs": int(np.isfinite(ref_y).sum()), "reference_C_lv_range": [
        float(np.nanmin(ref_y)), float(np.nanmax(ref_y))], "best_possible": oracle}  # fmt: skip
    for name, t in table.items():
        runs_rms = [_first(sorted(c), [c[n][0] for n in sorted(c)], 0.05) for c in t["per_seed"]]
        runs_con = [_first(sorted(c), [c[n][1] for n in sorted(c)], 0.05) for c in t["per_seed"]]
        summary[name] = {
            "runs_to_rms_0.05": runs_rms,
            "runs_to_contour_0.05": runs_con,
            "curve": {n: [[round(c[n][0], 4), round(c[n][1], 4)] for c in t["per_seed"] if n in c]
                      for n in sorted({n for c in t["per_seed"] for n in c})},
        }  # fmt: skip
    return summary


def _free(seeds: list[int], folder: Path, ex) -> dict:
    _, problem = load_adaptive(example("vcta/adaptive-free-response.toml"))
    v_ref = np.linspace(*problem.domain.params[0].bounds, 31)
    zetas = problem.domain.params[1].values
    assert zetas is not None
    ref_X = np.array([[v, z] for z in zetas for v in v_ref])
    ref_y = _values(problem, ref_X, folder / "shared-free", ex)

    def score(prob: Problem, X: np.ndarray, y: np.ndarray, seed: int) -> tuple[float, float]:
        return _fit_error(prob, X, y, ref_X, ref_y, seed)[1], np.nan

    grid = {n: score(problem, (X := _grid(problem, n)), _values(problem, X, folder / "shared-free", ex), 1)
            for n in FREE_SIZES}  # fmt: skip
    oracle = _oracle(problem, ref_X, ref_y, ORACLE_FREE_SIZES, _rms_against(problem, ref_X, ref_y), score)
    sob, ada = [], []
    for seed in seeds:
        X = problem.domain.from_unit(problem.domain.sobol(max(FREE_SIZES), 1000 + seed))
        y = _values(problem, X, folder / "shared-free", ex)
        sob.append({n: score(problem, X[:n], y[:n], seed) for n in FREE_SIZES})
        curve = _adaptive_curve("vcta/adaptive-free-response.toml", seed, 50, folder, ex, FREE_SIZES, score)
        ada.append(curve)
    out = {"reference_runs": int(np.isfinite(ref_y).sum()),
           "reference_A_D_range": [float(np.nanmin(ref_y)), float(np.nanmax(ref_y))]}  # fmt: skip
    out["best_possible"] = {"rms": oracle}
    for name, per in (("grid", [grid]), ("sobol", sob), ("adaptive_map", ada)):
        out[name] = {
            "runs_to_rms_0.05": [_first(sorted(c), [c[n][0] for n in sorted(c)], 0.05) for c in per],
            "curve": {n: [round(c[n][0], 4) for c in per if n in c] for n in FREE_SIZES},
        }
    return out


def bench_adaptive() -> dict:
    seeds = list(range(1, int(os.environ.get("VIVRIG_ADAPTIVE_SEEDS", "5")) + 1))
    ex = ProcessExecutor(int(os.environ.get("VIVRIG_ADAPTIVE_WORKERS", "2")))
    # a pool per campaign folder: workers forked while one folder's lock is held keep it held.
    # VIVRIG_ADAPTIVE_DIR keeps the campaign folders, so a rerun takes every run it has from
    # their catalogs (the runs are identified by their configuration) and redoes only the fits
    keep = os.environ.get("VIVRIG_ADAPTIVE_DIR")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(keep or tmp)
        return {"seeds": seeds, "forced": _forced(seeds, folder, ex), "free": _free(seeds, folder, ex)}


def plot(results: dict, out: Path) -> None:
    """The errors against the number of runs, median and range over the seeds, per design:
    `.venv/bin/python benchmarks/adaptive.py RESULTS.json OUT.png` (RESULTS.json as
    `benchmarks/run.py adaptive` prints it)."""
    from matplotlib.figure import Figure

    r = results["adaptive"]
    panels = [("forced", 0, "RMS error of C_lv"), ("forced", 1, "C_lv = 0 contour error in A*"),
              ("free", None, "RMS error of A* (free response)")]  # fmt: skip
    fig = Figure(figsize=(13, 4), layout="constrained")
    for ax, (case, k, title) in zip(fig.subplots(1, 3), panels, strict=True):
        for name, t in r[case].items():
            if not isinstance(t, dict) or "curve" not in t:
                continue
            ns, med, lo, hi = [], [], [], []
            for n, v in t["curve"].items():
                if not v:
                    continue
                a = np.asarray(v, float)
                a = a[:, k] if a.ndim == 2 else a
                ns.append(int(n))
                med.append(np.median(a))
                lo.append(a.min())
                hi.append(a.max())
            line = ax.plot(ns, med, "o-", label=name.replace("_", " "))[0]
            ax.fill_between(ns, lo, hi, color=line.get_color(), alpha=0.15)
        best = r[case]["best_possible"]["contour" if k == 1 else "rms"]
        ax.plot([int(n) for n in best], [b["known"] for b in best.values()], "kx", ms=8,
                label="best possible (every answer known)")  # fmt: skip
        ax.axhline(0.05, color="k", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_xlabel("runs")
        ax.set_title(title)
        ax.legend(fontsize=8)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    import json
    import sys

    plot(json.loads(Path(sys.argv[1]).read_text()), Path(sys.argv[2]))
