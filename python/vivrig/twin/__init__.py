"""The digital twin: the rig's truth as a discretized linear plant for the Rust core."""

from vivrig.twin.assembly import TwinPlant, build_twin_plant, static_state, with_added_mass
from vivrig.twin.backlash import BacklashPlant, backlash_rest_state, with_backlash

__all__ = [
    "BacklashPlant",
    "TwinPlant",
    "backlash_rest_state",
    "build_twin_plant",
    "static_state",
    "with_added_mass",
    "with_backlash",
]
