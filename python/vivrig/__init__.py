"""vivrig: a virtual mass–spring–damper for vortex-induced-vibration experiments.

Python designs and analyses; the Rust core (`vivrig._core`) steps time.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("vivrig")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
