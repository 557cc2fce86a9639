"""The water model's fidelity card: where the twin's water is known to differ from published
experiments, in numbers, so that a researcher knows what a rehearsal on the twin can and
cannot tell them (docs/fluid-models.md, "Fidelity card").

Each entry names the feature, the condition it was measured at, the literature's value with
its source, and the region of conditions it concerns. The twin's values are measured by
`measure()` (`benchmarks/run.py fidelity-card`) and shipped as `fidelity_card.json` beside this
module, with the date and the vivrig version that measured them; a system test measures them
again and holds the file to them. A record made in simulated water carries the card and the
entries its run falls in (the `water_fidelity` attribute, docs/run-format.md), the report
prints the card, and `vivrig analyze` warns where a run falls in an entry's region
(`vivrig.analysis.fidelity`).

A region is where the deviation was measured, widened only as far as the measurements and the
literature support (the mass ratios measured, the published end of synchronization), so a
warning means the twin is known to differ there, not that it might.

Conditions are in the experiments' convention: U* = U/(f_N D), f_N the natural frequency in
water with the potential added mass C_A = 1 (`vivrig.experiments.water_features`).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from vivrig.experiments.water_features import C_A, synchronization_end

CARD_FILE = "fidelity_card.json"


@dataclass(frozen=True)
class Conditions:
    """What an entry's region is judged on: the run's mode, m*, U* in water, forced V_r and
    A/D, and whether it moves two axes."""

    mode: str
    m_star: float
    u_star: float
    two_axis: bool = False
    v_r: float | None = None
    a_d: float | None = None


@dataclass(frozen=True)
class Entry:
    """A known deviation of the twin's water from a published experiment."""

    key: str
    feature: str
    condition: str  # where the twin's value below was measured
    literature: str
    source: str
    region_text: str  # the conditions it concerns, in words
    region: Callable[[Conditions], bool]


def _past_end(c: Conditions) -> bool:
    return c.u_star > synchronization_end(c.m_star)


ENTRIES: tuple[Entry, ...] = (
    Entry("initial_branch", "no initial branch: the response rises straight onto the upper branch",
          "free, rig free, m* = 2.4, ζ = 0.002, U* = 4.0 and 4.5, from rest",
          "initial branch A* ≈ 0.3–0.4 up to U* ≈ 4.5–5, then a hysteretic jump to the upper branch",
          "Khalak & Williamson (1999), m* = 2.4, m*ζ = 0.013", "free vibration, m* ≤ 3, U* 3.5–5",
          lambda c: c.mode == "free" and c.m_star <= 3 and 3.5 <= c.u_star <= 5.0),
    Entry("light_desynchronization", "light structures do not desynchronize",
          "free, rig free, m* = 1.0, ζ = 0.002, U* = 25 and 30",
          "synchronization ends near U* ≈ 19 at m* = 1 (9.25 √((m* + 1)/(m* − 0.54))), A* ≈ 0 beyond",
          "Govardhan & Williamson (2002)", "free vibration, m* < 2.4, U* past the published end",
          lambda c: c.mode == "free" and c.m_star < 2.4 and _past_end(c)),
    Entry("quiet_wake", "the wake does not go quiet past lock-in",
          "free, rig free, m* = 2.4 and 4, ζ = 0.002, U* = 14",
          "A* < 0.1 past the end of synchronization",
          "Khalak & Williamson (1999); Govardhan & Williamson (2000)",
          "free vibration, 2.4 ≤ m* ≤ 4, U* past the published end",
          lambda c: c.mode == "free" and 2.4 <= c.m_star <= 4 and _past_end(c)),
    Entry("heavy_from_rest", "heavy structures started from rest lose the lower branch",
          "free, rig free, m* = 20, ζ = 0.002, U* = 8.5 and 9, from rest",
          "the lower branch lasts to U* ≈ 9.6 at m* = 20, A* ≈ 0.6",
          "Govardhan & Williamson (2000, 2002); Khalak & Williamson (1999)",
          "free vibration, m* ≥ 15, U* from 0.8 of the published end to the end",
          lambda c: c.mode == "free" and c.m_star >= 15
          and 0.8 * synchronization_end(c.m_star) <= c.u_star <= synchronization_end(c.m_star)),
    Entry("forced_clv", "forced motion's C_lv is too high",
          "forced, the shipped vcta/forced.toml (Re ≈ 19 000), A/D = 0.4, V_r = 5.5",
          "C_lv at most 0.5–0.6 (Re 4 000)", "Morse & Williamson (2009)",
          "forced motion, 5 ≤ V_r ≤ 6.5, 0.2 ≤ A/D ≤ 0.8",
          lambda c: c.mode == "forced" and c.v_r is not None and c.a_d is not None
          and 5.0 <= c.v_r <= 6.5 and 0.2 <= c.a_d <= 0.8),
    Entry("two_axis_super_upper", "two axes have no super-upper branch",
          "free, two axes, m* = 4, f_x = f_y, ζ = 0.005, V_rn ≈ 6 (vcta/tow.toml)",
          "A_y up to ≈ 1.5 D and A_x ≈ 0.3 D, a figure-eight at f_x = 2 f_y",
          "Jauvtis & Williamson (2004), m* < 6", "free vibration on two axes, m* < 6",
          lambda c: c.mode == "free" and c.two_axis and c.m_star < 6),
)  # fmt: skip


