import time
from dataclasses import dataclass

import h5py
import numpy as np
import pytest

from vivrig.config import reference_rig


@pytest.fixture(scope="session")
def rig():
    return reference_rig()


def wait_for_samples(path, n_min, proc, timeout=60.0):
    """Samples a live record holds (read as SWMR), once it has `n_min` or `proc` has ended."""
    deadline, n = time.time() + timeout, 0
    while time.time() < deadline and n < n_min and proc.poll() is None:
        time.sleep(0.2)
        try:
            with h5py.File(path, "r", swmr=True) as f:
                n = len(f["channels/t"])
        except (OSError, KeyError):
            n = 0
    return n


@pytest.fixture(scope="session")
def band():
    return np.linspace(2.0, 8.0, 25)


@dataclass
class CliResult:
    """What a shell sees of one `vivrig` command: its exit code and its output."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args, cwd=None, check=False) -> CliResult:
    """`vivrig ARGS` run in this process, as `main()` runs it from a shell: the exit code it
    leaves (2 for a `VivrigError`), stdout and stderr; with `check`, a non-zero exit fails the test. What would be a traceback in a shell
    escapes as the exception, failing the test. In-process, the test pays for no interpreter
    start and no imports; tests of signals, kills and start-up cost keep a real process."""
    import contextlib
    import io
    import os
    import sys

    from vivrig.cli import main
    from vivrig.cli.app import console, err_console

    out, err, code = io.StringIO(), io.StringIO(), 0
    here, argv, widths = os.getcwd(), sys.argv, (console.width, err_console.width)
    try:
        if cwd is not None:
            os.chdir(cwd)
        sys.argv = ["vivrig", *map(str, args)]
        # wide, so that a long path reads whole in the output a test searches
        console.width = err_console.width = 300
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        os.chdir(here)
        sys.argv = argv
        console.width, err_console.width = widths
    got = CliResult(code, out.getvalue(), err.getvalue())
    if check and code != 0:
        raise AssertionError(f"vivrig {' '.join(map(str, args))} exited {code}: {got.stderr}")
    return got


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A 4 s pluck's record on the twin, written once per module that asks for it."""
    from runs import EX
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    out = tmp_path_factory.mktemp("rec") / "pluck.h5"
    execute(load_experiment(EX / "pluck.toml", ["duration_s=4"]), out)
    return out
