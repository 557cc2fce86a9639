"""Two-axis virtual structures, cross-flow y and in-line x, each against its physics
(docs/structures.md, "Two axes"): plucks on each axis at f_x/f_y = 1 and 2, forced motion at
(2ω, ω), and free vibration in water with f_x = 2 f_y.

Every check runs on the shipped reference rig at m* = 8 with `auto` compensation unless it
says otherwise; `tests/integration/test_two_axis.py` holds the numbers to their targets and
`benchmarks/run.py structures` prints them.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from vivrig.analysis.decay import analyze_decay
from vivrig.analysis.orbit import Orbit, analyze_orbit, inline_view
from vivrig.analysis.record import Record, load_h5
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

BASE = ("structure.m_star=8", "design.compensation=auto", "structure.zeta_c=0.01")
PLUCK_M = 0.02
WATER = ("fluid=water", "structure.zeta_c=0.005", "structure.omega_n=3.44", "design.compensation=auto")
WATER_WINDOW_S = (40.0, 100.0)


def _run(folder: Path, name: str, experiment: str, sets: list[str]) -> Record:
    L = load_experiment(find(experiment), sets)
    out = folder / f"{name}.h5"
    res = execute(L, out)
    if res.verdict != "valid":
        raise RuntimeError(f"{name}: {res.verdict}: {res.abort_reason}")
    return load_h5(out)


def _path(
    r: Record, orbit: dict, until_s: float, cycles: int = 2, points: int = 240
) -> dict[str, list[float]]:
    """The last `cycles` cross-flow cycles before `until_s`, (x − x̄)/D and y/D at `points`
    samples, for the report's orbit figure."""
    t0 = until_s - cycles / float(orbit["f_y_hz"])
    keep = (r.t >= t0) & (r.t <= until_s)
    assert r.x is not None, "a two-axis record has the in-line channel"
    idx = np.linspace(0, int(keep.sum()) - 1, points).astype(int)
    y, x = r.y[keep][idx], r.x[keep][idx]
    D = r.constants.D
    return {"y_D": ((y - y.mean()) / D).tolist(), "x_D": ((x - x.mean()) / D).tolist()}


def _decay(r: Record, release: float) -> dict[str, float]:
    d = analyze_decay(r, after_s=release)
    return {"zeta": d.zeta, "omega_d": d.omega_d, "cycles": d.cycles}


def axis_plucks(folder: Path, ratio: float, ideal: bool = False) -> dict[str, object]:
    """Plucks of one axis at a time, at f_x/f_y = `ratio`: each decays at its own ω and ζ,
    and the axis not plucked moves by `cross_talk` of the plucked one's amplitude (its range
    over the decay against twice the pluck). `ideal`: on the twin without backlash, encoder
    steps or A/D, where what is left of ζ − ζ_c is the compensation's own δζ."""
    out: dict[str, object] = {"ratio": ratio, "ideal": ideal}
    inline = f"structure.inline={{frequency_ratio={ratio}}}"
    base = [*BASE, inline, "duration_s=30", f"twin.ideal={str(ideal).lower()}"]
    for axis, sets in (
        ("y", [f"pluck.displacement_m={PLUCK_M}"]),
        ("x", ["pluck.displacement_m=0.0", f"pluck.inline_displacement_m={PLUCK_M}"]),
    ):
        name = f"pluck_{axis}_{ratio:g}{'_ideal' if ideal else ''}"
        r = _run(folder, name, "vcta/pluck.toml", [*base, *sets])
        release = r.extra["release_s"]
        view = inline_view(r) if axis == "x" else r
        other = r.y if axis == "x" else r.x
        assert other is not None, "a two-axis record has both axes"
        after = r.t > release
        out[axis] = _decay(view, release) | {
            "omega_n": view.constants.omega_n,
            "cross_talk": float(np.ptp(other[after]) / (2 * PLUCK_M)),
        }
    return out


def forced_orbit(folder: Path, phase_deg: float, amplitude_x: float = 0.005) -> dict[str, object]:
    """Forced motion y = A sin ωt, x = A_x sin(2ωt + θ) in air, analysed between the ramps."""
    sets = ["structure.inline={frequency_ratio=2.0}", f"forcing.inline_amplitude_m={amplitude_x}",
            f"forcing.inline_phase_deg={phase_deg}", "duration_s=40"]  # fmt: skip
    L = load_experiment(find("vcta/forced.toml"), sets)
    f = L.exp.forcing
    ramp = f.ramp_cycles * 2 * math.pi / f.omega_rad_s
    r = _run(folder, f"forced_{phase_deg:g}", "vcta/forced.toml", sets)
    o = analyze_orbit(r, ramp, L.exp.duration_s - ramp).to_json()
    D = r.constants.D
    return o | {
        "path": _path(r, o, L.exp.duration_s - ramp),
        "set_A_x_D": amplitude_x / D,
        "set_A_y_D": f.amplitude / D,
        "set_phase_deg": phase_deg,
    }


