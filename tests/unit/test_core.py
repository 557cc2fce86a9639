"""The Rust SOS cascade (vivrig._core) against scipy.signal.sosfilt: the same operations in
the same order, unfused, so the two agree to the last bit on every CPU."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from vivrig import _core
from vivrig.config import reference_rig
from vivrig.design import build_controller, from_nondimensional


def _random_stable_sos(rng, n):
    rows = []
    for _ in range(n):
        r, th = rng.uniform(0.05, 0.98), rng.uniform(0, np.pi)
        a = [1.0, -2 * r * np.cos(th), r * r]
        b = rng.normal(size=3)
        rows.append([*b, *a])
    return np.array(rows)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6))
def test_rust_cascade_is_scipy_sosfilt_bit_for_bit(seed, n):
    rng = np.random.default_rng(seed)
    sos = _random_stable_sos(rng, n)
    x = rng.normal(size=2000)
    np.testing.assert_array_equal(_core.sosfilt(sos, x), signal.sosfilt(sos, x))


def test_designed_controller_runs_in_rust_as_in_scipy():
    rig = reference_rig()
    ctrl = build_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    _core.require_stable(ctrl.sos)
    x = np.sin(2 * np.pi * 0.8 * np.arange(5000) * ctrl.dt) * 10.0
    np.testing.assert_array_equal(_core.sosfilt(ctrl.sos, x), signal.sosfilt(ctrl.sos, x))


def test_bad_sections_are_refused():
    with pytest.raises(ValueError, match="shape"):
        _core.sosfilt(np.zeros((2, 5)), np.zeros(3))
    with pytest.raises(ValueError, match="a0"):
        _core.sosfilt(np.array([[1.0, 0, 0, 0.0, 0, 0]]), np.zeros(3))
    with pytest.raises(ValueError, match="unit circle"):
        _core.require_stable(np.array([[1.0, 0, 0, 1.0, -2.1, 1.1]]))
    _core.require_stable(np.array([[1.0, 0, 0, 1.0, -1.8, 0.81]]))  # a double pole at 0.9
