"""Rig-free runs: the fluid model on an ideal structure, with no drive, controller or load
cells (`twin.rig_free = true`; docs/fluid-models.md, "Rig-free"). The core integrates
(M + m_a) ÿ + d(ẏ) + r(y) = F_wake with the potential added mass m_a = C_A ρ∇ on the left
(`crates/vivrig-core/src/rigfree.rs`); the records it returns go to the same sinks, and so
into the same HDF5 record, as a run of the loop.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from vivrig import _core
from vivrig.design.nonlinear import nonlinear_structure
from vivrig.design.structure import from_nondimensional
from vivrig.errors import ConfigError
from vivrig.runtime.channels import recorded
from vivrig.runtime.experiment import RunRequest
from vivrig.runtime.sinks import Sink


def added_mass_kg(L: RunRequest) -> float:
    """m_a = C_A ρ∇ in water; the air's is nothing worth modelling."""
    if L.exp.fluid != "water":
        return 0.0
    c = L.truth.cylinder
    return L.exp.water.added_mass_coefficient * c.displaced_mass


def config_json(L: RunRequest, fluid: dict[str, Any]) -> str:
    """The core's rig-free configuration for this request."""
    exp, rig = L.exp, L.truth
    sp = exp.structure
    st = from_nondimensional(rig, sp.m_star, sp.zeta_c, sp.omega_n)
    m_a = added_mass_kg(L)
    structure = nonlinear_structure(exp, st, st.M + m_a, L.tables).config()
    u = exp.tow.speed_m_s
    carriage = {"speed": u, "accel": exp.tow.accel_m_s2, "t_stop": exp.tow_stop_s if u > 0 else 0.0}
    return json.dumps({
        "duration": exp.duration_s, "log_period": 1.0 / rig.loop.log_rate_hz,
        "step": exp.twin.rig_free_step_s, "structure": structure, "added_mass": m_a, "prewarp": sp.omega_n,
        "carriage": carriage, "fluid": fluid, "y0": exp.twin.start_displacement_m,
    })  # fmt: skip


def run_rig_free(
    L: RunRequest,
    sinks: Sequence[Sink],
    attrs: dict[str, Any],
    fluid: dict[str, Any],
    progress: Callable[[float], None] | None = None,
) -> tuple[str, str, dict[str, Any], int]:
    """Run it and hand its records to every sink: (verdict, reason, outcome, samples)."""
    t0 = time.perf_counter()
    try:
        data = _core.rig_free(config_json(L, fluid))
    except ValueError as err:  # the core names what diverged or which field is wrong
        raise ConfigError(f"{L.source}: {err}") from None
    wall = time.perf_counter() - t0
    from vivrig.runtime.run import CHUNK  # the loop's hand-over size: the record's chunks

    channels = recorded(axes=1)
    for s in sinks:
        s.open(channels, attrs)
    for i in range(0, len(data), CHUNK):
        block = np.ascontiguousarray(data[i : i + CHUNK])
        for s in sinks:
            s.write(block)
        if progress is not None:
            progress(float(block[-1, channels[0].column]))
    outcome = {
        "clock": "simulated", "rig_free": True, "wall_s": wall, "trip": None, "fault": None,
        "phase": "stopped", "step_s": L.exp.twin.rig_free_step_s,
    }  # fmt: skip
    for s in sinks:
        s.close("valid", "", outcome)
    return "valid", "", outcome, len(data)
