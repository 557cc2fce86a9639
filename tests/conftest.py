import time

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