@functools.cache
def measured() -> dict[str, Any]:
    """The shipped measurements: {"measured_on", "version", "command", "twin": {key: {...}}},
    read once per process (every water run's record carries them). Not to be changed."""
    text = resources.files("vivrig.experiments").joinpath(CARD_FILE).read_text(encoding="utf-8")
    return json.loads(text)


def card() -> list[dict[str, Any]]:
    """Every entry with the twin's measured value beside the literature's."""
    twin = measured()["twin"]
    return [
        {"key": e.key, "feature": e.feature, "condition": e.condition, "literature": e.literature,
         "source": e.source, "twin": twin[e.key]["text"], "region": e.region_text}
        for e in ENTRIES
    ]  # fmt: skip


def conditions_of(
    mode: str, constants: dict[str, float], two_axis: bool, forcing: dict | None = None
) -> Conditions:
    """A run's conditions from its record's constants (U, D, m*, ω_n) and, when forced, its
    forcing table (amplitude [m], ω [rad/s])."""
    m, w_n, u, d = constants["m_star"], constants["omega_n"], constants["U"], constants["D"]
    f_n = w_n / (2 * math.pi) * math.sqrt(m / (m + C_A))  # in water
    u_star = u / (f_n * d) if f_n > 0 and d > 0 else math.inf
    v_r = a_d = None
    if forcing and forcing.get("omega_rad_s"):
        v_r = 2 * math.pi * u / (float(forcing["omega_rad_s"]) * d)
        a_d = float(forcing.get("amplitude", 0.0)) / d
    return Conditions(mode, m, u_star, two_axis, v_r, a_d)


def applies(c: Conditions) -> list[str]:
    """The entries whose region holds the run's conditions."""
    return [e.key for e in ENTRIES if e.region(c)]


def record_attribute(c: Conditions) -> str:
    """The `water_fidelity` attribute of a record made in simulated water: the card, and the
    entries the run falls in."""
    return json.dumps({"card": card(), "applies": applies(c), "measured_on": measured()["measured_on"]})


# --- measuring the card (benchmarks/run.py fidelity-card) -----------------------------------


def _tows(folder: Path, points: tuple[tuple[float, float], ...]) -> dict[str, Any]:
    from vivrig.experiments.water_features import tow

    rows = [tow(folder, m, u) for m, u in points]
    a = [round(r["A_star"], 3) for r in rows]
    text = ", ".join(f"A* = {x:.2f} at m* = {m:g}, U* = {u:g}" for x, (m, u) in zip(a, points, strict=True))
    return {"A_star": a, "points": [list(p) for p in points], "text": text}


def _forced(folder: Path) -> dict[str, Any]:
    from vivrig.experiments.forced import run_series
    from vivrig.shipped import find

    rows = run_series(find("vcta/forced.toml"), folder / "forced", (5.5,), (0.4,), keep_records=False)
    c_lv = round(float(rows[0]["C_lv"]), 3)
    return {"C_lv": c_lv, "text": f"C_lv = {c_lv:.2f} at A/D = 0.4, V_r = 5.5"}


def _two_axis(folder: Path) -> dict[str, Any]:
    from vivrig.experiments.two_axis import equal_frequency_orbit

    o = equal_frequency_orbit(folder)
    a_y, a_x = round(float(o.A_y_D), 3), round(float(o.A_x_D), 4)
    return {"A_y_D": a_y, "A_x_D": a_x, "text": f"A_y = {a_y:.2f} D, A_x = {a_x:.3f} D at m* = 4, f_x = f_y"}


MEASURES: dict[str, Callable[[Path], dict[str, Any]]] = {
    "initial_branch": lambda f: _tows(f, ((2.4, 4.0), (2.4, 4.5))),
    "light_desynchronization": lambda f: _tows(f, ((1.0, 25.0), (1.0, 30.0))),
    "quiet_wake": lambda f: _tows(f, ((2.4, 14.0), (4.0, 14.0))),
    "heavy_from_rest": lambda f: _tows(f, ((20.0, 8.5), (20.0, 9.0))),
    "forced_clv": _forced,
    "two_axis_super_upper": _two_axis,
}


def measure(folder: Path, keys: tuple[str, ...] | None = None) -> dict[str, dict[str, Any]]:
    """The twin's value of each entry (of `keys`, or every one), measured now."""
    return {k: MEASURES[k](folder) for k in (keys or tuple(MEASURES))}