def inline_prediction(
    r: Record, orbit: dict, cd0: float, fixed: float, gain: float, added_mass_kg: float
) -> float:
    """The in-line amplitude A_x/D the water model's drag should drive, to first order: the
    fluctuating drag ½ρU²DL·C_x' at 2ω against the in-line structure with its potential added
    mass and its damping, structural plus the flow's ρ D L U C_D (C_D amplified by the
    cross-flow motion as the model amplifies it)."""
    c = r.constants
    inline = r.extra["inline"]
    a_star = float(orbit["A_y_D"])
    m_x = inline["m_star"] * c.rho * math.pi * c.D**2 / 4 * c.L
    w_nx = inline["omega_n"]
    w = 2 * math.pi * float(orbit["f_x_hz"])
    amp = 1.0 + 1.043 * (math.sqrt(2.0) * a_star) ** 0.65
    c_flow = c.rho * c.D * c.L * c.U * cd0 * amp
    c_struct = 2 * inline["zeta_c"] * w_nx * m_x
    force = 0.5 * c.rho * c.U**2 * c.D * c.L * (fixed + gain * min(a_star, 1.0))
    k = m_x * w_nx**2
    z = math.hypot(k - (m_x + added_mass_kg) * w * w, (c_flow + c_struct) * w)
    return force / z / c.D


def equal_frequency_orbit(folder: Path, sets: tuple[str, ...] = ()) -> Orbit:
    """The two-axis tow in water at m* = 4 with f_x = f_y, V_rn ≈ 6 (where Jauvtis &
    Williamson 2004 find the super-upper branch), `sets` on top: its orbit."""
    more = [*WATER, *sets, "structure.m_star=4.0", "structure.inline={frequency_ratio=1.0}"]
    out = folder / "equal_frequency_orbit.h5"
    res = execute(load_experiment(find("vcta/tow.toml"), more), out, force=True)
    if res.verdict != "valid":
        raise RuntimeError(f"the equal-frequency orbit: {res.verdict}: {res.abort_reason}")
    return analyze_orbit(load_h5(out), *WATER_WINDOW_S)


def water_orbit(folder: Path, m_star: float) -> dict[str, object]:
    """Free vibration in water at V_rn ≈ 6 (the upper branch) with f_x = 2 f_y, against the
    same tow on one axis and against the in-line amplitude the model's drag predicts."""
    sets = [*WATER, f"structure.m_star={m_star}"]
    two = _run(
        folder, f"water_two_{m_star:g}", "vcta/tow.toml", [*sets, "structure.inline={frequency_ratio=2.0}"]
    )
    one = _run(folder, f"water_one_{m_star:g}", "vcta/tow.toml", sets)
    o = analyze_orbit(two, *WATER_WINDOW_S).to_json()
    keep = (one.t >= WATER_WINDOW_S[0]) & (one.t <= WATER_WINDOW_S[1])
    one_ay = math.sqrt(2.0) * float(np.std(one.y[keep])) / one.constants.D
    w = load_experiment(find("vcta/tow.toml"), sets).exp.water
    m_a = w.added_mass_coefficient * one.constants.rho * math.pi * one.constants.D**2 / 4 * one.constants.L
    pred = inline_prediction(two, o, w.cd0, w.drag_fluctuation_fixed, w.drag_fluctuation, m_a)
    return o | {"m_star": m_star, "one_axis_A_y_D": one_ay, "predicted_A_x_D": pred,
                "path": _path(two, o, WATER_WINDOW_S[1])}  # fmt: skip


def run_all(folder: Path | None = None) -> dict[str, object]:
    """Every two-axis check; records in `folder` (a temporary one by default)."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(folder or tmp)
        f.mkdir(parents=True, exist_ok=True)
        return {
            "plucks": [axis_plucks(f, 1.0), axis_plucks(f, 2.0)],
            "ideal_plucks": [axis_plucks(f, 1.0, ideal=True), axis_plucks(f, 2.0, ideal=True)],
            "figure_eight": forced_orbit(f, 0.0),
            "crescent": forced_orbit(f, 90.0),
            "water": [water_orbit(f, 4.0), water_orbit(f, 8.0)],
        }
