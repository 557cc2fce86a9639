"""Nonlinear virtual structures in water: lock-in moves with the frequency at amplitude, and the
shipped hardening campaign peaks where its stiffening says (docs/structures.md)."""

from __future__ import annotations

import pytest


def test_in_water_a_nonlinear_spring_shifts_lock_in_as_its_frequency_at_amplitude_says(tmp_path):
    """Free vibration in water through lock-in (m* = 4, ζ_c = 0.01), with a hardening and a
    softening spring beside the linear one, as `vivrig demo --only structures` runs it, and
    the report it makes. The response peak moves in V_rn by the ratio ω_eq/ω_n at the peak's
    amplitude (within 2 %), and against V_r,eq = 2πU/(ω_eq(A) D) the nonlinear responses
    collapse onto the linear one (Mackowski & Williamson 2013): the hardening one at least 4
    times closer than against V_rn (7.3 measured), the softening one, whose well allows only a
    2 % shift inside a short travel, 2 times (2.6 measured)."""
    from vivrig.config import reference_rig_path
    from vivrig.experiments.paper import QUICK, run_all
    from vivrig.report.html import build_report, load_results

    run_all(reference_rig_path(), tmp_path, QUICK, only=("structures",))
    lock = load_results(tmp_path)["structures"]["lock_in"]
    for kind, closer in (("hardening", 4.0), ("softening", 2.0)):
        c = lock[kind]["collapse"]
        assert c["points"] >= 8
        assert c["peak_shift"] == pytest.approx(c["predicted_peak_shift"], rel=0.02), (kind, c)
        assert c["rms_against_V_r_eq"] < c["rms_against_V_rn"] / closer, (kind, c)
    assert lock["hardening"]["collapse"]["predicted_peak_shift"] > 1.1  # a shift the check can see
    page = build_report(tmp_path).read_text()
    assert "Nonlinear virtual structures" in page and page.count("<img") == 3
    assert (tmp_path / "figures" / "structures_lock_in.png").is_file()
    # the two-axis checks ride in the same stage: their rows and the orbit figure
    assert "forced (2ω, ω), θ = 0°: shape, f_x/f_y, θ" in page and "figure-eight" in page
    assert (tmp_path / "figures" / "structures_orbit.png").is_file()


def test_the_shipped_hardening_campaign_peaks_where_its_stiffening_says(tmp_path):
    """`examples/vcta/structures-campaign.toml` through the campaign engine: every tow done,
    and the response peaks at a lower ω_n than the linear structure's 3.8–4.2 rad/s, by about
    the √(1 + ¾ α A²) ≈ 1.15 its amplitude gives (docs/structures.md)."""
    import vivrig

    df = vivrig.run_campaign("vcta/structures-campaign.toml", tmp_path / "c", workers=2)
    assert len(df) == 7 and set(df["status"]) == {"done"}
    top = df.loc[df["A_D"].idxmax()]
    assert 1.05 < top["A_D"] < 1.2 and top["structure.omega_n"] in (3.0, 3.4), top.to_dict()
