"""The harness that sets the water model beside published free-vibration features
(docs/fluid-models.md, "Against published measurements"): the published relations as their
sources state them, the end-of-synchronization rule, and rig-free tows on the upper branch,
the lower branch and past the end of synchronization."""

from __future__ import annotations

import math

import pytest

from vivrig.experiments import water_features as W


def test_the_published_relations_follow_the_effective_added_mass_of_the_lower_branch():
    # f* = √((m* + C_A)/(m* + C_EA)) with C_EA = −0.54 (Govardhan & Williamson 2000)
    for m in (1.0, 2.4, 4.0, 10.0, 20.0):
        assert W.lower_branch_frequency(m) ** 2 * (m - 0.54) == pytest.approx(m + 1.0)
        # the end of synchronization is at the true reduced velocity U/(f D) ≈ 9.25
        assert W.synchronization_end(m) / W.lower_branch_frequency(m) == pytest.approx(9.25)
    assert W.synchronization_end(10.0) == pytest.approx(9.97, abs=0.01)
    # below the critical mass, synchronization forever (Govardhan & Williamson 2002)
    assert math.isinf(W.synchronization_end(0.5)) and math.isinf(W.lower_branch_frequency(0.54))


def test_the_end_of_synchronization_is_the_last_locked_tow_of_the_peaks_run():
    rows = [
        {"U_star": u, "A_star": a}
        for u, a in [(3, 0.01), (5, 1.1), (7, 0.9), (9, 0.3), (11, 0.05), (13, 0.4)]
    ]
    assert W.measured_end(rows) == 9  # a later stray response does not extend it
    assert math.isinf(W.measured_end(rows[:4]))  # still locked at the last tow: no end seen


def test_a_rig_free_tow_in_the_upper_branch_responds_near_f_n_at_the_published_amplitude(tmp_path):
    """m* = 10, U* = 5.5, ζ = 0.002: the upper branch, f* ≈ 1 at high mass ratio, and A* near
    the Govardhan–Williamson peak at this mass–damping and Re (≈ 1.1-1.2)."""
    got = W.tow(tmp_path, 10.0, 5.5)
    assert got["f_star"] == pytest.approx(1.0, abs=0.05)
    assert 1.0 < got["A_star"] < 1.3


def test_the_lower_branch_holds_the_published_frequency_and_amplitude(tmp_path):
    """m* = 10 past the phase jump, U* = 7–9: A* ≈ 0.6 (Khalak & Williamson 1999, m* = 10.1),
    within 15 %, and f* = √((m* + C_A)/(m* − 0.54)) (Govardhan & Williamson 2000) within 5 %;
    m* = 4, U* = 8–10, the same frequency law: the response no longer drifts up with U*."""
    for m, u_stars in ((10.0, (7.0, 8.0, 9.0)), (4.0, (8.0, 9.0, 10.0))):
        rows = [W.tow(tmp_path, m, u) for u in u_stars]
        for r in rows:
            assert r["f_star"] == pytest.approx(W.lower_branch_frequency(m), rel=0.05), r
            if m == 10.0:
                assert r["A_star"] == pytest.approx(0.6, rel=0.15), r
            assert 0.45 < r["A_star"] < 0.8, r  # well below the upper branch's ≈ 1.1-1.2


def test_synchronization_ends_near_the_published_reduced_velocity(tmp_path):
    """Govardhan & Williamson (2002): U*_end ≈ 9.25 f*_lower, 10.0 at m* = 10 and 11.1 at
    m* = 4. The model's last locked tow and first released one bracket it within one step."""
    for m, locked, released in ((10.0, 9.0, 11.0), (4.0, 10.0, 14.0)):
        assert locked < W.synchronization_end(m) < released
        assert W.tow(tmp_path, m, locked)["A_star"] > 0.5
        assert W.tow(tmp_path, m, released)["A_star"] < 0.2


def test_a_feature_meets_the_literature_within_its_range_widened_by_its_kind():
    """15 % for an amplitude, 5 % for a frequency; a range "< 0.1" widens to < 0.115."""
    from vivrig.experiments.literature_features import FEATURES

    by_key = {f.key: f for f in FEATURES}
    quiet, lower_f = by_key["quiet_wake_4"], by_key["light_frequency_1.0"]
    assert quiet.meets(0.114) and not quiet.meets(0.116) and quiet.meets(0.0)
    f = lower_f.low  # √(2/0.46) = 2.085 at m* = 1
    assert f == pytest.approx(2.085, abs=1e-3)
    assert lower_f.meets(1.04 * f) and not lower_f.meets(1.06 * f) and not lower_f.meets(0.94 * f)
    assert {x.number for x in FEATURES} == {1, 2, 3, 4, 5, 6}  # every feature of the list


def test_a_heavy_structure_keeps_its_lower_branch_only_from_a_displaced_start(tmp_path):
    """Feature 5 as the twin has it today (docs/fluid-models.md, "Six features against the
    literature"): m* = 20, U* = 9, A* ≈ 0.6 in the experiments. From one diameter's start both
    seeds land on the lower branch (0.59); from rest the wake never takes hold (0.03)."""
    from vivrig.experiments.literature_features import FEATURES, measure

    (row,) = measure(tmp_path, tuple(f for f in FEATURES if f.key == "heavy_lower_branch"))
    assert len(row["rest"]) == len(row["displaced"]) == 2
    assert all(a == pytest.approx(0.6, rel=0.15) for a in row["displaced"]), row
    assert all(a < 0.1 for a in row["rest"]), row
    assert not row["meets"] and row["spread"] > 0.4
