"""Six features of the twin's water beside the published experiments they should reproduce,
each from rest and from a displaced start over two seeds (docs/fluid-models.md, "Six features
against the literature"; `benchmarks/run.py water-features`).

A feature is one quantity at one condition, with the published range and its source. It
*meets* the literature when every run lands within the range widened by 15 % for an amplitude
or a force coefficient, 5 % for a frequency (a range "< 0.1" widens to < 0.115). Free runs are
rig-free (`vivrig.experiments.water_features.tow`), in the experiments' convention U* = U/(f_N D)
with f_N in water. The forced coefficient and the two-axis orbit run on the reference rig's twin,
where a displaced start means nothing (a forced motion is prescribed) or is not offered (the
two-axis tow), so they run from rest only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vivrig.experiments.water_features import lower_branch_frequency, synchronization_end, tow

START_D = 1.0  # diameters: the displaced start, as `vivrig.experiments.start` takes it
SEEDS = (1, 2)
TOLERANCE = {"amplitude": 0.15, "frequency": 0.05}
Measure = Callable[[Path, int, float, tuple[str, ...]], float]  # (folder, seed, start [m], sets) → value


@dataclass(frozen=True)
class Feature:
    """One quantity at one condition, beside its published range [low, high]."""

    number: int  # the feature's number in docs/fluid-models.md's list
    key: str
    quantity: str
    condition: str
    low: float
    high: float
    source: str
    kind: str  # "amplitude" or "frequency": how far outside the range still meets
    measure: Measure
    displaced: bool = True  # whether a displaced start is meaningful

    def meets(self, value: float) -> bool:
        tol = TOLERANCE[self.kind]
        return self.low * (1 - tol) <= value <= self.high * (1 + tol)


def _tow(quantity: str, m_star: float, u_star: float, zeta: float = 0.002) -> Measure:
    """A rig-free tow's `quantity` ("A_star" or "f_star")."""

    def run(folder: Path, seed: int, start_m: float, sets: tuple[str, ...]) -> float:
        sets = (*sets, f"twin.start_displacement_m={start_m}")
        return tow(folder, m_star, u_star, zeta, seed=seed, sets=sets)[quantity]

    return run


def _a_star(m_star: float, u_star: float, zeta: float = 0.002) -> Measure:
    return _tow("A_star", m_star, u_star, zeta)


def _forced_c_lv(reynolds: float) -> Measure:
    """C_lv of the shipped forced experiment at A/D = 0.4, V_r = 5.5, with ν set for `reynolds`."""

    def run(folder: Path, seed: int, start_m: float, sets: tuple[str, ...]) -> float:
        from vivrig.experiments.forced import run_series
        from vivrig.shipped import find

        nu = 0.25 * 0.0762 / reynolds  # the shipped tow's U and D
        more = [*sets, f"seed={seed}", f'twin.truth={{"cylinder.nu"={nu}}}']
        rows = run_series(find("vcta/forced.toml"), folder / f"forced{seed}", (5.5,), (0.4,), sets=more,
                          keep_records=False)  # fmt: skip
        return float(rows[0]["C_lv"])

    return run


def _two_axis(which: str) -> Measure:
    """A_y/D or A_x/D of the shipped two-axis tow at m* = 4, f_x = f_y."""

    def run(folder: Path, seed: int, start_m: float, sets: tuple[str, ...]) -> float:
        from vivrig.experiments.two_axis import equal_frequency_orbit

        o = equal_frequency_orbit(folder, (*sets, f"seed={seed}"))
        return float(o.A_y_D if which == "y" else o.A_x_D)

    return run


def _past(m_star: float, factor: float) -> float:
    """U* a `factor` past the published end of synchronization (Govardhan & Williamson 2002)."""
    return round(factor * synchronization_end(m_star), 1)


