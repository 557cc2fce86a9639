"""A full disk is a named error, never a traceback or a segfault: a record that cannot fit is
refused before the run, and a disk that fills mid-run stops the run under its supervisor with
the record sealed on every block written. Before, a full disk gave a traceback from h5py and
then SIGSEGV (twice in two tries), and the real-time record had no time axis. The disk here is
a real one: a small tmpfs mounted for the test (root, as `make test` runs)."""

import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import h5py
import pytest

from conftest import run_cli, wait_for_samples
from vivrig import exit_codes
from vivrig.analysis.record import being_written

pytestmark = pytest.mark.realtime  # a wall-clock run whose disk fills mid-way: one at a time


@pytest.fixture
def small_disk():
    where = Path("/mnt") / f"vivrig-{uuid.uuid4().hex[:8]}"
    where.mkdir(parents=True)
    got = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=30m", "tmpfs", str(where)], capture_output=True, text=True
    )
    if got.returncode != 0:
        where.rmdir()
        pytest.fail(
            f"mounting a 30 MB tmpfs needs root (CAP_SYS_ADMIN), as `make test` runs: {got.stderr.strip()}"
        )
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], check=False)
        where.rmdir()


def _fill(disk, leave):
    free = shutil.disk_usage(disk).free
    (disk / "filler").write_bytes(b"\0" * max(free - leave, 0))


def test_a_record_that_cannot_fit_is_refused_before_the_run(small_disk):
    _fill(small_disk, 2_000_000)
    p = run_cli("run", "vcta/free.toml", "--out", small_disk / "big.h5", "--set", "duration_s=120")
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    said = " ".join(p.stderr.split())
    assert "the record needs up to 7.58 MB (48001 samples × 17 channels × 8 B before compression" in said, (
        said
    )
    assert not (small_disk / "big.h5").exists()


def test_a_disk_that_fills_mid_run_stops_it_and_seals_what_was_written(small_disk):
    out = small_disk / "rt.h5"
    cmd = [sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--realtime", "--set", "duration_s=60",
           "--set", "supervisor.max_missed_deadlines=1000000", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert wait_for_samples(out, 400, proc) >= 400
    _fill(small_disk, 600_000)  # another writer takes the disk
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == exit_codes.FAILED, stdout + stderr  # not -11 (SIGSEGV), not a traceback
    assert "Traceback" not in stderr and "could not be written on" in " ".join(stdout.split())
    assert not being_written(out)
    with h5py.File(out) as f:  # plain h5py: sealed
        n = int(f.attrs["n_samples"])
        assert str(f.attrs["verdict"]) == "failed" and "disk has" in str(f.attrs["abort_reason"])
        assert n >= 400 and {len(f[g][k]) for g in ("channels", "truth") for k in f[g]} == {n}
        t = f["channels/t"][...]
    assert t[0] == 0.0 and t[-1] > 0.9  # the time axis is there
