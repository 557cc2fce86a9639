"""`--compensation auto` at every ω_n it can judge: up to a tenth of the structural band's top
(30 rad/s on the reference rig), and a named refusal above it. Before, auto crashed at
ω_n >= 35 rad/s with a numpy error (10 ω_n lay past the band, so its readings had no points),
and so did `free.toml` tows there."""

import pytest

from conftest import run_cli
from vivrig.design import Compensation, design_controller, from_nondimensional
from vivrig.design.margins import STRUCTURAL_BAND
from vivrig.errors import DesignError


@pytest.mark.parametrize("omega_n", [5.0, 20.0, 30.0])
def test_auto_designs_a_stable_loop_up_to_the_structural_band(rig, omega_n):
    s = from_nondimensional(rig, m_star=4.0, zeta_c=0.02, omega_n=omega_n)
    d = design_controller(rig, s, Compensation.auto)
    assert d.closed_loop_radius < 1.0
    m = d.margins
    assert m.gain_margin_db is not None and m.gain_margin_db > 6.0  # MIN_GAIN_MARGIN_DB
    assert m.structural_max_loop_gain < 1.0  # the band's readings exist and keep |L| below 1
    assert d.prediction.natural_frequency == pytest.approx(omega_n, rel=0.02)


@pytest.mark.parametrize("omega_n", [35.0, 100.0])
def test_auto_above_a_tenth_of_the_band_is_refused_naming_the_limit(rig, omega_n):
    s = from_nondimensional(rig, m_star=4.0, zeta_c=0.02, omega_n=omega_n)
    with pytest.raises(
        DesignError, match=rf"allowed with auto: omega_n <= {STRUCTURAL_BAND[1] / 10:g} rad/s"
    ):
        design_controller(rig, s, Compensation.auto)


def test_a_free_tow_with_auto_at_35_rad_s_is_refused_by_name_and_without_auto_runs(tmp_path):
    args = ("run", "vcta/free.toml", "--out", tmp_path / "f.h5", "--set", "structure.omega_n=35",
            "--set", "duration_s=10")  # fmt: skip
    p = run_cli(*args, "--set", "design.compensation=auto")
    assert (
        p.returncode == 2 and "allowed with auto: omega_n <= 30" in p.stderr and "Traceback" not in p.stderr
    ), p.stderr
    p = run_cli(*args, "--set", "design.compensation=lead", "--set", "structure.zeta_c=0.05")
    assert p.returncode == 0 and "verdict valid" in p.stdout, p.stdout + p.stderr
