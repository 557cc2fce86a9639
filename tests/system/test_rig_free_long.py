"""Rig-free runs in water that take minutes of simulated time: the answer inside lock-in
whatever the start, slow ramps through lock-in and the hysteretic onset; and real time refused
(docs/fluid-models.md, "Rig-free")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from runs import FREE
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]


def test_inside_lock_in_the_answer_does_not_depend_on_how_the_run_starts():
    """From rest or displaced by one diameter, with two seeds, rig free: A/D agrees within
    0.06 everywhere at m* = 4 and inside lock-in at m* = 10 (V_rn ≤ 6.1). At m* = 10 beyond
    that the model is bistable (docs/fluid-models.md): not asserted, measured there."""
    from vivrig.experiments.start import start_dependence

    for r in start_dependence((4.0, 10.0), (3.0, 3.4, 3.8, 4.6), seeds=(1, 2)):
        if r["m_star"] == 4.0 or r["V_rn"] <= 6.1:
            assert r["spread"] < 0.06, r


def test_a_rig_free_run_in_real_time_is_refused(tmp_path):
    with pytest.raises(
        ConfigError, match=r"driver: a rig-free run has no rig to run in real time; allowed: inline, thread"
    ):
        execute(
            load_experiment(FREE, ["twin.rig_free=true", "duration_s=5"]), tmp_path / "rt.h5", realtime=True
        )


def test_a_slow_ramp_through_lock_in_gives_one_answer_inside_it():
    """The carriage ramped over 1200 s to V_rn = 10.8 and back, rig free: on the upper and the
    lower branch (m* = 10: V_rn 5–7.5; m* = 4: 4.5–8.5) the rising and falling branches agree
    within 0.08 (the transition between them switches, and the ramp lags at the onset); the
    upper branch reaches the lock-in amplitude and the lower one holds about 0.6–0.7 (Khalak &
    Williamson 1999) until synchronization ends."""
    from vivrig.experiments.start import branches, ramp_sweep

    for m, grid in ((10.0, (5.0, 5.5, 6.0, 6.5, 7.0, 7.5)), (4.0, (4.5, 5.0, 6.0, 7.0, 8.0, 8.5))):
        s = ramp_sweep(m, u_max=0.5)
        assert max(c["V_rn"] for c in s["cycles"]) > 10.5
        b = branches(s, np.array(grid))
        assert np.all(np.abs(b["rising"] - b["falling"]) < 0.08), (m, b)
        upper = b["rising"][:2]
        lower = b["rising"][-2:]
        assert np.all(upper > 0.95) and np.all((lower > 0.55) & (lower < 0.8)), (m, b)
        late = branches(s, np.array([10.0, 10.5]))
        assert late["rising"][1] < 0.2  # past U/(fD) = 9.25: synchronization has ended


def test_the_onset_is_hysteretic_however_slowly_the_carriage_ramps():
    """m* = 10, the carriage ramped over 3600 s to V_rn = 6.5 and back: slowing down, the
    upper branch holds below the V_rn where speeding up finds it (the initial↔upper
    hysteresis of Khalak & Williamson 1999), three times slower than the figure's ramp, so it
    is not the ramp's lag; above the onset the two agree."""
    from vivrig.experiments.start import branches, ramp_sweep

    b = branches(ramp_sweep(10.0, u_max=0.3, ramp_s=3600.0), np.array([3.75, 4.0, 4.25, 4.5, 4.75, 5.0]))
    assert b["falling"][1] - b["rising"][1] > 0.3, b
    assert np.all(np.abs(b["rising"][-2:] - b["falling"][-2:]) < 0.05), b
