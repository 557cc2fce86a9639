"""The paper's evaluation end to end on a rig's twin: design, frequency response and δζ, damping
correction, pluck tests, free vibration at ζ_s = 1, 2, 5 %, forced vibration and the free–forced
comparison. Each stage writes its results as JSON under OUT/results; `vivrig report OUT` turns
them into the HTML report, and `headline` gives summary.json.

The air tests run on the default twin (A/D noise and resolution, encoder quantization) without
its backlash: the paper found its 1 mm backlash insignificant, while the twin's play operator
adds 0.002–0.008 of apparent damping at the 20 mm motions of a frequency-response test
(docs/experiments.md). The water tests keep the backlash; at A/D ≈ 1 it is 1 % of the motion.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from vivrig.campaign import Executor
from vivrig.config import load_rig
from vivrig.design import Compensation, design_controller, from_nondimensional
from vivrig.design.correction import DeltaZetaLine, corrected_zeta_c, fit_line
from vivrig.errors import ConfigError
from vivrig.experiments import correction, forced, freevib, freqresp, pluck
from vivrig.provenance import provenance

AIR_SETS = ["twin.backlash_m=0"]
PAPER = {
    "peak_A_D": {0.01: 1.15, 0.02: 1.1, 0.05: 0.85},
    "peak_C_lv": {0.01: 0.21, 0.02: 0.38, 0.05: 0.75},
    # −τ/2 with the lag τ ≈ 1/W that the paper's lead W = 180 rad/s cancels (Eqs. 31–32)
    "delta_zeta_slope_ms_per_rad": -1e3 / (2 * 180.0),
    "correction_max_error": correction.PAPER_SPREAD,
    "max_abs_delta_zeta": 0.02,
    "pluck_zeta_at_zero": pluck.PAPER_ZETA_AT_ZERO,
    "forced_zero_crossing": forced.PAPER_ZERO_CROSSING,
}


@dataclass(frozen=True)
class Scope:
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


@dataclass
class Context:
    out: Path
    rig_path: Path
    scope: Scope
    executor: Executor | None
    experiments: dict[str, Path]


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
        pts = freqresp.run_series(c.experiments["freqresp"], [*AIR_SETS, f"design.compensation={comp}"],
                                  c.scope.systems, c.scope.omegas, min_cycles=c.scope.min_cycles)  # fmt: skip
        res[comp] = {
            "points": [asdict(p) for p in pts],
            "fit": freqresp.fit_delta_zeta(pts),
            "max_abs_measured_minus_model": max(abs(p.zeta_s - p.zeta_s_model) for p in pts),
        }
    return res


def _correction(c: Context):
    """Needs the δζ line: from this folder's frequency-response results, else the model's."""
    fr = _load(c.out, "freqresp")
    if fr:
        fit = fr["none"]["fit"]
        line = DeltaZetaLine(fit["slope_s_per_rad"], fit["intercept"])
    else:
        line = fit_line(load_rig(c.rig_path), 4.0, 5.0)
    known = []
    for w_f in c.scope.correction_omega_fs:
        zc = corrected_zeta_c(line, correction.PAPER_TARGET, w_f, 5.0)
        for comp, z in (("none", zc), ("auto", correction.PAPER_TARGET)):
            (p,) = freqresp.run_series(c.experiments["freqresp"], [*AIR_SETS, f"design.compensation={comp}"],
                                       ((5.0, z),), (w_f,), min_cycles=c.scope.min_cycles)  # fmt: skip
            known.append({"compensation": comp, "omega_f": w_f, "zeta_c": z, "zeta_s": p.zeta_s})
    free = correction.free_vibration_correction(
        c.experiments["free"],
        line,
        c.out / "campaigns" / "correction",
        c.scope.correction_omega_ns,
        executor=c.executor,
    )
    return {"line_from": "measured" if fr else "model", "known_forcing": known, "free_vibration": free}


def _pluck(c: Context):
    return pluck.as_rows(pluck.run_plucks(c.experiments["pluck"], c.scope.pluck_zetas, sets=AIR_SETS))


def _free(c: Context):
    plan = freevib.plan(c.scope.free_zetas, c.scope.free_omega_ns)
    return freevib.run_series(c.experiments["free"], plan, c.out / "campaigns" / "free", executor=c.executor)


def _forced(c: Context):
    rows = forced.run_series(c.experiments["forced"], c.out / "campaigns" / "forced", c.scope.forced_v_r,
                             c.scope.forced_a_d, executor=c.executor)  # fmt: skip
    free = _load(c.out, "free") or []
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


def run_all(
    rig_path: Path,
    out: Path,
    scope: Scope,
    executor: Executor | None = None,
    stage: Callable[[str], None] | None = None,
    only: tuple[str, ...] | None = None,
) -> dict:
    """The stages of the paper's evaluation (all, or `only` these), each saving its results;
    returns the headline numbers of everything the folder now holds."""
    unknown = [s for s in only or () if s not in STAGES]
    if unknown:
        raise ConfigError(f"--only {','.join(unknown)}: unknown stage; allowed: {', '.join(STAGES)}")
    say = stage or (lambda _s: None)
    c = Context(out, rig_path, scope, executor, write_experiments(rig_path, out / "experiments"))
    timing = _load(out, "timing") or {}
    for name, (label, fn) in STAGES.items():
        if only and name not in only:
            continue
        say(label)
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


def _load(out: Path, name: str):
    p = out / "results" / f"{name}.json"
    return json.loads(p.read_text()) if p.is_file() else None


def _num(x) -> float | None:
    return None if x is None or x != x else float(x)


def headline(out: Path) -> dict[str, dict[str, float | None]]:
    """{name: {"ours": x, "paper": y}} from the saved results (None where a stage is missing)."""
    h: dict[str, dict[str, float | None]] = {}
    free = _load(out, "free")
    if free:
        pk = freevib.peaks(free)
        for z, p in pk.items():
            h[f"peak_A_D_zeta_s_{z:g}"] = {"ours": _num(p["A_D"]), "paper": PAPER["peak_A_D"].get(z)}
            h[f"peak_C_lv_zeta_s_{z:g}"] = {"ours": _num(p["C_lv"]), "paper": PAPER["peak_C_lv"].get(z)}
    fr = _load(out, "freqresp")
    if fr:
        paper_slope = PAPER["delta_zeta_slope_ms_per_rad"]
        h["delta_zeta_slope_ms_per_rad_paper_controller"] = {
            "ours": _num(fr["none"]["fit"]["slope_s_per_rad"] * 1e3),
            "paper": paper_slope,
        }
        h["delta_zeta_slope_ms_per_rad_auto"] = {
            "ours": _num(fr["auto"]["fit"]["slope_s_per_rad"] * 1e3),
            "paper": paper_slope,
        }
        for comp in ("none", "auto"):  # the paper: ζ_s varies by up to ~0.02 over 2–8 rad/s at ω_n = 5
            pts = [p for p in fr[comp]["points"] if p["omega_n"] == 5.0]
            if pts:
                worst = max(abs(p["zeta_s"] - p["zeta_c"]) for p in pts)
                h[f"max_abs_delta_zeta_air_omega_n_5_{comp}"] = {
                    "ours": _num(worst),
                    "paper": PAPER["max_abs_delta_zeta"],
                }
    corr = _load(out, "correction")
    if corr:
        fv = corr["free_vibration"]
        h["damping_correction_max_error_auto"] = {
            "ours": _num(fv["auto"]["max_error"]),
            "paper": PAPER["correction_max_error"],
        }
        h["damping_correction_max_error_paper_method"] = {
            "ours": _num(fv["paper"]["max_error"]),
            "paper": PAPER["correction_max_error"],
        }
        kf = [k for k in corr["known_forcing"] if k["compensation"] == "none"]
        if kf:
            h["damping_correction_known_forcing_max_error"] = {
                "ours": _num(max(abs(k["zeta_s"] - correction.PAPER_TARGET) for k in kf)),
                "paper": PAPER["correction_max_error"],
            }
    pl = _load(out, "pluck")
    if pl:
        for comp in ("none", "auto"):
            z0 = [r for r in pl if r["compensation"] == comp and r["zeta_c"] == 0.0]
            if z0:
                h[f"pluck_zeta_at_zeta_c_0_{comp}"] = {
                    "ours": _num(z0[0]["zeta_measured"]),
                    "paper": PAPER["pluck_zeta_at_zero"],
                }
    fo = _load(out, "forced")
    if fo:
        for v, a in fo["zero_crossing"].items():
            h[f"forced_zero_crossing_A_D_V_r_{float(v):g}"] = {
                "ours": _num(a),
                "paper": PAPER["forced_zero_crossing"].get(float(v)),
            }
    return h
