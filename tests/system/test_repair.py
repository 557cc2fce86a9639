"""A record its writer left open (kill -9 mid-run) reads right everywhere once `vivrig repair`
has sealed it. Before: plain h5py and xarray refused it as "already open for write", `vivrig
info` did not say why, and xarray padded channels shorter than `t` with zeros."""

import signal
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import run_cli, wait_for_samples
from vivrig.analysis.record import being_written
from vivrig.analysis.repair import complete_samples

pytestmark = pytest.mark.realtime  # a wall-clock run killed mid-way: one at a time (Makefile)


def test_complete_samples_cut_unequal_channels_and_a_zero_tail():
    t = np.r_[np.arange(10) * 0.01, np.zeros(5)]
    assert complete_samples(t, [15, 15, 12]) == 10  # the zeros after t = 0.09 are no samples
    assert complete_samples(t[:8], [15, 12]) == 8
    assert complete_samples(np.zeros(0), [0]) == 0


def test_a_killed_writers_record_is_named_by_info_and_sealed_by_repair(tmp_path):
    out = tmp_path / "killed.h5"
    cmd = [sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--realtime", "--set", "duration_s=60",
           "--set", "supervisor.max_missed_deadlines=1000000", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    assert wait_for_samples(out, 1200, proc) >= 1200
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    assert being_written(out)
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(out, "r")
    info = run_cli("info", out)
    assert (
        info.returncode == 0 and "left open by its writer" in info.stdout and "vivrig repair" in info.stdout
    )

    fixed = run_cli("repair", out)
    assert fixed.returncode == 0 and "complete samples kept" in fixed.stdout, fixed.stderr
    assert not being_written(out) and (tmp_path / "killed.h5.unrepaired").is_file()
    with h5py.File(out, "r") as f:  # plain h5py now
        n = int(f.attrs["n_samples"])
        assert n >= 1200 and str(f.attrs["verdict"]) == "aborted"
        assert "repaired" in str(f.attrs["abort_reason"])
        lengths = {len(f[g][k]) for g in ("channels", "truth") for k in f[g]}
        assert lengths == {n}
        t = f["channels/t"][...]
    assert np.all(np.diff(t) > 0)
    import xarray as xr

    ds = xr.open_dataset(out, engine="h5netcdf", group="channels")
    assert ds.sizes["t"] == n and float(ds["t"][-1]) == pytest.approx(t[-1])
    assert np.all(np.diff(ds["t"].values) > 0)  # no padded tail of t = 0
    ds.close()
    again = run_cli("repair", out)
    assert again.returncode == 2 and "nothing to repair" in again.stderr
