"""Campaigns: executors agree, reruns resume, a broken run is reported and the rest finish."""

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from runs import ANALYSIS, FR, freqresp_jobs, summaries
from vivrig.campaign import Catalog, Job, load_campaign, run_jobs
from vivrig.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def test_rerun_skips_complete_runs_and_redoes_a_lost_one(tmp_path):
    first = run_jobs(freqresp_jobs(), tmp_path)
    (tmp_path / first[1]["path"]).unlink()  # a lost record (paths are relative to the campaign folder)
    seen = []
    again = run_jobs(freqresp_jobs(), tmp_path, progress=lambda k, n, row: seen.append((k, n, row["name"])))
    assert seen == [(1, 1, "w=4.0")]
    assert [r.get("skipped", False) for r in again] == [True, False, True]
    assert summaries(first) == summaries(again)


def test_runs_analysed_in_memory_keep_their_rows_not_their_records(tmp_path):
    """The demo's water series left 0.6 GB of records; a job without `keep_record` gives the
    same results, writes no record, and a rerun keeps its row instead of running again."""
    from dataclasses import replace

    kept = run_jobs(freqresp_jobs((3.0, 4.0)), tmp_path / "kept")
    light = [replace(j, keep_record=False) for j in freqresp_jobs((3.0, 4.0))]
    first = run_jobs(light, tmp_path / "light")
    assert summaries(first) == summaries(kept) and all(r["path"] == "" for r in first)
    assert not list((tmp_path / "light").rglob("*.h5"))
    again = run_jobs(light, tmp_path / "light")
    assert [r.get("skipped", False) for r in again] == [True, True]
    wanted = run_jobs(freqresp_jobs((3.0,)), tmp_path / "light")  # asked for the record now: it runs
    assert not wanted[0].get("skipped") and (tmp_path / "light" / wanted[0]["path"]).is_file()


def test_a_broken_run_is_reported_and_the_others_finish(tmp_path):
    js = [*freqresp_jobs((3.0, 4.0)), Job("broken", FR, ("forcing.omega_rad_s=-2",), ANALYSIS),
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
