"""A campaign file's `[adaptive]` table: the parameters and their ranges, the quantity learned,
the goal, the budget, the batch and the seed (docs/campaigns.md, "Adaptive campaigns").

[adaptive]
learn = "C_lv"                 # any per-run result of the analysis (vivrig.analysis.SUMMARY_KEYS)
goal = "contour"               # "map", "contour" (the level set learn = level) or "maximum"
level = 0.0
budget = 60                    # runs at most
batch = 2                      # runs chosen together (one per worker)
seed = 1
[adaptive.parameters]
A_star = [0.1, 1.2]            # a range: A* = A/D, sets forcing.amplitude
V_r = [4.0, 8.0]               # V_r = 2πU/(ωD), sets forcing.omega_rad_s
"structure.zeta_c" = { values = [0.01, 0.05] }   # a dotted key, here with two values only

Three reduced parameters are named as the paper does and set the experiment key they stand for
from the tow speed U and the diameter D of the resolved configuration; every other name is a
dotted experiment key, set as given.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from vivrig.analysis.coefficients import SUMMARY_KEYS

# name -> (the experiment key it sets, the mode it belongs to, what it means)
REDUCED = {
    "A_star": ("forcing.amplitude", "forced", "A* = A/D: forcing.amplitude = A*·D"),
    "V_r": ("forcing.omega_rad_s", "forced", "V_r = 2πU/(ωD): forcing.omega_rad_s = 2πU/(V_r·D)"),
    "V_rn": ("structure.omega_n", "free", "V_rn = 2πU/(ω_n D): structure.omega_n = 2πU/(V_rn·D)"),
}


def to_key_value(name: str, value: float, speed: float, diameter: float) -> tuple[str, float]:
    """The experiment key a parameter sets and its value there (SI)."""
    if name == "A_star":
        return REDUCED[name][0], value * diameter
    if name in ("V_r", "V_rn"):
        return REDUCED[name][0], 2 * math.pi * speed / (value * diameter)
    return name, value


class Parameter(BaseModel):
    """One dimension of the domain: a range [lo, hi] (optionally searched in log) or a list
    of the values allowed."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    range: list[float] | None = None  # [lo, hi]
    values: list[float] | None = None
    log: bool = False

    @model_validator(mode="after")
    def _one_form(self) -> Parameter:
        if (self.range is None) == (self.values is None):
            raise ValueError("give either range = [lo, hi] or values = [v1, v2, …]")
        if self.range is not None:
            if len(self.range) != 2:
                raise ValueError(f"range = {self.range}: allowed two numbers, [lo, hi]")
            lo, hi = self.range
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"range = [{lo}, {hi}]: allowed finite lo < hi")
            if self.log and lo <= 0:
                raise ValueError(f"range = [{lo}, {hi}] with log = true: allowed lo > 0")
        if self.values is not None:
            if len(self.values) < 2 or len(set(self.values)) != len(self.values):
                raise ValueError("values: allowed two or more distinct values (one value belongs in `set`)")
            if self.log:
                raise ValueError("log = true applies to a range, not to values")
        return self

    @property
    def bounds(self) -> tuple[float, float]:
        if self.range is not None:
            return self.range[0], self.range[1]
        assert self.values is not None
        return min(self.values), max(self.values)


class AdaptiveSpec(BaseModel):
    """The `[adaptive]` table of a campaign file."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    parameters: dict[str, Parameter]
    learn: str
    goal: Literal["map", "contour", "maximum"] = "map"
    level: float = 0.0
    budget: Annotated[int, Field(ge=2, le=10_000)] = 50
    batch: Annotated[int, Field(ge=1, le=64)] = 1
    seed: Annotated[int, Field(ge=0)] = 1
    initial: Annotated[int, Field(ge=2)] | None = None  # the space-filling start; default 2·d + 2
    target: Annotated[float, Field(gt=0)] | None = None  # stop early once the accuracy reaches it
    max_trip_probability: Annotated[float, Field(gt=0, le=1)] = 0.3
    grid: Annotated[int, Field(ge=5, le=401)] = 61  # points per range in the map written out

    @field_validator("parameters", mode="before")
    @classmethod
    def _shorthand(cls, v: object) -> object:
        # A_star = [0.1, 1.2] is a range; the table form says range or values explicitly
        if isinstance(v, dict):
            return {k.strip(): ({"range": p} if isinstance(p, list) else p) for k, p in v.items()}
        return v

    @field_validator("parameters")
    @classmethod
    def _some(cls, v: dict[str, Parameter]) -> dict[str, Parameter]:
        if not v:
            raise ValueError("no parameters: give at least one, e.g. A_star = [0.1, 1.2]")
        if len(v) > 6:
            raise ValueError(f"{len(v)} parameters: allowed at most 6 (a GP over more needs far more runs)")
        for name in v:
            if name not in REDUCED and "." not in name:
                raise ValueError(
                    f"parameters.{name}: allowed a dotted experiment key (e.g. structure.m_star) "
                    f"or one of {', '.join(REDUCED)}"
                )
        keys = [REDUCED[n][0] if n in REDUCED else n for n in v]
        dup = {k for k in keys if keys.count(k) > 1}
        if dup:
            raise ValueError(f"parameters: {', '.join(sorted(dup))} is set twice; give it once")
        return v

    @field_validator("learn")
    @classmethod
    def _known(cls, v: str) -> str:
        extra = ("A_x_D", "x_mean_D", "f_x_over_f_y", "theta_deg")  # two-axis runs
        if v not in SUMMARY_KEYS + extra:
            raise ValueError(
                f"{v!r}: allowed one of the analysis's results: {', '.join(SUMMARY_KEYS + extra)}"
            )
        return v

    @model_validator(mode="after")
    def _sizes(self) -> AdaptiveSpec:
        if self.initial_runs > self.budget:
            raise ValueError(f"initial = {self.initial_runs} exceeds budget = {self.budget}")
        return self

    @property
    def initial_runs(self) -> int:
        return self.initial if self.initial is not None else 2 * len(self.parameters) + 2

    def keys(self) -> list[str]:
        """The experiment key each parameter sets, in order."""
        return [REDUCED[n][0] if n in REDUCED else n for n in self.parameters]
