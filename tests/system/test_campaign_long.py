"""Campaigns on Dask and from the command line: a local cluster and an existing scheduler give
the serial results, and a campaign file's matrix runs, resumes and exports."""

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_cli
from runs import FR, freqresp_jobs, summaries
from vivrig.campaign import DaskExecutor, ProcessExecutor, load_campaign, run_jobs
from vivrig.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def test_dask_local_cluster_gives_the_serial_results(tmp_path):
    serial = run_jobs(freqresp_jobs(), tmp_path / "serial")
    dask = run_jobs(freqresp_jobs(), tmp_path / "dask", DaskExecutor(workers=2), batch=1)
    procs = run_jobs(freqresp_jobs(), tmp_path / "procs", ProcessExecutor(workers=2))
    assert all(r["status"] == "done" for r in serial + dask + procs)
    assert summaries(serial) == summaries(dask) == summaries(procs)  # bit-identical, seeded twin
    assert 0.0 < serial[0]["summary"]["zeta"][0] < 0.05


def test_an_existing_dask_scheduler_by_address(tmp_path):
    """`--scheduler tcp://…`: the executor connects to a running cluster instead of starting one."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = run_jobs(
            freqresp_jobs((3.0,)), tmp_path / "remote", DaskExecutor(scheduler=cluster.scheduler_address)
        )
    local = run_jobs(freqresp_jobs((3.0,)), tmp_path / "local")
    assert remote[0]["status"] == "done" and summaries(remote) == summaries(local)
    with pytest.raises(ConfigError, match="cannot connect"):
        run_jobs(freqresp_jobs((3.0,)), tmp_path / "none", DaskExecutor(scheduler="tcp://127.0.0.1:9"))


def test_campaign_file_matrix_and_cli(tmp_path):
    (tmp_path / "c.toml").write_text(
        f'name = "demo"\nexperiment = "{FR}"\nset = ["duration_s=30", "forcing.amplitude=20"]\n'
        '[matrix]\n"forcing.omega_rad_s" = [4.0, 6.0]\n"structure.zeta_c" = [0.01, 0.02]\n'
        '[analysis]\nforce_channel = "f_ext"\nskip_s = 8.0\n'
    )
    _spec, js = load_campaign(tmp_path / "c.toml")
    assert len(js) == 4 and js[0].name == "omega_rad_s=4.0 zeta_c=0.01"
    cmd = [sys.executable, "-m", "vivrig.cli", "campaign", "run", str(tmp_path / "c.toml")]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "4 done" in p.stdout
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert "4 already complete" in p.stdout
    p = run_cli("campaign", "export", str(tmp_path / "c"))  # fmt: skip
    assert p.returncode == 0 and (tmp_path / "c" / "results.parquet").is_file()


def test_an_adaptive_campaign_chooses_the_same_runs_on_every_executor(tmp_path):
    """Serial, local processes and a Dask LocalCluster (kept up across the rounds): the same
    seed gives the same points and the same results, bit for bit, so where a campaign ran does
    not change what it learned."""
    from vivrig.campaign import SerialExecutor, load_adaptive, run_adaptive
    from vivrig.shipped import example

    f = tmp_path / "a.toml"
    f.write_text(
        f'experiment = "{example("vcta/forced-water.toml")}"\n[adaptive]\nlearn = "C_lv"\ngoal = "contour"\n'
        "budget = 8\nbatch = 2\nseed = 3\n[adaptive.parameters]\nA_star = [0.1, 1.2]\nV_r = [4.0, 8.0]\n"
        '[analysis]\nskip_s = 15.0\nforce_channel = "lift"\n'
    )
    got = {}
    for name, ex in (
        ("serial", SerialExecutor()),
        ("processes", ProcessExecutor(2)),
        ("dask", DaskExecutor(2)),
    ):
        _, problem = load_adaptive(f)
        res = run_adaptive(problem, tmp_path / name, ex)
        got[name] = [(s.point, s.row["summary"]["C_lv"]) for s in res.samples]
        assert len(res.samples) == 8 and all(s.row["status"] == "done" for s in res.samples)
    assert got["serial"] == got["processes"] == got["dask"]