FEATURES: tuple[Feature, ...] = (
    Feature(1, "initial_branch", "A*", "m* = 2.4, m*ζ = 0.013, U* = 4.5", 0.3, 0.4,
            "Khalak & Williamson (1999): the initial branch, before the hysteretic jump", "amplitude",
            _a_star(2.4, 4.5, 0.013 / 2.4)),
    Feature(2, "light_end_0.8", "A*", f"m* = 0.8, ζ = 0.002, U* = {_past(0.8, 1.25)}", 0.0, 0.1,
            "Govardhan & Williamson (2002): synchronization ends near U* = 24", "amplitude",
            _a_star(0.8, _past(0.8, 1.25))),
    Feature(2, "light_end_1.0", "A*", f"m* = 1.0, ζ = 0.002, U* = {_past(1.0, 1.25)}", 0.0, 0.1,
            "Govardhan & Williamson (2002): synchronization ends near U* = 19", "amplitude",
            _a_star(1.0, _past(1.0, 1.25))),
    Feature(2, "light_end_1.5", "A*", f"m* = 1.5, ζ = 0.002, U* = {_past(1.5, 1.25)}", 0.0, 0.1,
            "Govardhan & Williamson (2002): synchronization ends near U* = 15", "amplitude",
            _a_star(1.5, _past(1.5, 1.25))),
    Feature(2, "light_frequency_1.0", "f*", "m* = 1.0, ζ = 0.002, U* = 12 (lower branch)",
            lower_branch_frequency(1.0), lower_branch_frequency(1.0),
            "Govardhan & Williamson (2000): f*_lower = √((m* + 1)/(m* − 0.54))", "frequency",
            _tow("f_star", 1.0, 12.0)),
    Feature(3, "quiet_wake_2.4", "A*", "m* = 2.4, ζ = 0.002, U* = 14", 0.0, 0.1,
            "Khalak & Williamson (1999): almost no response past lock-in", "amplitude", _a_star(2.4, 14.0)),
    Feature(3, "quiet_wake_4", "A*", "m* = 4, ζ = 0.002, U* = 14", 0.0, 0.1,
            "Govardhan & Williamson (2000): almost no response past lock-in", "amplitude",
            _a_star(4.0, 14.0)),
    Feature(4, "forced_c_lv", "C_lv", "forced, A/D = 0.4, V_r = 5.5, Re = 4 000", 0.5, 0.6,
            "Morse & Williamson (2009)", "amplitude", _forced_c_lv(4000.0), displaced=False),
    Feature(5, "heavy_lower_branch", "A*", "m* = 20, ζ = 0.002, U* = 9", 0.55, 0.65,
            "Govardhan & Williamson (2000); Khalak & Williamson (1999): the lower branch to U* ≈ 9.6",
            "amplitude", _a_star(20.0, 9.0)),
    Feature(5, "feng", "A*", "m* = 248, m*ζ = 0.36, U* = 7", 0.3, 0.5,
            "Feng (1968), the 'Feng-type' initial and lower branches in Khalak & Williamson (1999)",
            "amplitude", _a_star(248.0, 7.0, 0.36 / 248.0)),
    Feature(6, "super_upper_y", "A_y/D", "two axes, m* = 4, f_x = f_y, V_rn ≈ 6", 1.3, 1.5,
            "Jauvtis & Williamson (2004), m* < 6: the super-upper branch", "amplitude", _two_axis("y"),
            displaced=False),
    Feature(6, "super_upper_x", "A_x/D", "two axes, m* = 4, f_x = f_y, V_rn ≈ 6", 0.25, 0.35,
            "Jauvtis & Williamson (2004): a figure-eight at f_x = 2 f_y", "amplitude", _two_axis("x"),
            displaced=False),
)  # fmt: skip


def measure(
    folder: Path,
    features: tuple[Feature, ...] = FEATURES,
    sets: tuple[str, ...] = (),
    diameter: float = 0.0762,
) -> list[dict[str, Any]]:
    """Every feature from rest and (where meaningful) from a displaced start, for each seed:
    the values, the published range and source, and whether every run meets it. `sets` try
    the model with other parameters (`water.KEY=VALUE`)."""
    rows = []
    for f in features:
        starts = {"rest": 0.0, **({"displaced": START_D * diameter} if f.displaced else {})}
        got = {name: [f.measure(folder, s, x, sets) for s in SEEDS] for name, x in starts.items()}
        every = [v for vs in got.values() for v in vs]
        rows.append({
            "feature": f.number, "key": f.key, "quantity": f.quantity, "condition": f.condition,
            "published": [f.low, f.high], "source": f.source, "seeds": list(SEEDS),
            **{name: [round(v, 4) for v in vs] for name, vs in got.items()},
            "meets": all(f.meets(v) for v in every),
            "spread": round(max(every) - min(every), 4),  # what the start and the seed change
            "off_by": round(max((max(v - f.high, f.low - v, 0.0) for v in every), default=0.0), 4),
        })  # fmt: skip
    return rows
