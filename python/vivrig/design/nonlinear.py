"""Virtual structures beyond the linear spring: what the experiment's `[structure.spring]`
and `[structure.damper]` make of the designed structure, and its equivalent linear structure
at an amplitude (docs/structures.md).

    M ÿ + d(ẏ) + r(y) = F_s

The compensation around the structure is the linear design's, unchanged. The loop integrates
r and d itself (`crates/vivrig-core/src/nonlinear.rs`); this module evaluates them through
the same code (`_core.structure_forces`), so what the design predicts and what the loop runs
cannot disagree.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from scipy.interpolate import PchipInterpolator

from vivrig import _core
from vivrig.design.structure import SimulatedStructure
from vivrig.errors import ConfigError

if TYPE_CHECKING:
    from vivrig._core_types import StructureConfigNonlinear
    from vivrig.config import Rig
    from vivrig.runtime.experiment import Experiment, StructureSpec

QUADRATURE_POINTS = 256  # per cycle, for the describing function: exact for harmonics below 128


@dataclass(frozen=True)
class Table:
    """A tabulated law through its CSV's rows: a monotone cubic (scipy's PCHIP) with its
    knot slopes, which the loop evaluates as the same cubic Hermite curve."""

    x: np.ndarray
    force: np.ndarray
    slope: np.ndarray
    source: str

    def core(self, abscissa: str) -> dict[str, list[float]]:
        return {abscissa: self.x.tolist(), "force": self.force.tolist(), "slope": self.slope.tolist()}


def read_table(path: Path, columns: tuple[str, str], what: str) -> Table:
    """A two-column CSV with the header `columns`; every defect is a `ConfigError` naming it."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"{what}: cannot read {path} ({err.strerror or err})") from None
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    head = tuple(c.strip() for c in rows[0]) if rows else ()
    if head != columns:
        raise ConfigError(f"{what}: {path}: the header must be {','.join(columns)} (found {','.join(head)})")
    values = []
    for i, r in enumerate(rows[1:], start=2):
        try:
            pair = [float(c) for c in r]
        except ValueError:
            raise ConfigError(f"{what}: {path}, line {i}: {r} is not two numbers") from None
        if len(pair) != 2 or not all(math.isfinite(c) for c in pair):
            raise ConfigError(f"{what}: {path}, line {i}: {r} must be two finite numbers")
        values.append(pair)
    if len(values) < 3:
        raise ConfigError(f"{what}: {path}: {len(values)} rows; a table needs at least 3")
    x, f = np.array(values).T
    if np.any(np.diff(x) <= 0):
        raise ConfigError(f"{what}: {path}: {columns[0]} must increase strictly down the table")
    slope = PchipInterpolator(x, f).derivative()(x)
    return Table(x=x, force=f, slope=slope, source=str(path))


