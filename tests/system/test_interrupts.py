"""Every stop goes through the supervisor: SIGINT, SIGTERM and SIGHUP sent to a real `vivrig
run` process mid-run are controlled stops (phase stopping then stopped, the command ramped to
zero, the record sealed), a second SIGINT is an e-stop, and each ends with its documented exit
code. Before this, SIGINT exited 130 in 0.8 s with the phase still "running" and the record
unsealed, and SIGTERM killed the process outright."""

import json
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from conftest import run_cli, wait_for_samples
from vivrig import exit_codes
from vivrig.analysis.record import being_written

pytestmark = pytest.mark.realtime  # a wall-clock run: one at a time (Makefile)

RUN = [sys.executable, "-m", "vivrig.cli", "run", "vcta/forced.toml", "--realtime",
       "--set", "duration_s=60", "--set", "forcing.ramp_cycles=1", "--set", "forcing.amplitude=0.1",
       "--set", "supervisor.max_missed_deadlines=1000000", "--set", "supervisor.deadline_tolerance_periods=100"]  # fmt: skip


def _sealed(path):
    """Closed by its writer with its sample count and verdict, every channel that long."""
    if being_written(path):
        return False
    with h5py.File(path) as f:
        n = f.attrs.get("n_samples")
        return (
            "verdict" in f.attrs and n is not None and all(len(f["channels"][k]) == n for k in f["channels"])
        )


STOPPING = 3  # the phase's code in the record's `state` channel (docs/run-format.md)


def _stopping_seen(path, proc):
    """Whether the live record shows the supervisor stopping, read as SWMR until it does or
    the run ends (a standard signal sent twice before the first is handled arrives once)."""
    while proc.poll() is None:
        try:
            with h5py.File(path, "r", swmr=True) as f:
                if np.any(f["channels/state"][...] == STOPPING):
                    return True
        except (OSError, KeyError):
            pass
        time.sleep(0.1)
    return False


def _interrupted_run(tmp_path, *signals, sets=()):
    out = tmp_path / "run.h5"
    cmd = [*RUN, *(a for s in sets for a in ("--set", s)), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # moving: 2 s of samples in the record (at 400 Hz, flushed at least every second)
    assert wait_for_samples(out, 800, proc) >= 800, proc.communicate()[1][-2000:]
    for i, s in enumerate(signals):
        if i > 0:
            assert _stopping_seen(out, proc), proc.communicate()[1][-2000:]
        proc.send_signal(s)
    stdout, stderr = proc.communicate(timeout=60)
    return proc.returncode, stdout + stderr, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_mid_run_is_a_controlled_stop_with_the_record_sealed(tmp_path, sig):
    code, said, out = _interrupted_run(tmp_path, sig)
    assert code == exit_codes.INTERRUPTED, said
    assert _sealed(out)
    with h5py.File(out) as f:
        timing = json.loads(f.attrs["timing"])
        v = f["channels/v_cmd"][...]
        reason = str(f.attrs["abort_reason"])
    assert reason.startswith(f"interrupted by {sig.name}: stop requested"), reason
    assert timing["interrupted_by"] == sig.name
    phases = [(p["from"], p["to"]) for p in timing["transitions"]]
    assert ("running", "stopping") in phases and ("stopping", "stopped") in phases, phases
    assert [e["action"] for e in timing["supervisor_events"]] == ["controlled stop"]
    assert v[-1] == 0.0 and np.abs(v).max() > 0.05  # it was moving, and it ended at rest


def test_a_second_sigint_is_an_e_stop(tmp_path):
    # a 2 s controlled stop, so that the second SIGINT comes while it brakes
    code, said, out = _interrupted_run(
        tmp_path, signal.SIGINT, signal.SIGINT, sets=["supervisor.stop_time_s=2"]
    )
    assert code == exit_codes.INTERRUPTED, said
    assert _sealed(out)
    with h5py.File(out) as f:
        timing = json.loads(f.attrs["timing"])
    actions = [e["action"] for e in timing["supervisor_events"]]
    assert actions[0] == "controlled stop" and actions[-1] == "e-stop", actions
    assert "e-stopped" in [p["to"] for p in timing["transitions"]]


def _sigterm_once_a_run_lands(camp, folder) -> tuple[int, str]:
    """`vivrig campaign run` sent SIGTERM once the first run's row has landed (the campaign is
    under way): its exit code and what it printed."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "vivrig.cli", "campaign", "run", str(camp), "--out", str(folder)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    rows = folder / "runs"
    while proc.poll() is None and not (rows.is_dir() and any(rows.glob("*.row.json"))):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    return proc.returncode, stdout + stderr


def test_a_campaign_stopped_by_a_signal_catalogues_what_ran_and_a_rerun_finishes_it(tmp_path):
    from vivrig.shipped import example

    camp = tmp_path / "c.toml"
    camp.write_text(
        f'name = "c"\nexperiment = "{example("vcta/forced.toml").as_posix()}"\n'
        '[matrix]\n"forcing.amplitude" = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08]\n'
    )
    folder = tmp_path / "out"
    code, said = _sigterm_once_a_run_lands(camp, folder)
    assert code == exit_codes.INTERRUPTED, said
    from vivrig.campaign.catalog import Catalog

    with Catalog(folder / "catalog.sqlite") as cat:
        done_first = [r for r in cat.rows() if r["status"] == "done"]
    assert 1 <= len(done_first) < 8
    again = run_cli("campaign", "run", camp, "--out", folder, check=True)
    assert f"{len(done_first)} already complete" in again.stdout
    with Catalog(folder / "catalog.sqlite") as cat:
        assert sorted(r["status"] for r in cat.rows()) == ["done"] * 8


def test_an_adaptive_campaign_stopped_by_a_signal_resumes_with_the_same_choices(tmp_path):
    """SIGTERM once the first run has landed: exit 4, the runs that finished catalogued. Run
    again, it finishes the budget, and its runs are those an uninterrupted campaign of the same
    seed chooses, point for point."""
    from vivrig.campaign import load_adaptive, run_adaptive
    from vivrig.campaign.catalog import Catalog
    from vivrig.shipped import example

    camp = tmp_path / "a.toml"
    camp.write_text(
        f'experiment = "{example("vcta/forced-water.toml")}"\n[adaptive]\nlearn = "C_lv"\ngoal = "map"\n'
        "budget = 10\nbatch = 2\nseed = 2\n[adaptive.parameters]\nA_star = [0.1, 1.2]\nV_r = [4.0, 8.0]\n"
        '[analysis]\nskip_s = 15.0\nforce_channel = "lift"\n'
    )
    folder = tmp_path / "out"
    code, said = _sigterm_once_a_run_lands(camp, folder)
    assert code == exit_codes.INTERRUPTED, said
    with Catalog(folder / "catalog.sqlite") as cat:
        first = [r for r in cat.rows() if r["status"] == "done"]
    assert 1 <= len(first) < 10
    again = run_cli("campaign", "run", camp, "--out", folder, check=True)
    assert "10 runs of 10" in again.stdout
    _, problem = load_adaptive(camp)
    resumed = run_adaptive(problem, folder)  # a third time: everything is in the catalog
    assert all(s.row.get("skipped") for s in resumed.samples)
    _, fresh_problem = load_adaptive(camp)
    fresh = run_adaptive(fresh_problem, tmp_path / "fresh")
    assert [s.point for s in resumed.samples] == [s.point for s in fresh.samples]
