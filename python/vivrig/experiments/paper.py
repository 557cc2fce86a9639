"""The paper's evaluation end to end on a rig's twin: design, frequency response and δζ, damping
correction, pluck tests, free vibration at ζ_s = 1, 2, 5 %, forced vibration and the free–forced
comparison. Each stage writes its results as JSON under OUT/results; `vivrig report OUT` turns
them into the HTML report, and `headline` gives summary.json.

Every test runs on the default twin as the rig file describes it: A/D noise and resolution,
encoder quantization, and the drive's 1 mm backlash with the damping across it that makes it
as insignificant as the paper found it (docs/experiments.md, "Backlash").
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from vivrig import paper_values
from vivrig.campaign import Executor
from vivrig.config import load_rig
from vivrig.design import Compensation, design_controller, from_nondimensional
from vivrig.design.correction import DeltaZetaLine, corrected_zeta_c, fit_line
from vivrig.errors import ConfigError
from vivrig.experiments import correction, forced, freevib, freqresp, pluck, structures
from vivrig.provenance import provenance
from vivrig.report.headline import headline, load_result


@dataclass(frozen=True)
class Scope:
    """How much of the paper's evaluation the demo runs: systems, frequencies and matrices
    (`FULL`, `QUICK`)."""

    systems: tuple[tuple[float, float], ...]
    omegas: tuple[float, ...]
    min_cycles: int
    pluck_zetas: tuple[float, ...]
    free_zetas: tuple[float, ...]
    free_omega_ns: tuple[float, ...]
    correction_omega_fs: tuple[float, ...]
    correction_omega_ns: tuple[float, ...]
    forced_v_r: tuple[float, ...]
    forced_a_d: tuple[float, ...]


FULL = Scope(
    systems=freqresp.PAPER_SYSTEMS,
    omegas=freqresp.PAPER_OMEGAS,
    min_cycles=50,
    pluck_zetas=(0.0, 0.01, 0.02, 0.05),
    free_zetas=(0.01, 0.02, 0.05),
    free_omega_ns=freevib.PAPER_OMEGA_N,
    correction_omega_fs=(3.0, 4.0, 6.0, 7.0),
    correction_omega_ns=tuple(round(3.0 + 0.25 * k, 2) for k in range(11)),
    forced_v_r=forced.PAPER_V_R,
    forced_a_d=forced.PAPER_A_D,
)
QUICK = Scope(
    systems=((5.0, 0.01), (5.0, 0.0)),
    omegas=(2.0, 4.0, 6.0, 8.0),
    min_cycles=20,
    pluck_zetas=(0.0, 0.02),
    free_zetas=(0.01, 0.02, 0.05),
    free_omega_ns=(3.0, 3.5, 3.75, 4.0, 4.25, 4.5, 5.0, 5.5),
    correction_omega_fs=(3.0,),
    correction_omega_ns=(3.5, 4.0, 4.5, 5.0),
    forced_v_r=(5.75, 6.0),
    forced_a_d=(0.6, 0.9, 1.1, 1.2, 1.3),
)


def write_experiments(rig_path: Path, folder: Path) -> dict[str, Path]:
    """One experiment file per test, each naming the rig (absolute, so they work from anywhere)."""
    folder.mkdir(parents=True, exist_ok=True)
    rig = json.dumps(str(rig_path.resolve()))
    body = {
        "freqresp": 'mode = "freqresp"\n[forcing]\nramp_cycles = 5\n',
        "pluck": 'mode = "pluck"\nduration_s = 42.0\n[pluck]\ndisplacement_m = 0.03\n',
        "free": 'mode = "free"\nfluid = "water"\n[design]\ncompensation = "auto"\n[tow]\nspeed_m_s = 0.25\n',
        "forced": 'mode = "forced"\nfluid = "water"\n[tow]\nspeed_m_s = 0.25\n',
    }
    out = {}
    for name, text in body.items():
        p = folder / f"{name}.toml"
        p.write_text(f"rig = {rig}\n{text}")
        out[name] = p
    return out


def _save(out: Path, name: str, data) -> None:
    (out / "results").mkdir(parents=True, exist_ok=True)
    (out / "results" / f"{name}.json").write_text(json.dumps(data, indent=1, default=float, allow_nan=True))


class StageProgress:
    """Runs done and runs known of the stage under way, across the several series a stage
    may run; reported as (done, total) to whoever shows progress."""

    def __init__(self, report: Callable[[int, int], None] | None = None):
        self.done, self.total, self.report = 0, 0, report

    def series(self) -> Callable[..., None]:
        """A progress callback for one series: `(done, total, ...)` of that series."""
        seen, counted = 0, False

        def landed(done: int, total: int, *_row) -> None:
            nonlocal seen, counted
            if not counted:
                self.total, counted = self.total + total, True
            self.done, seen = self.done + done - seen, done
            if self.report:
                self.report(self.done, self.total)

        return landed


@dataclass
class Context:
    """What every stage of the demo shares: the folder, the rig, the scope, the executor, the
    experiment files, whether to keep records, and the stage's progress."""

    out: Path
    rig_path: Path
    scope: Scope
    executor: Executor | None
    experiments: dict[str, Path]
    keep_records: bool = False
    progress: StageProgress = field(default_factory=StageProgress)


def _design(c: Context):
    from vivrig.report.bode import write_bode_figures

    rig = load_rig(c.rig_path)
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    ds = {comp.value: design_controller(rig, st, comp).to_json() for comp in Compensation}
    write_bode_figures(rig, c.out / "figures")
    return ds


