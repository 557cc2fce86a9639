"""Identification from an in-air sweep on a twin whose truth differs from the nominal rig."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import run_cli
from vivrig.analysis import load_record
from vivrig.config import load_rig, read_toml, rig_from_dict
from vivrig.design import Compensation, design_controller, from_nondimensional, predict
from vivrig.identify import calibrate

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "examples" / "vcta" / "rig.toml"
TRUTH = {"loop.delay_s": 0.00375, "cylinder.M_c": 7.8, "load_cells.filter_cutoff_hz": 30.0}
# the default twin: A/D noise and resolution, encoder quantization and the rig's 1 mm backlash
SETS = [
    "twin.substeps=4",
    'twin.truth={"loop.delay_s"=0.00375,"cylinder.M_c"=7.8,"load_cells.filter_cutoff_hz"=30.0}',
]


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    ident, toml = calibrate(RIG, SETS)
    path = tmp_path_factory.mktemp("ident") / "identified.toml"
    path.write_text(toml)
    return ident, path


def _truth_rig():
    d = read_toml(RIG)
    d["loop"]["delay_s"] = TRUTH["loop.delay_s"]
    d["cylinder"]["M_c"] = TRUTH["cylinder.M_c"]
    d["load_cells"]["filter_cutoff_hz"] = TRUTH["load_cells.filter_cutoff_hz"]
    d["controller"]["inertia_mass"] = 8.0
    return rig_from_dict(d)


def test_identifies_delay_filter_mass_and_mode(identified):
    ident, _ = identified
    assert ident.delay_s.value == pytest.approx(0.00375, abs=2e-5)
    assert ident.inertia_mass_kg.value == pytest.approx(7.8, rel=0.01)
    assert ident.filter_cutoff_hz.value == pytest.approx(30.0, rel=0.02)
    assert ident.filter_order == 3
    assert ident.mode_rad_s.value == pytest.approx(158.0, rel=0.03)  # the structure was not changed
    assert ident.mode_gain.value == pytest.approx(1.0, rel=0.03)
    assert ident.residual_rms < 0.02
    for e in (ident.delay_s, ident.inertia_mass_kg, ident.filter_cutoff_hz):
        assert 0 < e.ci95 < 0.05 * abs(e.value)
    assert min(ident.order_residuals, key=ident.order_residuals.get) == 3


def test_a_design_from_the_identified_rig_restores_the_target(identified):
    _, path = identified
    ident_rig = load_rig(path)  # a valid rig file
    truth = _truth_rig()
    nominal = load_rig(RIG)
    w = np.linspace(2.0, 8.0, 24)
    st_nom = from_nondimensional(nominal, 4.0, 0.01, 5.0)
    st_id = from_nondimensional(ident_rig, 4.0, 0.01, 5.0)
    from_nominal = design_controller(nominal, st_nom, Compensation.auto).controller
    from_ident = design_controller(ident_rig, st_id, Compensation.auto).controller
    err_nom = np.max(np.abs(predict(truth, from_nominal, w).delta_zeta))
    err_id = np.max(np.abs(predict(truth, from_ident, w).delta_zeta))
    assert err_nom > 5e-4  # the nominal model's delay is 0.25 ms short
    assert err_id <= 3e-4


def test_calibrate_cli_writes_a_loadable_rig(tmp_path):
    out = tmp_path / "id.toml"
    p = run_cli(
        "calibrate", RIG, "--out", out, "--set", "twin.ideal=true", "--keep-records", tmp_path / "runs"
    )
    assert p.returncode == 0, p.stderr
    # every sweep run's record kept, one per frequency, each a record the analysis reads
    kept = sorted((tmp_path / "runs").glob("sweep_*.h5"))
    assert len(kept) == 16 and abs(load_record(kept[0]).y).max() > 1e-3
    with h5py.File(kept[-1], "r") as f:
        assert (f.attrs["mode"], f.attrs["verdict"]) == ("forced", "valid")
    assert "loop delay" in p.stdout
    r = load_rig(out)
    assert r.loop.delay_s == pytest.approx(0.0035, abs=2e-5)
    assert r.load_cells.filter_order == 3


def test_a_tripped_calibration_run_keeps_its_record_and_names_it(tmp_path):
    """A sweep the supervisor stops (here: its inputs go stale 0.5 s in) ends the calibration
    with the cause, its remedy and the record of the run that tripped, kept beside --out."""
    out = tmp_path / "id.toml"
    p = run_cli("calibrate", RIG, "--out", out, "--set", 'faults=[{kind="stale", at_s=0.5}]')
    err = " ".join(p.stderr.split())
    assert p.returncode == 2 and "tripped the supervisor (stale input" in err and "Traceback" not in err, err
    assert "check the A/D link" in err
    kept = list((tmp_path / "id-aborted-runs").glob("sweep_00_*.h5"))
    assert len(kept) == 1 and str(kept[0]) in err and not out.exists()
    with h5py.File(kept[0], "r") as f:
        assert f.attrs["verdict"] == "aborted" and f["channels/t"][-1] > 0.5
