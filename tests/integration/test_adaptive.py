"""Adaptive campaigns on the twin: the map a GP learns of C_lv(A*, V_r) from runs it chose,
written as NetCDF; the domain held inside the rig's limits; a resumed campaign making the same
choices; trips recorded and learned as such; the CLI."""

import json
import sqlite3

import numpy as np
import pytest
import xarray as xr

from conftest import run_cli
from vivrig.campaign import load_adaptive, run_adaptive
from vivrig.campaign.adaptive import FAILED, learned
from vivrig.errors import ConfigError
from vivrig.shipped import example


def _campaign(tmp_path, params: str, *, learn="C_lv", goal="map", budget=6, batch=2, extra="", sets="",
              experiment="vcta/forced-water.toml", analysis='skip_s = 15.0\nforce_channel = "lift"'):  # fmt: skip
    f = tmp_path / "c.toml"
    f.write_text(
        f'experiment = "{example(experiment)}"\n{sets}\n[adaptive]\nlearn = "{learn}"\ngoal = "{goal}"\n'
        f"budget = {budget}\nbatch = {batch}\nseed = 1\n{extra}\n[adaptive.parameters]\n{params}\n"
        f"[analysis]\n{analysis}\n"
    )
    return f


def test_a_forced_map_is_learned_from_runs_it_chose_and_written_as_netcdf(tmp_path):
    """Eight tows over A* 0.1–1.2, V_r 4–8 (Re 19 000): the runs land where the map asked, the
    physics is the twin's (C_lv > 0 at small A* in lock-in; < 0 at large A* outside it, at
    V_r 4.4 and 7.5, where the wake takes energy out of the motion), and map.nc holds the posterior on a grid,
    every run with its order, and the accuracy after each round falling."""
    _, problem = load_adaptive(_campaign(tmp_path, "A_star = [0.1, 1.2]\nV_r = [4.0, 8.0]", budget=10))
    res = run_adaptive(problem, tmp_path / "c")
    assert [s.index for s in res.samples] == list(range(10))
    assert all(s.row["status"] == "done" for s in res.samples)
    rows = {s.row["hash"] for s in res.samples}
    assert len(rows) == 10  # every run its own (run i is seeded i)
    for s in res.samples:  # what ran is the point chosen: the record's A* and V_r
        summ = s.row["summary"]
        assert summ["A_D"][0] == pytest.approx(s.point["A_star"], rel=0.02)
        assert summ["V_rm"][0] == pytest.approx(s.point["V_r"], rel=0.01)
    ds = xr.open_dataset(tmp_path / "c" / "map.nc", engine="h5netcdf")
    assert ds["mean"].dims == ("A_star", "V_r") and ds["mean"].shape == (61, 61)
    assert float(ds["std"].min()) >= 0 and ds.attrs["runs"] == 10
    np.testing.assert_array_equal(ds["run_order"].values, np.arange(1, 11))
    low = float(ds["mean"].sel(A_star=0.3, V_r=5.5, method="nearest"))
    below = float(ds["mean"].sel(A_star=1.1, V_r=4.4, method="nearest"))
    above = float(ds["mean"].sel(A_star=1.1, V_r=7.5, method="nearest"))
    assert low > 0.2 and below < 0 and above < 0, (low, below, above)
    acc = ds["accuracy_value"].values
    assert len(acc) >= 3 and acc[-1] < acc[0]
    view = json.loads((tmp_path / "c" / "map.json").read_text())
    assert view["names"] == ["A_star", "V_r"] and len(view["runs"]) == 10 and len(view["mean"]) == 31
    assert (tmp_path / "c" / "map.png").stat().st_size > 10_000


def test_a_resumed_campaign_makes_the_same_choices_and_reruns_nothing(tmp_path):
    """Stopped after 6 runs (its budget then), run again with a budget of 8: the first six are
    the catalog's (not rerun), and runs 7 and 8 are those a campaign of 8 from scratch chooses."""
    params = "A_star = [0.1, 1.2]\nV_r = [4.0, 8.0]"
    _, whole = load_adaptive(_campaign(tmp_path, params, budget=8))
    full = run_adaptive(whole, tmp_path / "full")
    _, first = load_adaptive(_campaign(tmp_path, params, budget=6))
    run_adaptive(first, tmp_path / "resumed")
    _, again = load_adaptive(_campaign(tmp_path, params, budget=8))
    resumed = run_adaptive(again, tmp_path / "resumed")
    assert [s.point for s in resumed.samples] == [s.point for s in full.samples]
    assert [bool(s.row.get("skipped")) for s in resumed.samples] == [True] * 6 + [False] * 2


def test_a_domain_the_rig_cannot_run_is_refused_before_anything_runs(tmp_path):
    """A* up to 4 is 0.30 m of amplitude, beyond the supervisor's soft travel: the corner is named."""
    _, problem = load_adaptive(_campaign(tmp_path, "A_star = [0.1, 4.0]\nV_r = [4.0, 8.0]"))
    with pytest.raises(ConfigError) as err:
        run_adaptive(problem, tmp_path / "c")
    msg = str(err.value)
    assert "corner A_star = 4" in msg and "soft_travel" in msg and "shrink the range" in msg
    assert not (tmp_path / "c" / "runs").exists() or not list((tmp_path / "c" / "runs").iterdir())