def _freqresp(c: Context):
    res = {}
    for comp in ("none", "auto"):
        pts = freqresp.run_series(
            c.experiments["freqresp"],
            systems=c.scope.systems,
            omegas=c.scope.omegas,
            min_cycles=c.scope.min_cycles,
            updates={"design.compensation": comp},
            progress=c.progress.series(),
        )
        res[comp] = {
            "points": [asdict(p) for p in pts],
            "fit": freqresp.fit_delta_zeta(pts),
            "max_abs_measured_minus_model": max(abs(p.zeta_s - p.zeta_s_model) for p in pts),
        }
    return res


def _correction(c: Context):
    """Needs the δζ line: from this folder's frequency-response results, else the model's."""
    fr = load_result(c.out, "freqresp")
    if fr:
        fit = fr["none"]["fit"]
        line = DeltaZetaLine(fit["slope_s_per_rad"], fit["intercept"])
    else:
        line = fit_line(load_rig(c.rig_path), 4.0, 5.0)
    known = []
    for w_f in c.scope.correction_omega_fs:
        zc = corrected_zeta_c(line, paper_values.CORRECTION_TARGET, w_f, 5.0)
        for comp, z in (("none", zc), ("auto", paper_values.CORRECTION_TARGET)):
            (p,) = freqresp.run_series(
                c.experiments["freqresp"],
                systems=((5.0, z),),
                omegas=(w_f,),
                min_cycles=c.scope.min_cycles,
                updates={"design.compensation": comp},
                progress=c.progress.series(),
            )
            known.append({"compensation": comp, "omega_f": w_f, "zeta_c": z, "zeta_s": p.zeta_s})
    free = correction.free_vibration_correction(
        c.experiments["free"],
        line,
        c.out / "campaigns" / "correction",
        c.scope.correction_omega_ns,
        executor=c.executor,
        keep_records=c.keep_records,
        progress=c.progress.series,
    )
    return {"line_from": "measured" if fr else "model", "known_forcing": known, "free_vibration": free}


def _pluck(c: Context):
    return pluck.as_rows(pluck.run_plucks(c.experiments["pluck"], c.scope.pluck_zetas))


def _free(c: Context):
    plan = freevib.plan(c.scope.free_zetas, c.scope.free_omega_ns)
    return freevib.run_series(c.experiments["free"], plan, c.out / "campaigns" / "free", executor=c.executor,
                              keep_records=c.keep_records, progress=c.progress.series())  # fmt: skip


def _forced(c: Context):
    rows = forced.run_series(
        c.experiments["forced"],
        c.out / "campaigns" / "forced",
        c.scope.forced_v_r,
        c.scope.forced_a_d,
        executor=c.executor,
        keep_records=c.keep_records,
        progress=c.progress.series(),
    )
    free = load_result(c.out, "free") or []
    low = [r for r in free if r["zeta_target"] == min((r["zeta_target"] for r in free), default=0)]
    return {
        "rows": rows,
        "zero_crossing": {str(k): v for k, v in forced.zero_crossings(rows).items()},
        "free_at_v_r": {str(v): forced.free_at(low, v) for v in c.scope.forced_v_r},
    }


# name: (label, function); in the order the paper's evaluation runs them
STAGES: dict[str, tuple[str, Callable[[Context], object]]] = {
    "design": ("design (Figs. 3–5)", _design),
    "freqresp": ("frequency response (Figs. 6–8)", _freqresp),
    "correction": ("damping correction", _correction),
    "pluck": ("pluck tests", _pluck),
    "free": ("free vibration (Figs. 9–14)", _free),
    "forced": ("forced vibration (Fig. 15)", _forced),
}


def _structures(c: Context):
    return structures.run_all(c.out / "records" / "structures" if c.keep_records else None)


# beyond the paper, run when named (`--only structures`): the report shows them when they are there
OPTIONAL_STAGES: dict[str, tuple[str, Callable[[Context], object]]] = {
    "structures": ("nonlinear structures (docs/structures.md)", _structures),
}


def run_all(
    rig_path: Path,
    out: Path,
    scope: Scope,
    executor: Executor | None = None,
    stage: Callable[[str], None] | None = None,
    only: tuple[str, ...] | None = None,
    *,
    keep_records: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """The stages of the paper's evaluation (all, or `only` these), each saving its results;
    returns the headline numbers of everything the folder now holds. `stage` hears each
    stage's name as it starts and `progress` its runs (done, total); without `keep_records`
    the water series keep their catalog rows and results, not their run records."""
    unknown = [s for s in only or () if s not in STAGES and s not in OPTIONAL_STAGES]
    if unknown:
        allowed = ", ".join([*STAGES, *OPTIONAL_STAGES])
        raise ConfigError(f"--only {','.join(unknown)}: unknown stage; allowed: {allowed}")
    say = stage or (lambda _s: None)
    c = Context(
        out, rig_path, scope, executor, write_experiments(rig_path, out / "experiments"), keep_records
    )
    timing = load_result(out, "timing") or {}
    chosen = {**STAGES, **{k: v for k, v in OPTIONAL_STAGES.items() if k in (only or ())}}
    for name, (label, fn) in chosen.items():
        if only and name not in only:
            continue
        say(label)
        c.progress = StageProgress(progress)
        t0 = time.perf_counter()
        _save(out, name, fn(c))
        timing[label] = time.perf_counter() - t0
    _save(out, "timing", timing)
    prov = provenance({"rig": rig_path})
    _save(out, "provenance", prov)
    head = headline(out)
    (out / "summary.json").write_text(
        json.dumps({"headline": head, "provenance": prov}, indent=2, allow_nan=False, default=str)
    )
    return head
