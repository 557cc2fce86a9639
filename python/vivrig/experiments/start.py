"""Does the water model's answer depend on how a run starts? Free vibration rig free
(docs/fluid-models.md, "Rig-free") through lock-in, each point from rest and from a displaced
start and with several seeds: where experiments show one answer these should agree, and
where the physics is bistable they may not. The table measures which the model does.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from vivrig.analysis.record import load_h5
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute
from vivrig.shipped import find

OMEGA_NS = (2.6, 3.0, 3.4, 3.8, 4.2, 4.6, 5.0)  # rad/s: V_rn 7.9 to 4.1 at the tow's 0.25 m/s


def start_dependence(
    m_stars: tuple[float, ...] = (4.0, 10.0),
    omega_ns: tuple[float, ...] = OMEGA_NS,
    seeds: tuple[int, ...] = (1, 2, 3),
    start_d: float = 1.0,
) -> list[dict]:
    """Per m* and ω_n: A/D from rest and from `start_d` diameters' displacement, for each
    seed, and the spread of all of them (max − min). A/D is √2 σ_y / D over the tow's last
    half, so a run that barely moves reads as the little it moves, not as an error."""
    rows = []
    diameter = load_experiment(find("vcta/free.toml")).rig.cylinder.D
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tow.h5"
        for m in m_stars:
            for wn in omega_ns:
                got: dict[str, list[float]] = {"rest": [], "displaced": []}
                for seed in seeds:
                    for start, d in (("rest", 0.0), ("displaced", start_d)):
                        L = load_experiment(find("vcta/free.toml"), [
                            "twin.rig_free=true", f"structure.m_star={m}", f"structure.omega_n={wn}",
                            f"seed={seed}", f"twin.start_displacement_m={d * diameter}",
                        ])  # fmt: skip
                        execute(L, out, force=True)
                        r = load_h5(out)
                        late = r.t > 0.5 * r.t[-1]
                        got[start].append(float(np.sqrt(2) * np.std(r.y[late]) / r.constants.D))
                        u, d_m = r.constants.U, r.constants.D
                every = got["rest"] + got["displaced"]
                rows.append({
                    "m_star": m, "omega_n": wn, "V_rn": 2 * np.pi * u / (wn * d_m),
                    "A_D_rest": got["rest"], "A_D_displaced": got["displaced"],
                    "spread": float(np.ptp(every)),
                })  # fmt: skip
    return rows
