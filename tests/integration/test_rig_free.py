"""Rig-free runs: the water model on an ideal structure, with no drive, controller or load
cells (docs/fluid-models.md, "Rig-free")."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from runs import FREE, rig_free
from vivrig.analysis import analyze
from vivrig.analysis.energy import energy_balance
from vivrig.analysis.record import load_h5
from vivrig.errors import ConfigError, VivrigError
from vivrig.physics import displaced_mass
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]


def test_the_fluid_energy_balance_closes_on_an_ideal_structure(tmp_path):
    """The shipped tow (m* = 4, ζ_c = 0.01, ω_n = 3.8 rad/s) with a harvester ζ_h = 0.01, rig
    free: the fluid's power in less the structure's growing energy is the structural plus
    harvester damping power within 0.5 %, and the harvester's recorded power is c_h⟨ẏ²⟩."""
    r, out = rig_free(tmp_path, "harvest", "structure.damper.zeta_harvester=0.01")
    a = analyze(r)
    M = 4.0 * displaced_mass(r.constants.rho, r.constants.D, r.constants.L)
    b, c_h = 2 * 0.01 * 3.8 * M, 2 * 0.01 * 3.8 * M
    e = energy_balance(r, b + c_h, a.steady_window_s)
    assert e.closure == pytest.approx(1.0, abs=0.005), e
    assert abs(e.fluid_in / e.damping_out - 1) > 2 * abs(e.closure - 1)  # the storage term matters
    with h5py.File(out) as f:
        assert f.attrs["backend"] == "rig_free" and "amplifier_cutoff_hz" not in json.loads(
            f.attrs["constants"]
        )
        v = f["channels/v_cmd"][...]
        assert np.allclose(f["channels/p_harvest"][...], c_h * v**2, rtol=1e-9, atol=1e-15)
    # Eq. 7's ζ on an ideal structure is its own ζ_c + ζ_h to the energy the motion still gains
    assert a.summary["zeta"][0] == pytest.approx(0.02, rel=0.03)


def test_a_rig_free_run_goes_where_the_rig_cannot(tmp_path):
    """At m* = 0.5 every compensation on the reference rig is refused (below m* ≈ 2.4); rig
    free, the same structure responds, at a frequency well above its natural frequency in
    still water ω_n √(m*/(m* + C_A)), as light structures do (Govardhan & Williamson 2000)."""
    with pytest.raises(VivrigError):
        execute(load_experiment(FREE, ["structure.m_star=0.5"]), tmp_path / "refused.h5")
    for m_star in (0.1, 0.5):
        r, _ = rig_free(tmp_path, f"light{m_star}", f"structure.m_star={m_star}", "duration_s=60")
        a = analyze(r)
        w_still_water = 3.8 * np.sqrt(m_star / (m_star + 1.0))
        assert 0.3 < a.summary["A_D"][0] < 1.5 and a.summary["omega"][0] / w_still_water > 1.2, (
            m_star,
            a.summary,
        )


def test_a_rig_free_run_can_start_displaced(tmp_path):
    r, _ = rig_free(tmp_path, "displaced", "twin.start_displacement_m=0.05", "duration_s=10")
    assert r.y[0] == pytest.approx(0.05, abs=1e-12) and abs(r.y[1] - 0.05) < 1e-5  # at rest there


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (
            ["twin.rig_free=true", "mode=pluck"],
            'a rig-free run is free vibration \\(mode = "free" or "tow"\\)',
        ),
        (["twin.start_displacement_m=0.05"], "only for a rig-free run"),
        (["twin.rig_free=true", "twin.start_displacement_m=0.3"], "inside supervisor.soft_travel_m"),
        (["twin.rig_free=true", "twin.rig_free_step_s=0.01"], "rig_free_step_s"),
    ],
)
def test_a_rig_free_run_that_cannot_be_is_refused_naming_the_key(sets, says):
    with pytest.raises(ConfigError, match=says):
        load_experiment(FREE, sets)


def test_the_energy_balance_refuses_a_rigs_amplified_lift(tmp_path):
    out = tmp_path / "rig.h5"
    execute(load_experiment(FREE, ["duration_s=20"]), out)
    from vivrig.errors import DataError

    with pytest.raises(DataError, match="passed the load cells' amplifier"):
        energy_balance(load_h5(out), 1.0, (5.0, 15.0))
