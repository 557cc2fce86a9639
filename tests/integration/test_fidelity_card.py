"""The water model's fidelity card: its entries carry the twin's measured value beside the
literature's, a record made in simulated water carries the card and the entries its run falls
in, and `vivrig analyze` warns of them."""

import json
import math

import pytest

from conftest import run_cli
from vivrig.experiments import fidelity_card as fc
from vivrig.experiments.water_features import synchronization_end

D, U = 0.0762, 0.25


def _free(m_star: float, u_star: float, two_axis: bool = False) -> fc.Conditions:
    """A free run's conditions at U* (in water) for m*: its ω_n in vacuum from f_N."""
    f_n = U / (u_star * D)
    w_n = 2 * math.pi * f_n * math.sqrt((m_star + 1) / m_star)
    return fc.conditions_of("free", {"m_star": m_star, "omega_n": w_n, "U": U, "D": D}, two_axis)


def test_every_entry_has_its_twin_value_and_its_source():
    shipped = fc.measured()
    assert shipped["command"] == "benchmarks/run.py fidelity-card --write" and shipped["measured_on"]
    assert set(shipped["twin"]) == {e.key for e in fc.ENTRIES} == set(fc.MEASURES)
    for e in fc.card():
        assert any(ch.isdigit() for ch in e["twin"]) and "(" in e["source"] and e["literature"], e
    twin = shipped["twin"]
    # each one a deviation, in numbers: the twin against the literature's value
    assert min(twin["light_desynchronization"]["A_star"]) > 0.2  # literature: ≈ 0 past U* ≈ 19
    assert max(twin["heavy_from_rest"]["A_star"]) < 0.2  # literature: the lower branch, A* ≈ 0.6
    assert twin["forced_clv"]["C_lv"] > 0.6  # literature: at most 0.5–0.6
    assert twin["two_axis_super_upper"]["A_x_D"] < 0.1  # literature: ≈ 0.3 D


def test_each_region_holds_its_measured_condition_and_not_the_papers_peak():
    assert fc.applies(_free(2.4, 4.5)) == ["initial_branch"]
    assert fc.applies(_free(1.0, 30.0)) == ["light_desynchronization"]
    assert fc.applies(_free(1.0, 15.0)) == []  # before the published end (19.3): synchronized, as published
    assert fc.applies(_free(4.0, 14.0)) == ["quiet_wake"]
    assert fc.applies(_free(20.0, 9.0)) == ["heavy_from_rest"]
    assert fc.applies(_free(4.0, 6.0, two_axis=True)) == ["two_axis_super_upper"]
    forced = fc.conditions_of("forced", {"m_star": 4, "omega_n": 5, "U": U, "D": D},
                              False, {"omega_rad_s": 2 * math.pi * U / (5.5 * D), "amplitude": 0.4 * D})  # fmt: skip
    assert forced.v_r == pytest.approx(5.5) and fc.applies(forced) == ["forced_clv"]
    # the paper's free runs at their peak (m* = 4, ω_n = 3.8 rad/s) fall in none
    peak = fc.conditions_of("free", {"m_star": 4.0, "omega_n": 3.8, "U": U, "D": D}, False)
    assert fc.applies(peak) == [] and peak.u_star < synchronization_end(4.0)


def test_a_run_in_simulated_water_carries_the_card_and_analyze_warns(tmp_path):
    """A rig-free tow at m* = 1, U* = 30 (past the published end of synchronization): its
    record names the entry, and `vivrig analyze` warns of it with both numbers."""
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    m, u_star = 1.0, 30.0
    f_n = U / (u_star * D)
    w_n = 2 * math.pi * f_n * math.sqrt((m + 1) / m)
    out = tmp_path / "light.h5"
    L = load_experiment(_free_toml(), [
        "twin.rig_free=true", f"structure.m_star={m}", "structure.zeta_c=0.002", f"structure.omega_n={w_n}",
        "duration_s=120", "tow.tank_length_m=31"])  # fmt: skip
    execute(L, out)
    import h5py

    with h5py.File(out) as f:
        got = json.loads(f.attrs["water_fidelity"])
    assert got["applies"] == ["light_desynchronization"] and len(got["card"]) == len(fc.ENTRIES)
    p = run_cli("analyze", out, check=True)
    said = " ".join(p.stdout.split())
    twin = fc.measured()["twin"]["light_desynchronization"]["text"]
    assert "warning: the twin's water is known to differ here" in said and twin in said
    assert "Govardhan & Williamson (2002)" in said
    js = json.loads(run_cli("analyze", out, "--json", check=True).stdout)
    assert len(js["warnings"]) == 1


def test_a_run_in_air_carries_no_card(tmp_path):
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    out = tmp_path / "air.h5"
    execute(load_experiment(_free_toml(), ["fluid=air", "duration_s=5"]), out)
    import h5py

    with h5py.File(out) as f:
        assert "water_fidelity" not in f.attrs


def _free_toml():
    from vivrig.shipped import find

    return find("vcta/free.toml")
