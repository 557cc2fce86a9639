"""How each headline number is read against the paper: its name in words, its unit, where the
paper's value comes from (stated, read off a figure, or derived, and how), the test that says
whether we agree, its tolerance and why that tolerance (stated against the effect the row
measures), and the reason of a miss.

Three verdicts: "agrees" (inside the tolerance of the paper's value), "better than the paper"
(a row whose paper value is the paper's own error, spread or lag, and ours is no larger), and
"MISS".
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from vivrig import paper_values as paper

AGREES, BETTER, MISS = "agrees", "better than the paper", "MISS"


@dataclass(frozen=True)
class Reading:
    """How a headline number reads: name, unit, the paper's value's source, the rule and its
    tolerance with the reason for it, and why we miss where we do."""

    name: str
    unit: str
    source: str  # where the paper's value comes from
    # "close": |ours/paper − 1| ≤ tol; "band": lo ≤ ours ≤ hi; "no larger": |ours| ≤ |paper|
    rule: str
    tol: float = 0.0
    why_tol: str = ""  # the tolerance against the effect being measured
    why_miss: str = ""
    lo: float = 0.0
    hi: float = 0.0


FORCED_MISS = (
    "the twin's water model keeps the upper branch's excitation below the phase jump, so its "
    "forced map's slow edge is broader than the paper's: C_lv stays positive to A/D ≈ 1.2 at "
    'V_r = 5.5 (docs/fluid-models.md, "Against published measurements")'
)
SPREAD = "stated: ζ_s = 0.018 ± 0.003"
NEAREST = (
    "nearer the paper's value at this ζ_s than to its neighbours' (half the gap to each, the "
    "effect of damping the row must resolve; the paper's A/D at ζ_s = 0.01 and 0.02 differ by 4.5 %)"
)

# key pattern → Reading, `{0}` in its name standing for the pattern's group
RULES: list[tuple[str, Reading]] = [
    (r"peak_A_D_zeta_s_(.+)", Reading(
        "free vibration: peak A/D, ζ_s = {0}", "–", "read off Fig. 12", "band", why_tol=NEAREST)),
    (r"peak_C_lv_zeta_s_(.+)", Reading(
        "free vibration: peak C_lv, ζ_s = {0}", "–", "read off Fig. 12", "band", why_tol=NEAREST)),
    (r"peak_A_D_V_rm_zeta_s_(.+)", Reading(
        "free vibration: V_rm of the peak A/D, ζ_s = {0}", "–",
        'derived: "a little above V_rm = 5" and "peak … amplitudes … for V_r between 5.75 and 6" '
        "(paper_values.PEAK_A_D_V_RM)", "band", lo=paper.PEAK_A_D_V_RM[0], hi=paper.PEAK_A_D_V_RM[1],
        why_tol="the range the paper's two sentences give")),
    (r"peak_C_lv_V_rm_zeta_s_(.+)", Reading(
        "free vibration: V_rm of the peak C_lv, ζ_s = {0}", "–",
        'derived: "maximum at V_rm ≈ 5", within the quarter step the paper quotes V_r in '
        "(paper_values.PEAK_C_LV_V_RM)", "band", lo=paper.PEAK_C_LV_V_RM[0], hi=paper.PEAK_C_LV_V_RM[1],
        why_tol="the paper's ≈ at its own quarter-step precision")),
    (r"delta_zeta_slope_ms_per_rad_paper_controller", Reading(
        "δζ against ω_mod: slope, the paper's controller", "ms/rad",
        "derived: −τ/2 with τ = 1/W, W = 180 rad/s the lead that cancels it (Eqs. 31–32)", "close", 0.15,
        "0.42 ms/rad, a fifth of the 2.2 ms/rad the lead W removes (docs/design.md: −2.5 → −0.37): "
        "it tells lag from none")),
    (r"delta_zeta_slope_ms_per_rad_auto", Reading(
        "δζ against ω_mod: slope, auto compensation", "ms/rad",
        "the paper's controller's slope, derived as above: auto must be flatter", "no larger")),
    (r"max_abs_delta_zeta_air_omega_n_5_none", Reading(
        "frequency response in air, ω_n = 5 rad/s: max |ζ_s − ζ_c|, the paper's controller", "–",
        "read off Fig. 7 (about 0.02 over 2–8 rad/s)", "close", 0.25,
        "the paper's one significant figure (0.015–0.025)")),
    (r"max_abs_delta_zeta_air_omega_n_5_auto", Reading(
        "frequency response in air, ω_n = 5 rad/s: max |ζ_s − ζ_c|, auto", "–",
        "the paper's controller's, read off Fig. 7: auto must be smaller", "no larger")),
    (r"damping_correction_max_error_auto", Reading(
        "damping correction, free vibration in water: max |ζ_s − 0.018|, auto", "–", SPREAD, "no larger")),
    (r"damping_correction_max_error_paper_method", Reading(
        "damping correction, free vibration in water: max |ζ_s − 0.018|, the paper's method", "–", SPREAD,
        "no larger")),
    (r"damping_correction_known_forcing_max_error", Reading(
        "damping correction, known forcing in air: max |ζ_s − 0.018|", "–", SPREAD, "no larger")),
    (r"pluck_zeta_at_zeta_c_0_none", Reading(
        "pluck in air at ζ_c = 0: ζ by logarithmic decrement, the paper's controller", "–",
        "stated: about 0.002", "close", 0.20,
        "below the 50 % between the paper's two measures of it (0.002 by decrement, 0.003 by "
        "frequency response)")),
    (r"pluck_zeta_at_zeta_c_0_auto", Reading(
        "pluck in air at ζ_c = 0: |ζ|, auto", "–", "the paper's 0.002: auto must be nearer zero",
        "no larger")),
    (r"forced_zero_crossing_A_D_V_r_(.+)", Reading(
        "forced motion: A/D where C_lv crosses zero, V_r = {0}", "–", "read off Fig. 15", "close", 0.15,
        "below the paper's 20 % step between V_r = 6.0 and 6.25 (1.125 → 0.9)", FORCED_MISS)),
]  # fmt: skip

# the paper's peak values by ζ_s, for the "nearest" bands of the rows above
_PEAK_TABLES = {"peak_A_D_zeta_s_": paper.PEAK_A_D, "peak_C_lv_zeta_s_": paper.PEAK_C_LV}


def _nearest_band(table: dict[float, float], zeta: float) -> tuple[float, float]:
    """The values nearer `table[zeta]` than its neighbours' (half the gap each way; at an end of
    the table, the one gap there is on both sides)."""
    values = sorted(table.values())
    v = table[zeta]
    i = values.index(v)
    below = (v - values[i - 1]) / 2 if i > 0 else None
    above = (values[i + 1] - v) / 2 if i + 1 < len(values) else None
    below = below if below is not None else above
    above = above if above is not None else below
    return v - (below or 0.0), v + (above or 0.0)


def reading(key: str) -> Reading:
    """The reading of the headline number `key`."""
    for pattern, r in RULES:
        m = re.fullmatch(pattern, key)
        if m:
            r = replace(r, name=r.name.format(*m.groups()))
            for prefix, table in _PEAK_TABLES.items():
                if key.startswith(prefix) and float(m.group(1)) in table:
                    lo, hi = _nearest_band(table, float(m.group(1)))
                    r = replace(r, lo=lo, hi=hi)
            return r
    return Reading(key, "", "", "none")


def verdict(r: Reading, ours: float | None, paper_value: float | None) -> tuple[float | None, str]:
    """(ours/paper, "agrees" | "better than the paper" | "MISS" | "—")."""
    if ours is None or paper_value is None or paper_value == 0:
        return None, "—"
    ratio = ours / paper_value
    if r.rule == "close":
        return ratio, AGREES if abs(ratio - 1.0) <= r.tol else MISS
    if r.rule == "band":
        return ratio, AGREES if r.lo <= ours <= r.hi else MISS
    if r.rule == "no larger":
        return ratio, BETTER if abs(ours) <= abs(paper_value) else MISS
    return ratio, "—"


def tolerance_text(r: Reading) -> str:
    """The rule of `r` in words, with the reason for its tolerance, for the table's 'agrees if'
    column."""
    if r.rule == "close":
        rule = f"within {r.tol:.0%}"
    elif r.rule == "band":
        rule = f"{r.lo:.4g} ≤ ours ≤ {r.hi:.4g}"
    elif r.rule == "no larger":
        return "|ours| ≤ paper: better than the paper"
    else:
        return ""
    return f"{rule}: {r.why_tol}" if r.why_tol else rule
