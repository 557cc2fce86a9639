"""The Rust SOS cascade (vivrig._core) against scipy.signal.sosfilt."""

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
def test_rust_cascade_equals_scipy_sosfilt(seed, n):
    rng = np.random.default_rng(seed)
    sos = _random_stable_sos(rng, n)
    x = rng.normal(size=2000)
    want = signal.sosfilt(sos, x)
    got = _core.sosfilt(sos, x)
    scale = np.max(np.abs(want))
    assert np.max(np.abs(got - want)) <= 1e-12 * scale


def test_stateful_stepping_equals_block_filtering():
    rng = np.random.default_rng(1)
    sos = _random_stable_sos(rng, 3)
    x = rng.normal(size=500)
    c = _core.SosCascade(sos)
    stepped = np.array([c.step(v) for v in x])
    c.reset()
    blocks = np.concatenate([c.process(x[:123]), c.process(x[123:])])
    np.testing.assert_allclose(stepped, signal.sosfilt(sos, x), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(stepped, blocks)


def test_designed_controller_runs_in_rust_as_in_scipy():
    rig = reference_rig()
    ctrl = build_controller(rig, from_nondimensional(rig, 4.0, 0.05, 5.0))
    c = _core.SosCascade(ctrl.sos)
    c.require_stable()
    assert c.n_sections == len(ctrl.sos)
    x = np.sin(2 * np.pi * 0.8 * np.arange(5000) * ctrl.dt) * 10.0
    want = signal.sosfilt(ctrl.sos, x)
    got = c.process(x)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_bad_sections_are_refused():
    with pytest.raises(ValueError, match="shape"):
        _core.SosCascade(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="a0"):
        _core.SosCascade(np.array([[1.0, 0, 0, 0.0, 0, 0]]))
    unstable = _core.SosCascade(np.array([[1.0, 0, 0, 1.0, -2.1, 1.1]]))
    with pytest.raises(ValueError, match="unit circle"):
        unstable.require_stable()
