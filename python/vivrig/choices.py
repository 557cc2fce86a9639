"""Names a user picks from on the command line and in experiment files, importable without
numpy or python-control (the CLI builds its flags from them before anything heavy loads)."""

from enum import StrEnum


class Compensation(StrEnum):
    """How the controller treats the rig's phase lag (docs/design.md): ``none`` is the paper's
    Eq. 29; ``auto`` matches the loop's delay and inverts the amplifier's filter in band."""

    none = "none"
    lead = "lead"
    filter_cutoff = "filter-cutoff"
    auto = "auto"
