"""Rig configs: the reference rig loads; malformed ones are rejected naming the key."""

import copy

import pytest

from vivrig.config import read_toml, reference_rig_path, rig_from_dict
from vivrig.errors import ConfigError

BASE = read_toml(reference_rig_path())


def _with(path: str, value):
    d = copy.deepcopy(BASE)
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node[k]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value
    return d


_DELETE = object()

MALFORMED = [
    ("cylinder.M_c", 0.0, "cylinder.M_c", "greater than or equal to 0.001"),
    ("structure.M0", -1.0, "structure.M0", "greater than or equal to 0.001"),
    ("structure.Kb1", float("nan"), "structure.Kb1", "finite"),
    ("structure.B0", float("inf"), "structure.B0", "finite"),
    ("cylinder.D", _DELETE, "cylinder.D", "missing"),
    ("loop.control_rate_hz", "fast", "loop.control_rate_hz", "number"),
    ("load_cells.filter_order", 0, "load_cells.filter_order", "greater than or equal to 1"),
    ("loop.delay_s", 0.0001, "loop.delay_s", "zero-order hold"),
    ("loop.log_rate_hz", 5000.0, "loop.log_rate_hz", "control rate"),
    ("load_cells.filter_cutoff_hz", 600.0, "load_cells.filter_cutoff_hz", "Nyquist"),
    ("structure.Mc1", 9.0, "structure.Mc1", "Mc1 <= M_c"),
    ("structure.Mass0", 1.0, "structure.Mass0", "unknown key"),
    ("drive.Tm", 0.0, "drive.Tm", "greater than or equal to 0.000000001"),
    # physically meaningless values, each refused with its range before the design sees them
    ("drive.kenc", 1e-300, "drive.kenc", "greater than or equal to 100"),
    ("structure.Kb1", 1e300, "structure.Kb1", "less than or equal to 1000000000000"),
    ("cylinder.L", 5e-324, "cylinder.L", "greater than or equal to 0.001"),
    ("loop.log_rate_hz", 1e-9, "loop.log_rate_hz", "greater than or equal to 1"),
    ("loop.control_rate_hz", 1e7, "loop.control_rate_hz", "less than or equal to 100000"),
    ("loop.delay_s", 2.0, "loop.delay_s", "less than or equal to 1"),
    # a boolean or a quoted number is never a number
    ("cylinder.D", True, "cylinder.D", "valid number"),
    ("cylinder.rho", "1000", "cylinder.rho", "valid number"),
    ("load_cells.filter_order", 3.0, "load_cells.filter_order", "valid integer"),
]


@pytest.mark.parametrize(("key", "value", "named", "says"), MALFORMED)
def test_malformed_config_is_rejected_naming_the_key(key, value, named, says):
    with pytest.raises(ConfigError) as e:
        rig_from_dict(_with(key, value), source="rig.toml")
    msg = str(e.value)
    assert named in msg
    assert says in msg
    assert msg.startswith("rig.toml")


def test_rolloff_above_nyquist_is_rejected_with_allowed_range():
    d = copy.deepcopy(BASE)
    d["controller"]["rolloff"][1]["freq_hz"] = 700.0
    with pytest.raises(ConfigError) as e:
        rig_from_dict(d, source="rig.toml")
    assert "controller.rolloff[1].freq_hz" in str(e.value)
    assert "0 < freq_hz < 500 Hz" in str(e.value)


def test_reference_rig_loads_with_paper_values():
    r = rig_from_dict(BASE)
    assert r.cylinder.D == 0.0762
    assert r.load_cells.filter_cutoff_hz == 33.0 and r.load_cells.filter_order == 3
    assert r.loop.log_rate_hz == 400.0
    assert [(x.freq_hz, x.zeta) for x in r.controller.rolloff] == [(100.0, 0.5), (120.0, 0.3)]
    assert r.controller.lead_W == 180.0
    assert r.drive.backlash == pytest.approx(1.0e-3)
    assert r.inertia_mass == r.cylinder.M_c
    assert r.loop.delay_samples == 3 and r.loop.delay_remainder_s == 0.0


def test_unreadable_files_give_clear_errors(tmp_path):
    from vivrig.config import load_rig

    with pytest.raises(ConfigError, match="no such file"):
        load_rig(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[cylinder\nD = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_rig(bad)


def test_a_delay_of_more_than_1000_periods_is_refused_before_any_matrix_is_built():
    """1e7 Hz needed 9 GiB for the delay's states before; now 100 kHz is the most, and a
    delay is at most 1000 periods (0.5 s at 100 kHz would be 49 999)."""
    d = _with("loop.control_rate_hz", 1e5)
    d["loop"]["delay_s"] = 0.5
    d["controller"]["rolloff"] = [{"freq_hz": 100.0, "zeta": 0.5}, {"freq_hz": 120.0, "zeta": 0.3}]
    with pytest.raises(
        ConfigError, match=r"(?s)loop\.delay_s: 0\.5 s is 49999 control periods.*at most 1000"
    ):
        rig_from_dict(d, source="rig.toml")
    d["loop"]["delay_s"] = 0.0095
    assert rig_from_dict(d, source="rig.toml").loop.delay_samples == 949
