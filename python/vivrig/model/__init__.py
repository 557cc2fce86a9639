"""Plant model of the force-feedback rig (paper Eqs. 8–24), in state space."""

from vivrig.model.blocks import (
    drive_structure,
    force_filter,
    held_structure,
    pade_delay,
    servo,
    structural_modes,
    structure,
    undamped_modes,
)
from vivrig.model.plant import Variant, plant_freq, plant_ss, rig_path_freq, sampled_plant_ss

__all__ = [
    "Variant",
    "drive_structure",
    "force_filter",
    "held_structure",
    "pade_delay",
    "plant_freq",
    "plant_ss",
    "rig_path_freq",
    "sampled_plant_ss",
    "servo",
    "structural_modes",
    "structure",
    "undamped_modes",
]
