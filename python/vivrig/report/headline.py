"""The headline numbers of a demo folder beside the paper's (summary.json, the report)."""

from __future__ import annotations

import json
from pathlib import Path

from vivrig import paper_values as paper
from vivrig.analysis.branches import peaks


def load_result(out: Path, name: str):
    """A stage's saved results (`results/<name>.json`), or None where it has not run."""
    p = out / "results" / f"{name}.json"
    return json.loads(p.read_text()) if p.is_file() else None


def _num(x) -> float | None:
    return None if x is None or x != x else float(x)


def _mid(band: tuple[float, float]) -> float:
    """A range's middle: the one number a range of the paper's text is shown as."""
    return (band[0] + band[1]) / 2


def headline(out: Path) -> dict[str, dict[str, float | None]]:
    """{name: {"ours": x, "paper": y}} from the saved results (None where a stage is missing)."""
    h: dict[str, dict[str, float | None]] = {}
    free = load_result(out, "free")
    if free:
        by_zeta = peaks(free)
        for z, p in by_zeta.items():
            h[f"peak_A_D_zeta_s_{z:g}"] = {"ours": _num(p["A_D"]), "paper": paper.PEAK_A_D.get(z)}
            h[f"peak_C_lv_zeta_s_{z:g}"] = {"ours": _num(p["C_lv"]), "paper": paper.PEAK_C_LV.get(z)}
        for z, p in by_zeta.items():  # where the peaks are, against where the paper's text puts them
            if z in paper.PEAK_A_D:
                a_d, c_lv = _mid(paper.PEAK_A_D_V_RM), _mid(paper.PEAK_C_LV_V_RM)
                h[f"peak_A_D_V_rm_zeta_s_{z:g}"] = {"ours": _num(p["V_rm_at_peak"]), "paper": a_d}
                h[f"peak_C_lv_V_rm_zeta_s_{z:g}"] = {"ours": _num(p["V_rm_at_C_lv"]), "paper": c_lv}
    fr = load_result(out, "freqresp")
    if fr:
        for comp, name in (("none", "paper_controller"), ("auto", "auto")):
            h[f"delta_zeta_slope_ms_per_rad_{name}"] = {
                "ours": _num(fr[comp]["fit"]["slope_s_per_rad"] * 1e3),
                "paper": paper.DELTA_ZETA_SLOPE_MS_PER_RAD,
            }
        for comp in ("none", "auto"):
            pts = [p for p in fr[comp]["points"] if p["omega_n"] == 5.0]
            if pts:
                worst = max(abs(p["zeta_s"] - p["zeta_c"]) for p in pts)
                h[f"max_abs_delta_zeta_air_omega_n_5_{comp}"] = {
                    "ours": _num(worst),
                    "paper": paper.MAX_ABS_DELTA_ZETA,
                }
    corr = load_result(out, "correction")
    if corr:
        fv = corr["free_vibration"]
        for comp, name in (("auto", "auto"), ("paper", "paper_method")):
            h[f"damping_correction_max_error_{name}"] = {
                "ours": _num(fv[comp]["max_error"]),
                "paper": paper.CORRECTION_SPREAD,
            }
        kf = [k for k in corr["known_forcing"] if k["compensation"] == "none"]
        if kf:
            h["damping_correction_known_forcing_max_error"] = {
                "ours": _num(max(abs(k["zeta_s"] - paper.CORRECTION_TARGET) for k in kf)),
                "paper": paper.CORRECTION_SPREAD,
            }
    pl = load_result(out, "pluck")
    if pl:
        for comp in ("none", "auto"):
            z0 = [r for r in pl if r["compensation"] == comp and r["zeta_c"] == 0.0]
            if z0:
                h[f"pluck_zeta_at_zeta_c_0_{comp}"] = {
                    "ours": _num(z0[0]["zeta_measured"]),
                    "paper": paper.PLUCK_ZETA_AT_ZERO,
                }
    fo = load_result(out, "forced")
    if fo:
        for v, a in fo["zero_crossing"].items():
            h[f"forced_zero_crossing_A_D_V_r_{float(v):g}"] = {
                "ours": _num(a),
                "paper": paper.FORCED_ZERO_CROSSING.get(float(v)),
            }
    return h