def test_a_reduced_parameter_of_the_other_mode_is_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"adaptive.parameters.V_rn.*free runs; the experiment is forced"):
        load_adaptive(_campaign(tmp_path, "V_rn = [3.0, 12.0]"))


def test_runs_that_trip_are_catalogued_so_and_learned_as_failures(tmp_path):
    """Free vibration at m* = 4 with the supervisor's soft travel cut to 40 mm: runs in lock-in
    (A* ≈ 0.6–1.1, 45–85 mm) trip, those past it do not. The trips are catalogued as aborted,
    the classifier learns them (map.nc's P(trip) high where they tripped, low where runs were
    done), and the picks it puts above 0.3 are catalogued as refused, not run."""
    f = _campaign(
        tmp_path, "V_rn = [3.0, 12.0]", learn="A_D", budget=8, batch=2, experiment="vcta/free.toml",
        sets='set = ["supervisor.soft_travel_m=0.04", "duration_s=60"]', analysis="skip_s = 20.0",
    )  # fmt: skip
    _, problem = load_adaptive(f)
    res = run_adaptive(problem, tmp_path / "c")
    status = [s.row["status"] for s in res.samples]
    assert "aborted" in status and "done" in status, status
    assert all("soft travel limit" in s.row["reason"] for s in res.samples if s.row["status"] == "aborted")
    _, _, _, failed = learned(res.samples, problem)
    assert list(failed) == [s in FAILED for s in status], status
    with sqlite3.connect(tmp_path / "c" / "catalog.sqlite") as db:
        cat = db.execute("SELECT name, status, reason FROM runs").fetchall()
    assert sorted(st for n, st, _ in cat if n.startswith("#")) == sorted(status)
    refused = [(n, why) for n, st, why in cat if st == "refused"]
    assert refused and len(refused) == len(res.refused)
    assert all("above adaptive.max_trip_probability = 0.3" in why for _, why in refused)
    ds = xr.open_dataset(tmp_path / "c" / "map.nc", engine="h5netcdf")
    where = {st: float(np.median([s.point["V_rn"] for s in res.samples if s.row["status"] == st]))
             for st in ("aborted", "done")}  # fmt: skip
    p_in = float(ds["p_trip"].sel(V_rn=where["aborted"], method="nearest"))
    p_out = float(ds["p_trip"].sel(V_rn=where["done"], method="nearest"))
    assert p_in > 0.5 > p_out, (p_in, p_out)


def test_the_cli_runs_a_shipped_adaptive_campaign_by_name(tmp_path):
    p = run_cli("campaign", "run", "vcta/adaptive-clv-zero.toml", "--budget", "12", cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "12 runs of 12" in p.stdout and "map:" in p.stdout and "expected fraction" in p.stdout
    ds = xr.open_dataset(tmp_path / "adaptive-clv-zero" / "map.nc", engine="h5netcdf")  # in the cwd
    a = ds["contour_A_star"].values
    assert np.isfinite(a).sum() > 10 and 0.3 < np.nanmedian(a) < 1.2
    p = run_cli("campaign", "run", "vcta/adaptive-clv-zero.toml", "--budget", "1", cwd=tmp_path)
    assert p.returncode == 2 and "budget" in p.stderr and "greater than or equal to 2" in p.stderr


@pytest.mark.parametrize("name", ["adaptive-forced-map", "adaptive-clv-zero", "adaptive-free-response"])
def test_every_shipped_adaptive_campaign_reads_and_its_domain_is_inside_the_rig(name):
    """The examples' whole domains can run (every corner built as a run configuration)."""
    spec, problem = load_adaptive(example(f"vcta/{name}.toml"))
    problem.check_domain()
    assert spec.adaptive is not None and spec.adaptive.budget >= 40
    assert set(problem.domain.names) in ({"A_star", "V_r"}, {"V_rn", "structure.zeta_c"})


def test_the_notebook_runs_an_adaptive_campaign_as_the_cli_does(tmp_path):
    """`vivrig.run_campaign` of an adaptive file: one row per run chosen, in order, each with the
    keys it set and its result (not an empty table, as a matrix of no keys would give)."""
    import vivrig

    f = _campaign(tmp_path, "A_star = [0.1, 1.2]\nV_r = [4.0, 8.0]", budget=8)
    df = vivrig.run_campaign(f, tmp_path / "c")
    assert len(df) == 8 and list(df["status"]) == ["done"] * 8
    assert df["name"].str.startswith("#00").all() and df["C_lv"].notna().all()
    assert (df["forcing.amplitude"] / 0.0762).between(0.1, 1.2).all()


def test_a_quantity_no_run_can_give_is_refused_once_the_first_runs_show_it(tmp_path):
    """C_lv of forced runs in air without a tow is NaN in every run: the campaign stops after
    its first round with an error naming the key and why, instead of spending its budget on a
    map of nothing; the runs it did are catalogued."""
    f = _campaign(tmp_path, '"forcing.amplitude" = [0.01, 0.05]', budget=10, experiment="vcta/forced.toml",
                  analysis="skip_s = 5.0")  # fmt: skip
    p = run_cli("campaign", "run", f, "--out", tmp_path / "c")
    assert p.returncode == 2 and "adaptive.learn = 'C_lv'" in p.stderr and "towing speed" in p.stderr
    with sqlite3.connect(tmp_path / "c" / "catalog.sqlite") as db:
        assert db.execute("SELECT count(*) FROM runs WHERE status = 'done'").fetchone()[0] == 4
