"""The stub against the module: `mypy.stubtest vivrig._core` finds every call of the core typed
as `_core.pyi` says."""

import subprocess
import sys


def test_the_stub_types_every_call_of_the_module():
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "vivrig._core"], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr
