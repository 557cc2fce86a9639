"""`vivrig report DIR`: one self-contained HTML file (figures inlined) from a demo folder."""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vivrig import __version__, paper_values
from vivrig.analysis.branches import peaks
from vivrig.errors import DataError
from vivrig.report.figures import write_all
from vivrig.report.headline import headline
from vivrig.report.verdicts import MISS, reading, tolerance_text, verdict

STAGES = ("design", "freqresp", "correction", "pluck", "free", "forced", "structures", "timing")


def load_results(folder: Path) -> dict:
    """A demo folder's stage results (`results/*.json`); a damaged or missing one is a
    `DataError` naming the stage to rerun."""
    res = {}
    for name in STAGES:
        p = folder / "results" / f"{name}.json"
        if p.is_file():
            try:
                res[name] = json.loads(p.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError) as err:
                raise DataError(f"{p}: not valid JSON ({err}); rerun the demo stage that writes it") from None
    if not res:
        raise DataError(f"{folder}: no results/*.json; run `vivrig demo --out {folder}` first")
    return res


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(path.stem)}"></figure>'


def _imgs(paths: list[Path], numbers: set[int]) -> list[str]:
    """The figures among `paths` (named figN_…) whose paper figure number N is in `numbers`;
    any other file is not one of ours and is left out."""
    out = []
    for p in paths:
        m = re.fullmatch(r"fig(\d+)_.*\.png", p.name)
        if m and int(m.group(1)) in numbers:
            out.append(_img(p))
    return out


def _fmt(x) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.4g}"
    return html.escape(str(x))


