"""Which builder makes which compensation: the paper's forms (`controller.py`) or the tuned
`auto` form (`auto.py`, which evaluates the closed loop built on the controller module)."""

from __future__ import annotations

from vivrig.config import Rig
from vivrig.design.auto import tune_auto
from vivrig.design.controller import Compensation, Controller, ControllerOptions, paper_controller
from vivrig.design.structure import SimulatedStructure


def build_controller(
    rig: Rig,
    structure: SimulatedStructure,
    compensation: Compensation | str = Compensation.none,
    *,
    options: ControllerOptions | None = None,
    prewarp: float | None = None,
) -> Controller:
    """The controller for `structure` on `rig` with the named compensation."""
    if Compensation(compensation) is Compensation.auto:
        return tune_auto(rig, structure, prewarp=prewarp)
    return paper_controller(rig, structure, compensation, options=options, prewarp=prewarp)
