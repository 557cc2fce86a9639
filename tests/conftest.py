import warnings

import numpy as np
import pytest

from vivrig.config import reference_rig

warnings.filterwarnings("ignore", category=RuntimeWarning)


@pytest.fixture(scope="session")
def rig():
    return reference_rig()


@pytest.fixture(scope="session")
def band():
    return np.linspace(2.0, 8.0, 25)