def _table(head: list[str], rows: Sequence[Sequence[Any]]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


CSS = """body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0;max-width:100%}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f3f3f3}img{max-width:100%}h2{border-bottom:1px solid #ddd;margin-top:2em}
.note{color:#555;font-size:90%}"""


def _provenance(folder: Path) -> str:
    p = folder / "results" / "provenance.json"
    prov = json.loads(p.read_text(encoding="utf-8")) if p.is_file() else {}
    keys = ("vivrig_version", "git_commit", "date_utc", "command", "rig_file", "rig_sha256", "host", "python")
    rows = [[k, prov.get(k, "not recorded")] for k in keys]
    return "<h2>Provenance</h2>" + _table(["", "value"], rows)


def _headline(head: dict) -> list[str]:
    """The headline table: misses first, in a short "where we differ" section with reasons."""
    rows, misses = [], []
    for key, v in head.items():
        r = reading(key)
        ratio, flag = verdict(r, v["ours"], v["paper"])
        row = [r.name, r.unit, v["ours"], v["paper"], r.source, ratio, tolerance_text(r), flag]
        rows.append((flag != MISS, row))
        if flag == MISS:
            why = html.escape(r.why_miss or "no reason recorded")
            said = f"ours {_fmt(v['ours'])}, the paper's {_fmt(v['paper'])}"
            misses.append(f"<li>{html.escape(r.name)}: {said}. {why}</li>")
    out = ["<h2>Where we differ from the paper</h2>"]
    out.append(f"<ul>{''.join(misses)}</ul>" if misses else "<p>Nowhere, within the stated tolerances.</p>")
    out.append("<h2>Headline: ours beside the paper</h2>")
    head_cols = ["quantity", "unit", "ours", "paper", "paper's value", "ours / paper", "agrees if", "verdict"]
    out.append(_table(head_cols, [row for _, row in sorted(rows, key=lambda x: x[0])]))
    return out


def _fidelity_card(free: list[dict]) -> str:
    """The water model's known deviations from the literature (docs/fluid-models.md), with how
    many of this folder's free-vibration runs fall in each one's region."""
    from vivrig.config import reference_rig
    from vivrig.experiments.fidelity_card import applies, card, conditions_of, measured

    d = reference_rig().cylinder.D  # the demo's rig
    hits: dict[str, int] = {}
    for r in free:
        consts = {"m_star": r["structure.m_star"], "omega_n": r["omega_n"], "U": r["tow.speed_m_s"], "D": d}
        for key in applies(conditions_of("free", consts, False)):
            hits[key] = hits.get(key, 0) + 1
    rows = [[e["feature"], e["condition"], e["twin"], e["literature"], e["source"], e["region"],
             f"{hits.get(e['key'], 0)} of {len(free)}"] for e in card()]  # fmt: skip
    head = ["feature", "measured at", "the twin", "literature", "source", "a run is warned of it in",
            "this folder's free runs in it"]  # fmt: skip
    note = (
        "<p class=note>Where the twin's water is known to differ from published experiments, measured "
        f"on {html.escape(measured()['measured_on'])} (<code>benchmarks/run.py fidelity-card</code>). "
        "A rehearsal inside one of these regions should be read against its row; "
        "<code>vivrig analyze</code> warns of each for a run in its region.</p>"
    )
    cells = _table(head, rows).replace("<td>", '<td style="text-align:left">')
    return "<h2>What the twin's water cannot tell you (fidelity card)</h2>" + note + cells


def build_report(folder: Path) -> Path:
    """The report of a demo folder; results that are not the shape this vivrig writes are
    refused with the file to rerun, never half drawn."""
    res = load_results(folder)
    try:
        return _build(folder, res)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as err:
        raise DataError(
            f"{folder}/results: results of the wrong shape for vivrig {__version__} "
            f"({type(err).__name__}: {err}); rerun `vivrig demo --out {folder}`"
        ) from None


def _build(folder: Path, res: dict) -> Path:

    figdir = folder / "figures"
    figs = write_all(res, figdir)
    parts = [
        f"<h1>vivrig report: the paper's evaluation on the twin</h1><p class=note>vivrig {__version__}; "
        f"folder {html.escape(str(folder))}. Stars in the figures mark values the paper states.</p>"
    ]
    parts.append(_provenance(folder))
    parts += _headline(headline(folder))
    if res.get("free") or res.get("forced"):
        parts.append(_fidelity_card(res.get("free") or []))
    if "design" in res:
        parts.append("<h2>Design (Figs. 3–5)</h2>")
        rows = []
        for comp, d in res["design"].items():
            pr, m = d["prediction"], d["margins"]
            rows.append(
                [
                    comp,
                    max(abs(x) for x in pr["delta_zeta"]),
                    pr["fit"]["slope_s_per_rad"],
                    m.get("gain_margin_db"),
                    m.get("modulus_margin"),
                ]
            )
        parts.append(
            _table(
                [
                    "compensation",
                    "max |δζ| 2–8 rad/s",
                    "δζ slope [s/rad]",
                    "gain margin [dB]",
                    "modulus margin (min |1 + L|)",
                ],
                rows,
            )
        )
        if all(d["margins"].get("phase_margin_deg") is None for d in res["design"].values()):
            parts.append(
                "<p class=note>No phase margin: the loop gain |L| stays below 1 at every frequency for "
                "every design, so there is no crossover to read one at (docs/design.md, Margins); the "
                "modulus margin gives the distance to instability instead.</p>"
            )
        parts += _imgs(sorted(figdir.glob("fig*.png")), {3, 4, 5})
    if "freqresp" in res:
        fr = res["freqresp"]
        parts.append("<h2>Frequency response in air (Figs. 6–8)</h2>")
        parts.append(
            _table(
                ["controller", "δζ slope [ms/rad]", "intercept", "max |ζ_s − model|", "runs"],
                [
                    [
                        c,
                        fr[c]["fit"]["slope_s_per_rad"] * 1e3,
                        fr[c]["fit"]["intercept"],
                        fr[c]["max_abs_measured_minus_model"],
                        len(fr[c]["points"]),
                    ]
                    for c in fr
                ],
            )
        )
    if "correction" in res:
        c = res["correction"]
        parts.append("<h2>Damping correction: target ζ_s = 0.018 (paper: 0.018 ± 0.003)</h2>")
        parts.append(
            _table(
                ["controller", "ω_f [rad/s]", "ζ_c commanded", "ζ_s measured"],
                [[k["compensation"], k["omega_f"], k["zeta_c"], k["zeta_s"]] for k in c["known_forcing"]],
            )
        )
        fv = c["free_vibration"]
        parts.append(
            _table(
                ["free vibration in water", "runs with motion", "mean ζ_s", "max |ζ_s − 0.018|"],
                [
                    [fv[k]["method"], len(fv[k]["zeta_s"]), fv[k]["mean"], fv[k]["max_error"]]
                    for k in ("uncorrected", "paper", "auto")
                ],
            )
        )
    if "pluck" in res:
        parts.append("<h2>Pluck tests in air</h2>")
        parts.append(
            _table(
                [
                    "controller",
                    "ζ_c",
                    "ζ measured (log decrement)",
                    "ζ of the dominant poles",
                    "ζ − ζ_c",
                    "cycles",
                ],
                [
                    [
                        r["compensation"],
                        r["zeta_c"],
                        r["zeta_measured"],
                        r["zeta_model"],
                        r["discrepancy"],
                        r["cycles"],
                    ]
                    for r in res["pluck"]
                ],
            )
        )
    parts += _imgs(figs, {6, 7, 8})
    if "free" in res:
        parts.append("<h2>Free vibration in water (Figs. 9–14)</h2>")
        pk = peaks(res["free"])
        parts.append(
            _table(
                ["ζ_s", "peak A/D", "at V_rm", "peak C_lv", "at V_rm"],
                [[z, p["A_D"], p["V_rm_at_peak"], p["C_lv"], p["V_rm_at_C_lv"]] for z, p in pk.items()],
            )
        )
        parts += _imgs(figs, {9, 10, 11, 12, 13, 14})
    if "forced" in res:
        fo = res["forced"]
        parts.append("<h2>Forced vibration and the free–forced comparison (Fig. 15)</h2>")

        parts.append(
            _table(
                ["V_r", "C_lv = 0 at A/D", "paper", "free A/D at V_rm = V_r"],
                [
                    [float(v), a, paper_values.FORCED_ZERO_CROSSING.get(float(v)), fo["free_at_v_r"].get(v)]
                    for v, a in fo["zero_crossing"].items()
                ],
            )
        )
        parts += _imgs(figs, {15})
    if "structures" in res:
        parts += _structures_section(res["structures"], figdir)
    if "timing" in res:
        parts.append("<h2>Run time</h2>")
        parts.append(_table(["stage", "wall [s]"], [[k, v] for k, v in res["timing"].items()]))
    doc = "<!doctype html><html><head><meta charset=utf-8><title>vivrig report</title>"
    doc += f"<style>{CSS}</style></head>"
    doc += "<body>" + "\n".join(parts) + "</body></html>"
    out = folder / "report.html"
    out.write_text(doc, encoding="utf-8")
    return out


def _two_axis_rows(ta: dict) -> list[list]:
    """The two-axis checks (docs/structures.md, "Two axes") as rows of the structures table."""
    rows: list[list] = []
    for p in ta["ideal_plucks"]:
        for axis in ("y", "x"):
            a = p[axis]
            what = f"two axes, f_x/f_y = {p['ratio']:g}, ideal twin: {axis} pluck ω_d (ω_n), ζ (ζ_c 0.01)"
            got = f"{_fmt(a['omega_d'])} ({_fmt(a['omega_n'])}), {_fmt(a['zeta'])}"
            rows.append([what, got, "|δζ| < 5e-4"])
    for p in ta["plucks"]:
        what = f"two axes, f_x/f_y = {p['ratio']:g}: cross-talk, y pluck on x and x pluck on y"
        rows.append([what, f"{_fmt(p['y']['cross_talk'])}, {_fmt(p['x']['cross_talk'])}", "< 0.01"])
    for key in ("figure_eight", "crescent"):
        o = ta[key]
        what = f"forced (2ω, ω), θ = {o['set_phase_deg']:g}°: shape, f_x/f_y, θ"
        rows.append([what, f"{o['shape']}, {_fmt(o['f_x_over_f_y'])}, {_fmt(o['phase_deg'])}°", "—"])
    for o in ta["water"]:
        what = f"water, m* = {o['m_star']:g}, f_x = 2f_y: A_y/D (one axis), A_x/D (predicted), shape"
        got = (
            f"{_fmt(o['A_y_D'])} ({_fmt(o['one_axis_A_y_D'])}), {_fmt(o['A_x_D'])} "
            f"({_fmt(o['predicted_A_x_D'])}), {o['shape']}"
        )
        rows.append([what, got, "—"])
    return rows


def _structures_section(st: dict, figdir: Path) -> list[str]:
    """The nonlinear structures' checks (docs/structures.md) and their figures."""
    hard, soft, lock = st["duffing_hardening"], st["duffing_softening"], st["lock_in"]
    rows: list[list[Any]] = [
        ["Duffing backbone, hardening: max |ω/ω₀√(1+¾αA²) − 1|", hard["max_error_first_order"], 0.01],
        ["Duffing backbone, softening", soft["max_error_first_order"], 0.01],
        ["undamped Duffing, energy lost over 50 cycles as ζ (linear beside it)",
         f"{_fmt(st['energy_zeta_duffing'])} ({_fmt(st['energy_zeta_linear'])})", "within 1.5e-4"],
        ["piecewise spring: max |period / exact − 1|", st["piecewise"]["max_error"], 0.005],
        ["quadratic damping c₂ = 5 N·s²/m², fitted", st["quadratic"]["fitted"], "within 3 %"],
        ["Coulomb friction F_c = 0.3 N, fitted", st["coulomb"]["fitted"], "within 3 %"],
        ["harvester in water: fluid power / (structural + harvester) power",
         st["harvester_in_water"]["fluid_over_damping_power"], "within 2 %"],
        ["lock-in, hardening: peak shift in V_rn (predicted)",
         f"{_fmt(lock['hardening']['collapse']['peak_shift'])} "
         f"({_fmt(lock['hardening']['collapse']['predicted_peak_shift'])})", "—"],
        ["lock-in, hardening: rms A/D off the linear curve against V_rn, V_r,eq",
         f"{_fmt(lock['hardening']['collapse']['rms_against_V_rn'])}, "
         f"{_fmt(lock['hardening']['collapse']['rms_against_V_r_eq'])}", "—"],
    ]  # fmt: skip
    if st.get("two_axis"):
        rows += _two_axis_rows(st["two_axis"])
    figs = [figdir / n for n in ("structures_backbone.png", "structures_lock_in.png", "structures_orbit.png")]
    return [
        "<h2>Nonlinear virtual structures (docs/structures.md)</h2>",
        _table(["check", "result", "target"], rows),
        *[_img(p) for p in figs if p.is_file()],
    ]
