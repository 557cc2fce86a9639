"""Campaign files: a test matrix over the dotted keys of one experiment.

experiment = "../examples/vcta/free.toml"   # relative to this file
set = ["fluid=water"]                         # fixed overrides for every run
repeats = 1                                   # each point this many times, seeds 1, 2, …
[matrix]                                      # the cartesian product of these lists
"structure.zeta_c" = [0.01, 0.02]
"structure.omega_n" = [3.0, 4.0, 5.0]
[analysis]                                    # vivrig.analysis.Options for every run
skip_s = 30.0
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from vivrig.campaign.adaptive_spec import AdaptiveSpec
from vivrig.campaign.jobs import Job
from vivrig.config import _format_validation_error, read_toml
from vivrig.errors import ConfigError

Scalar = float | int | str | bool


class AnalysisSpec(BaseModel):
    """A campaign file's `[analysis]` table: the `vivrig.analysis.Options` every run gets."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    skip_s: Annotated[float, Field(ge=0)] = 0.0
    min_cycles: Annotated[int, Field(ge=1)] = 5
    force_channel: Literal["lift", "f_ext"] | None = None  # None: from each record's mode
    cutoff_hz: Annotated[float, Field(gt=0)] | None = None


class CampaignSpec(BaseModel):
    """A campaign file (docs/campaigns.md): its name, experiment, fixed `set` overrides,
    repeats, the `[matrix]` of dotted keys and their lists or an `[adaptive]` table, and the
    analysis."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    name: str = "campaign"
    experiment: str
    set: list[str] = Field(default_factory=list)
    repeats: Annotated[int, Field(ge=1, le=1000)] = 1
    matrix: dict[str, list[Scalar]] = Field(default_factory=dict)
    analysis: AnalysisSpec = Field(default_factory=AnalysisSpec)
    adaptive: AdaptiveSpec | None = None

    @model_validator(mode="after")
    def _matrix_or_adaptive(self) -> CampaignSpec:
        if self.adaptive is not None and (self.matrix or self.repeats != 1):
            raise ValueError(
                "[adaptive] chooses the runs itself: give either [matrix] (with repeats) "
                "or [adaptive], not both"
            )
        return self

    @field_validator("matrix")
    @classmethod
    def _non_empty(cls, m: dict[str, list[Scalar]]) -> dict[str, list[Scalar]]:
        seen: dict[str, str] = {}
        for k, v in m.items():
            if not v:
                raise ValueError(f"matrix.{k}: an empty list; give at least one value")
            key = k.strip()
            if key in seen:
                raise ValueError(f"matrix: {k!r} and {seen[key]!r} are the same key; give it once")
            seen[key] = k
        return {k.strip(): v for k, v in m.items()}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    return repr(v)


def read_campaign(path: str | Path) -> tuple[CampaignSpec, Path]:
    """Read and check a campaign file; returns it and its experiment's path. Errors name the
    key and what is allowed."""
    p = Path(path)
    try:
        spec = CampaignSpec.model_validate(read_toml(p))
    except ValidationError as err:
        raise ConfigError(_format_validation_error(str(p), err, CampaignSpec)) from None
    exp = (p.parent / spec.experiment).resolve()
    if not exp.is_file():
        raise ConfigError(f"{p}: experiment: {exp} does not exist")
    return spec, exp


def load_campaign(path: str | Path) -> tuple[CampaignSpec, list[Job]]:
    """Read and check a campaign file; returns it and its jobs, the cartesian product of the
    matrix (times the repeats, seeded 1, 2, …); an adaptive campaign has none until it runs
    (`load_adaptive`)."""
    spec, exp = read_campaign(path)
    if spec.adaptive is not None:
        return spec, []
    keys = list(spec.matrix)
    jobs = []
    for values in itertools.product(*(spec.matrix[k] for k in keys)):
        point = [f"{k}={_toml_value(v)}" for k, v in zip(keys, values, strict=True)]
        for r in range(spec.repeats):
            seed = [f"seed={r + 1}"] if spec.repeats > 1 else []
            short = [f"{k.rsplit('.', 1)[-1]}={_toml_value(v)}" for k, v in zip(keys, values, strict=True)]
            label = " ".join(short + seed) or "run"
            jobs.append(Job(label, str(exp), (*spec.set, *point, *seed), spec.analysis.model_dump()))
    return spec, jobs


def load_adaptive(path: str | Path, budget: int | None = None):
    """An adaptive campaign file as its spec and `vivrig.campaign.adaptive.Problem`; `budget`
    (`--budget`) replaces the file's adaptive.budget."""
    from vivrig.campaign.adaptive import Problem

    spec, exp = read_campaign(path)
    if spec.adaptive is None:
        raise ConfigError(f"{path}: no [adaptive] table; this campaign runs its [matrix]")
    a = spec.adaptive
    if budget is not None:
        try:
            a = AdaptiveSpec.model_validate(a.model_dump() | {"budget": budget})
        except ValidationError as err:
            raise ConfigError(_format_validation_error(f"--budget {budget}", err, AdaptiveSpec)) from None
    return spec, Problem(a, str(exp), tuple(spec.set), spec.analysis.model_dump())
