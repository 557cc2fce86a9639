"""Runs on the wall clock: the real-time driver, its priority and its handle."""

import time
from pathlib import Path

import pytest

from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import runner_for

pytestmark = pytest.mark.realtime  # the loop on the wall clock

EX = Path(__file__).resolve().parents[2] / "examples" / "vcta"


def test_a_stop_asked_before_a_wall_clock_start_stops_the_run_on_its_first_tick():
    """The handle the caller had before the start (the monitor's stop button, its timing) is
    the started run's: a stop asked before the start ends the run on its first tick."""
    L = load_experiment(EX / "pluck.toml", ["mode=free", "duration_s=20"])
    run, _ = runner_for(L, realtime=True)
    assert run.clock == "realtime"
    run.request_stop()
    run.start()
    deadline = time.monotonic() + 30  # a guard against a hang, not a bound under test
    while not run.is_done() and time.monotonic() < deadline:
        assert run.live()["ticks"] >= 0  # a read while the run goes is never refused
        run.drain(16384)
        time.sleep(0.01)
    out = run.outcome()
    assert out["trip"] == "stop requested" and out["trip_time"] == 0.0, out["trip"]
    assert out["sim_time"] < 1.0, "the run stopped at once, not after its 20 s"
    assert out["clock"] == "realtime"
    assert out["priority"] == (L.rig.loop.priority if out["sched_fifo"] else 0), "the rig's loop.priority"
    assert run.phase() == "stopped" and run.live()["ticks"] == out["ticks"]
