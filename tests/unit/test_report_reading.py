"""How the report reads ours against the paper: tolerances set against the effect each row
measures, three verdicts, the paper's places derived from its text, and fitted paths that do
not zig-zag through clustered runs."""

import numpy as np
import pytest

from vivrig import paper_values as pv
from vivrig.report.curves import fitted_path
from vivrig.report.verdicts import AGREES, BETTER, MISS, reading, tolerance_text, verdict


def test_a_peak_amplitude_must_be_nearer_its_own_series_than_the_neighbours():
    """The paper's A/D at ζ_s = 0.01 and 0.02 differ by 0.05 (4.5 %): a 10 % tolerance could not
    tell them apart; half the gap to each neighbour can."""
    r = reading("peak_A_D_zeta_s_0.01")
    assert (r.lo, r.hi) == pytest.approx((1.125, 1.175))  # 1.15 ± (1.15 − 1.1)/2
    assert r.hi - r.lo < pv.PEAK_A_D[0.01] - pv.PEAK_A_D[0.02] + 1e-12
    r2 = reading("peak_A_D_zeta_s_0.02")
    assert (r2.lo, r2.hi) == pytest.approx((0.975, 1.125))  # half the gaps to 0.85 and to 1.15
    assert verdict(r, 1.13, 1.15)[1] == AGREES
    assert verdict(r, 1.10, 1.15)[1] == MISS  # the ζ_s = 0.02 value is not the ζ_s = 0.01 peak
    assert verdict(r2, 1.06, 1.1)[1] == AGREES
    assert "nearer the paper's value" in tolerance_text(r2) and "4.5 %" in tolerance_text(r2)


def test_three_verdicts():
    slope = reading("delta_zeta_slope_ms_per_rad_auto")
    assert verdict(slope, -0.0067, -2.78)[1] == BETTER == "better than the paper"
    assert verdict(slope, -3.0, -2.78)[1] == MISS
    paper_ctl = reading("delta_zeta_slope_ms_per_rad_paper_controller")
    assert verdict(paper_ctl, -2.59, -2.78)[1] == AGREES
    assert verdict(paper_ctl, -0.37, -2.78)[1] == MISS  # the lead's slope is not the lag's
    assert verdict(reading("damping_correction_max_error_auto"), 1e-4, 0.003)[1] == BETTER
    assert verdict(reading("forced_zero_crossing_A_D_V_r_5.5"), 1.2, 0.1)[1] == MISS


def test_the_peaks_place_is_compared_where_the_text_puts_it():
    """A/D: "a little above V_rm = 5" and "V_r between 5.75 and 6"; C_lv: "V_rm ≈ 5"."""
    assert pv.PEAK_A_D_V_RM == (5.0, 6.0) and pv.PEAK_C_LV_V_RM == (4.75, 5.25)
    place = reading("peak_A_D_V_rm_zeta_s_0.01")
    assert verdict(place, 5.81, 5.5)[1] == AGREES and verdict(place, 4.9, 5.5)[1] == MISS
    assert verdict(place, 6.3, 5.5)[1] == MISS
    clv = reading("peak_C_lv_V_rm_zeta_s_0.05")
    assert verdict(clv, 5.19, 5.0)[1] == AGREES and verdict(clv, 5.8, 5.0)[1] == MISS
    assert "derived" in place.source and "5.75 and 6" in place.source


def test_the_fitted_path_follows_the_series_not_v_rm_order():
    """Runs made at V_rn 3…8: below lock-in they barely move and sit at V_rm ≈ 4.7 beside the
    locked-in runs at the same V_rm. The path is fitted against V_rn, so it passes through
    both clusters in the series' order; a curve in V_rm would average them to ≈ half."""
    v_rn = np.linspace(3.0, 8.0, 26)
    locked = v_rn >= 4.6
    v_rm = np.where(locked, 4.7 + 0.3 * (v_rn - 4.6), 4.7 + 0.01 * (v_rn - 3.0))
    a_d = np.where(locked, 1.0 - 0.1 * (v_rn - 4.6), 0.02)
    gx, gy = fitted_path(v_rn, v_rm, a_d)
    assert len(gx) == len(gy) == 300
    # at the series' two ends the path sits on the runs: the quiet cluster and the locked branch
    assert gy[0] == pytest.approx(0.02, abs=1e-3) and gx[0] == pytest.approx(4.7, abs=1e-2)
    assert gy[-1] == pytest.approx(a_d[-1], abs=0.02) and gx[-1] == pytest.approx(v_rm[-1], abs=0.05)
    # every run lies near the path (its nearest point in the plane, in plot units)
    for x, y in zip(v_rm, a_d, strict=True):
        assert np.min(np.hypot((gx - x) / 1.0, (gy - y) / 1.0)) < 0.08
    assert all(len(a) == 0 for a in fitted_path([1, 2, 3], [1, 2, 3], [1, 2, 3]))  # too few to fit
