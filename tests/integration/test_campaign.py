"""Campaigns: executors agree, reruns resume, a broken run is reported and the rest finish."""

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from vivrig.campaign import Catalog, DaskExecutor, Job, ProcessExecutor, load_campaign, run_jobs
from vivrig.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
FR = str(ROOT / "examples" / "vcta" / "freqresp.toml")
ANALYSIS = {"force_channel": "f_ext", "skip_s": 8.0}


def jobs(omegas=(3.0, 4.0, 7.0)):
    return [
        Job(f"w={w}", FR, ("duration_s=30", f"forcing.omega_rad_s={w}", "forcing.amplitude=10"), ANALYSIS)
        for w in omegas
    ]


def summaries(rows):
    """Per run, its summary as text: NaN (C_lv in still air) compares equal to itself."""
    return json.dumps({r["name"]: r["summary"] for r in rows}, sort_keys=True)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_serial_results(tmp_path):
    serial = run_jobs(jobs(), tmp_path / "serial")
    dask = run_jobs(jobs(), tmp_path / "dask", DaskExecutor(workers=2), batch=1)
    procs = run_jobs(jobs(), tmp_path / "procs", ProcessExecutor(workers=2))
    assert all(r["status"] == "done" for r in serial + dask + procs)
    assert summaries(serial) == summaries(dask) == summaries(procs)  # bit-identical, seeded twin
    assert 0.0 < serial[0]["summary"]["zeta"][0] < 0.05


@pytest.mark.slow
def test_an_existing_dask_scheduler_by_address(tmp_path):
    """`--scheduler tcp://…`: the executor connects to a running cluster instead of starting one."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = run_jobs(
            jobs((3.0,)), tmp_path / "remote", DaskExecutor(scheduler=cluster.scheduler_address)
        )
    local = run_jobs(jobs((3.0,)), tmp_path / "local")
    assert remote[0]["status"] == "done" and summaries(remote) == summaries(local)
    with pytest.raises(ConfigError, match="cannot connect"):
        run_jobs(jobs((3.0,)), tmp_path / "none", DaskExecutor(scheduler="tcp://127.0.0.1:9"))


def test_rerun_skips_complete_runs_and_redoes_a_lost_one(tmp_path):
    first = run_jobs(jobs(), tmp_path)
    (tmp_path / first[1]["path"]).unlink()  # a lost record (paths are relative to the campaign folder)
    seen = []
    again = run_jobs(jobs(), tmp_path, progress=lambda k, n, row: seen.append((k, n, row["name"])))
    assert seen == [(1, 1, "w=4.0")]
    assert [r.get("skipped", False) for r in again] == [True, False, True]
    assert summaries(first) == summaries(again)


def test_runs_analysed_in_memory_keep_their_rows_not_their_records(tmp_path):
    """The demo's water series left 0.6 GB of records; a job without `keep_record` gives the
    same results, writes no record, and a rerun keeps its row instead of running again."""
    from dataclasses import replace

    kept = run_jobs(jobs((3.0, 4.0)), tmp_path / "kept")
    light = [replace(j, keep_record=False) for j in jobs((3.0, 4.0))]
    first = run_jobs(light, tmp_path / "light")
    assert summaries(first) == summaries(kept) and all(r["path"] == "" for r in first)
    assert not list((tmp_path / "light").rglob("*.h5"))
    again = run_jobs(light, tmp_path / "light")
    assert [r.get("skipped", False) for r in again] == [True, True]
    wanted = run_jobs(jobs((3.0,)), tmp_path / "light")  # asked for the record now: it runs
    assert not wanted[0].get("skipped") and (tmp_path / "light" / wanted[0]["path"]).is_file()


def test_a_broken_run_is_reported_and_the_others_finish(tmp_path):
    js = [*jobs((3.0, 4.0)), Job("broken", FR, ("forcing.omega_rad_s=-2",), ANALYSIS),
          Job("aborts", FR, ("duration_s=30", "forcing.amplitude=5000"), ANALYSIS)]  # fmt: skip
    rows = run_jobs(js, tmp_path)
    by = {r["name"]: r for r in rows}
    assert by["w=3.0"]["status"] == by["w=4.0"]["status"] == "done"
    assert by["broken"]["status"] == "failed" and "forcing.omega_rad_s" in by["broken"]["reason"]
    assert by["aborts"]["status"] == "aborted" and "travel" in by["aborts"]["reason"]
    with Catalog(tmp_path / "catalog.sqlite") as cat:
        assert {r["name"]: r["status"] for r in cat.rows()} == {n: r["status"] for n, r in by.items()}
        csv = cat.export_csv(tmp_path / "r.csv").read_text().splitlines()
        table = pq.read_table(cat.export_parquet(tmp_path / "r.parquet")).to_pylist()
    assert len(csv) == 5 and csv[0].startswith("name,hash,status")
    ok = [r for r in table if r["status"] == "done"]
    assert len(ok) == 2 and all(r["forcing.omega_rad_s"] in (3.0, 4.0) and r["zeta"] > 0 for r in ok)


@pytest.mark.slow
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
    p = subprocess.run([sys.executable, "-m", "vivrig.cli", "campaign", "export", str(tmp_path / "c")],
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0 and (tmp_path / "c" / "results.parquet").is_file()


@pytest.mark.parametrize(
    "body, says",
    [
        ('experiment = "nope.toml"', "does not exist"),
        (f'experiment = "{FR}"\n[matrix]\n"x" = []', "matrix.x"),
        (f'experiment = "{FR}"\nrepeat = 2', "repeat"),
    ],
)
def test_bad_campaign_files_name_the_problem(tmp_path, body, says):
    (tmp_path / "c.toml").write_text(body)
    with pytest.raises(ConfigError, match=says):
        load_campaign(tmp_path / "c.toml")
