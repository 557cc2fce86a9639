"""vivrig: a virtual mass–spring–damper for vortex-induced-vibration experiments.

Python designs and analyses; the Rust core (`vivrig._core`) steps time. The verbs a notebook
needs are here, loaded on first use (`vivrig.api`)::

    import vivrig
    d = vivrig.design_for(m_star=4, zeta_c=0.02, omega_n=5, compensation="auto")
    data = vivrig.run("vcta/pluck.toml", mode="free", duration_s=30)
    res = vivrig.analyze(data)
"""

from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

from vivrig._lazy import lazy_exports

try:
    __version__ = version("vivrig")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+unknown"

_WHERE = {
    "design_for": "vivrig.api",
    "experiment": "vivrig.api",
    "run": "vivrig.api",
    "analyze": "vivrig.api",
    "load_record": "vivrig.api",
    "run_campaign": "vivrig.api",
    "RunData": "vivrig.api",
    "reference_rig": "vivrig.config",
    "load_rig": "vivrig.config",
}
__all__ = [
    "RunData",
    "__version__",
    "analyze",
    "design_for",
    "experiment",
    "load_record",
    "load_rig",
    "reference_rig",
    "run",
    "run_campaign",
]
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

if TYPE_CHECKING:
    from vivrig.api import RunData, analyze, design_for, experiment, load_record, run, run_campaign
    from vivrig.config import load_rig, reference_rig
