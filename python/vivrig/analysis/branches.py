"""The response branches of a free-vibration series: where the amplitude and the lift in
phase with the velocity peak, per target damping (the paper's Fig. 12)."""

from __future__ import annotations


def peaks(rows: list[dict]) -> dict[float, dict]:
    """Per target ζ: the run of largest A/D, and where C_lv peaks."""
    out = {}
    for z in sorted({r["zeta_target"] for r in rows}):
        ok = [r for r in rows if r["zeta_target"] == z and r.get("status") == "ok"]
        if not ok:
            continue
        a = max(ok, key=lambda r: r["A_D"])
        c = max(ok, key=lambda r: r["C_lv"])
        out[z] = {"A_D": a["A_D"], "V_rm_at_peak": a["V_rm"], "C_lv": c["C_lv"], "V_rm_at_C_lv": c["V_rm"]}
    return out