@dataclass(frozen=True)
class NonlinearStructure:
    """The structure as the loop runs it: its mass and the core's spring and damper."""

    mass: float
    spring: dict
    damper: dict

    def config(self) -> StructureConfigNonlinear:
        """The law's `structure`, as the core takes it (the core checks the spring and damper)."""
        return cast(
            "StructureConfigNonlinear",
            {"kind": "nonlinear", "mass": self.mass, "spring": self.spring, "damper": self.damper},
        )

    def forces(self, y: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """r(y), r'(y), d(v), d'(v) as the loop evaluates them [N, N/m, N, N·s/m]."""
        y, v = np.asarray(y, dtype=float).ravel(), np.asarray(v, dtype=float).ravel()
        r, dr, d, dd = _core.structure_forces(self.config(), y, v)
        return np.asarray(r), np.asarray(dr), np.asarray(d), np.asarray(dd)

    def restoring(self, y: float) -> float:
        return float(self.forces(np.array([y]), np.zeros(1))[0][0])

    def equivalent(self, amplitude: float, omega: float) -> tuple[float, float]:
        """The describing function at y = A cos ωt: the stiffness k_eq [N/m] and damping c_eq
        [N·s/m] of the linear structure whose force has the same first harmonic."""
        th = 2.0 * math.pi * np.arange(QUADRATURE_POINTS) / QUADRATURE_POINTS
        y, v = amplitude * np.cos(th), -amplitude * omega * np.sin(th)
        r, _, d, _ = self.forces(y, v)
        k_eq = 2.0 * float(np.mean(r * np.cos(th))) / amplitude
        c_eq = -2.0 * float(np.mean(d * np.sin(th))) / (amplitude * omega)
        return k_eq, c_eq


def harvester_damping(spec: StructureSpec, st: SimulatedStructure) -> float:
    """c_h = 2 ζ_h ω_n M [N·s/m]."""
    return 2.0 * spec.damper.zeta_harvester * st.omega_n * st.M


def nonlinear_structure(
    exp: Experiment, st: SimulatedStructure, law_mass: float, tables: dict[str, Table]
) -> NonlinearStructure:
    """The experiment's structure on the designed one: k₁ = K and the linear damping B stay
    the design's; the law's mass is the design's (M − M̂_c under `auto`)."""
    sp, dm = exp.structure.spring, exp.structure.damper
    k1 = st.K
    if sp.kind == "linear":
        spring: dict = {"kind": "linear", "stiffness": k1}
    elif sp.kind == "cubic":
        spring = {"kind": "cubic", "k1": k1, "k3": k1 * sp.k3_over_k1_per_m2}
    elif sp.kind == "piecewise":
        spring = {"kind": "piecewise", "breaks": list(sp.breaks_m),
                  "stiffness": [k1 * r for r in sp.stiffness_ratios]}  # fmt: skip
    else:
        spring = {"kind": "table", **tables["spring"].core("x")}
    damper: dict[str, Any] = {
        "linear": st.B, "quadratic": dm.quadratic_N_s2_m2, "coulomb": dm.coulomb_N,
        "coulomb_velocity": dm.coulomb_velocity_m_s, "harvester": harvester_damping(exp.structure, st),
    }  # fmt: skip
    if "damper" in tables:
        damper["table"] = tables["damper"].core("v")
    return NonlinearStructure(mass=law_mass, spring=spring, damper=damper)


def structure_tables(exp: Experiment, folder: Path) -> dict[str, Table]:
    """The experiment's CSV tables, read and checked against its supervisor's limits: a
    table must cover the hard travel (a spring) or the velocity limit (a damper), a spring
    must rise through its rest position at y = 0, and a damper must dissipate."""
    out: dict[str, Table] = {}
    sv = exp.supervisor
    sp, dm = exp.structure.spring, exp.structure.damper
    if sp.table is not None:
        t = read_table(folder / sp.table, ("position_m", "force_N"), "structure.spring.table")
        _covers(t, sv.hard_travel_m, "structure.spring.table", "supervisor.hard_travel_m", "m")
        if abs(float(PchipInterpolator(t.x, t.force)(0.0))) > 1e-6 * float(np.max(np.abs(t.force))):
            raise ConfigError(
                f"structure.spring.table: {t.source}: r(0) must be 0 (the structure rests at y = 0)"
            )
        if np.any(np.diff(t.force) <= 0):
            raise ConfigError(
                f"structure.spring.table: {t.source}: force_N must increase strictly with position_m "
                "(a restoring force with one well; allowed: a monotone table)"
            )
        out["spring"] = t
    if dm.table is not None:
        t = read_table(folder / dm.table, ("velocity_m_s", "force_N"), "structure.damper.table")
        _covers(t, sv.max_velocity_m_s, "structure.damper.table", "supervisor.max_velocity_m_s", "m/s")
        at_rest = abs(float(PchipInterpolator(t.x, t.force)(0.0)))
        if np.any(t.force * t.x < 0) or at_rest > 1e-9 + 1e-6 * float(np.max(np.abs(t.force))):
            raise ConfigError(
                f"structure.damper.table: {t.source}: a damper must dissipate: d(0) = 0 and "
                "force_N · velocity_m_s >= 0 on every row"
            )
        out["damper"] = t
    return out


def _covers(t: Table, reach: float, what: str, limit: str, unit: str) -> None:
    if t.x[0] > -reach or t.x[-1] < reach:
        raise ConfigError(
            f"{what}: {t.source} spans [{t.x[0]:g}, {t.x[-1]:g}] {unit}; it must cover ±{limit} = "
            f"±{reach:g} {unit}, where the motion may go"
        )


@dataclass(frozen=True)
class Equivalent:
    """The linear structure a nonlinear one is at an amplitude, and how well the rig would
    realise it: what the design predicts for a run that oscillates at `amplitude`."""

    amplitude_m: float
    omega_rad_s: float  # ω_eq = √(k_eq/M): where the backbone is at this amplitude
    k_eq: float  # [N/m]
    c_eq: float  # [N·s/m], at ω_eq
    zeta_eq: float  # c_eq / (2 √(k_eq M)): Eq. 7's ζ of this structure at this amplitude
    delta_zeta: float  # the design's δζ for that linear structure at ω_eq

    def to_json(self) -> dict[str, float]:
        return {
            "amplitude_m": self.amplitude_m, "omega_eq_rad_s": self.omega_rad_s, "k_eq_N_m": self.k_eq,
            "c_eq_N_s_m": self.c_eq, "zeta_eq": self.zeta_eq, "delta_zeta": self.delta_zeta,
        }  # fmt: skip


def equivalents(
    rig: Rig, st: SimulatedStructure, s: NonlinearStructure, compensation: str, amplitudes: list[float]
) -> list[Equivalent]:
    """At each amplitude [m]: the describing function's k_eq and, at ω_eq = √(k_eq/M), c_eq;
    then the linear design for (M, c_eq, k_eq) and its predicted δζ at ω_eq. The compensation
    is the one the run uses (the nonlinear structure's is its linear design's), so the δζ is
    what that compensation does to a structure ringing at ω_eq."""
    from vivrig.design import design_controller, from_mbk

    out = []
    for a in amplitudes:
        if not (a > 0 and math.isfinite(a)):
            raise ConfigError(f"--amplitude {a}: allowed a finite amplitude > 0 [m]")
        k_eq, _ = s.equivalent(a, st.omega_n)  # a spring's describing function is ω-free
        if k_eq <= 0:
            raise ConfigError(f"--amplitude {a} m: the spring has no stiffness there (k_eq = {k_eq:.4g} N/m)")
        w = math.sqrt(k_eq / st.M)
        _, c_eq = s.equivalent(a, w)
        lin = design_controller(rig, from_mbk(rig, st.M, c_eq, k_eq), compensation, omega=np.array([w]),
                                allow_unstable_controller=True)  # fmt: skip
        dz = float(lin.prediction.delta_zeta[0])
        out.append(Equivalent(a, w, k_eq, c_eq, c_eq / (2.0 * math.sqrt(k_eq * st.M)), dz))
    return out
