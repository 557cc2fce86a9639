"""Lab data in, honest numbers out: campaign and report inputs refused by name, records that
describe themselves, fuzzed configuration files refused (tests/system/test_lab_data_long.py
has the damaged and killed records and the concurrent campaigns)."""

import contextlib
import sqlite3
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import run_cli
from vivrig.analysis import load_record
from vivrig.analysis.record import record_complete
from vivrig.campaign import Catalog, load_campaign
from vivrig.config import load_rig
from vivrig.errors import ConfigError, VivrigError
from vivrig.report.html import _imgs
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"
RIG = EX / "rig.toml"


def test_campaign_and_report_inputs_are_refused_by_name(tmp_path):
    camp = tmp_path / "c.toml"
    camp.write_text(f'experiment = "{EX / "pluck.toml"}"\n[matrix]\n"structure.zeta_c" = [0.02]\n')
    p = run_cli("campaign", "run", camp, "--batch", "-1")
    assert p.returncode == 2 and "--batch -1" in p.stderr
    twice = tmp_path / "twice.toml"
    twice.write_text(
        f'experiment = "{EX / "pluck.toml"}"\n[matrix]\n"structure.zeta_c" = [0.02]\n" structure.zeta_c " = [0.03]\n'
    )
    with pytest.raises(ConfigError, match="same key"):
        load_campaign(twice)
    bad_channel = tmp_path / "ch.toml"
    bad_channel.write_text(f'experiment = "{EX / "pluck.toml"}"\n[analysis]\nforce_channel = "lfit"\n')
    with pytest.raises(ConfigError, match=r"analysis\.force_channel"):
        load_campaign(bad_channel)
    schema = tmp_path / "schema"
    schema.mkdir()
    with sqlite3.connect(schema / "catalog.sqlite") as db:
        db.execute("CREATE TABLE runs (a, b)")
    p = run_cli("campaign", "export", schema)
    assert p.returncode == 2 and "not a vivrig campaign catalog" in p.stderr
    rowbad = tmp_path / "rowbad"
    with Catalog(rowbad / "catalog.sqlite") as cat:
        cat.record(
            {"hash": "h", "name": "n", "sets": [], "status": "done", "path": "runs/h.h5", "summary": {}}
        )
        cat.db.execute("UPDATE runs SET summary = '{oops'")
        cat.db.commit()
    p = run_cli("campaign", "export", rowbad)
    assert p.returncode == 2 and "damaged row" in p.stderr
    shape = tmp_path / "shape"
    (shape / "results").mkdir(parents=True)
    (shape / "results" / "design.json").write_text("[1, 2, 3]")
    p = run_cli("report", shape)
    assert p.returncode == 2 and "wrong shape" in p.stderr and "Traceback" not in p.stderr
    stray = [tmp_path / "figX.png", tmp_path / "fig6_twin.png", tmp_path / "figure.png"]
    stray[1].write_bytes(b"\x89PNG")
    assert len(_imgs(stray, {6})) == 1  # a stray fig*.png is not one of ours, and is skipped


def test_a_record_is_self_describing(tmp_path, record):
    """Units and long names on every dataset, `t` a dimension scale (xarray opens the channels
    indexed by time), constants as typed attributes with the flow actually run, provenance,
    and Fletcher32 checksums that catch a flipped bit in the data."""
    import xarray as xr

    ds = xr.open_dataset(record, engine="h5netcdf", group="channels")
    assert list(ds.sizes) == ["t"] and ds.sizes["t"] == 1601
    assert (
        ds["y"].attrs["units"] == "m"
        and ds["lift"].attrs["units"] == "N"
        and "position" in ds["y"].attrs["long_name"]
    )
    np.testing.assert_array_equal(ds["t"].values, load_record(record).t)
    ds.close()
    with h5py.File(record, "r") as f:
        c = f["constants"].attrs
        assert c["D"] == 0.0762 and c["nu"] == 1e-6 and c["amplifier_order"] == 3
        pv = f["provenance"].attrs
        assert pv["vivrig_version"] and pv["rig_sha256"] and "T" in pv["date_utc"] and pv["command"]
        assert f["channels/y"].fletcher32 and f.attrs["n_samples"] == 1601
    assert record_complete(record)
    # a truth with another viscosity: the record states the flow it ran
    water = tmp_path / "nu.h5"
    execute(load_experiment(EX / "tow.toml", ["duration_s=10", 'twin.truth={"cylinder.nu"=2e-6}']), water)
    rec = load_record(water)
    assert rec.constants.nu == 2e-6 and rec.constants.Re == pytest.approx(0.25 * 0.0762 / 2e-6)
    # a bit flipped in a data chunk is caught by its checksum, not analysed
    data = bytearray(record.read_bytes())
    with h5py.File(record, "r") as f:
        offset = f["channels/y"].id.get_chunk_info(0).byte_offset
    data[offset + 100] ^= 0x10
    flipped = tmp_path / "flipped.h5"
    flipped.write_bytes(bytes(data))
    with pytest.raises(VivrigError, match=r"channel 'y' cannot be read .its Fletcher32 checksum fails"):
        load_record(flipped)
    assert not record_complete(flipped)


TEXT_FILES = {
    "rig": (RIG, lambda p: load_rig(p)),
    "experiment": (EX / "freqresp.toml", lambda p: load_experiment(p)),
    "campaign": (None, lambda p: load_campaign(p)),
    "sidecar": (None, lambda p: load_record(p.with_suffix(".csv"))),
}


@settings(max_examples=120, deadline=5000, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    which=st.sampled_from(sorted(TEXT_FILES)),
    edits=st.lists(
        st.tuples(st.integers(0, 10**6), st.binary(max_size=4), st.integers(0, 3)), min_size=1, max_size=4
    ),
)
def test_fuzz_config_and_sidecar_loaders(tmp_path, which, edits):
    """Random edits (bytes replaced, inserted or deleted) to a valid rig, experiment, campaign
    file and CSV sidecar: vivrig's own error or a correct result, never a traceback."""
    src, load = TEXT_FILES[which]
    if which == "campaign":
        text = f'experiment = "{EX / "freqresp.toml"}"\nset = ["duration_s=5"]\n[matrix]\n"structure.zeta_c" = [0.01, 0.02]\n'.encode()
    elif which == "sidecar":
        text = b'U = 0.25\nD = 0.0762\nL = 2.0\nrho = 1000.0\nmass_outside = 8.0\nm_star = 4.0\nomega_n = 5.0\namplifier = "none"\n'
        (tmp_path / "f.csv").write_text(
            "t,y,lift\n" + "".join(f"{i / 400},{np.sin(i / 8)},{np.cos(i / 8)}\n" for i in range(800))
        )
    else:
        text = src.read_bytes()
        if which == "experiment":
            (tmp_path / "rig.toml").write_bytes(RIG.read_bytes())
    raw = bytearray(text)
    for pos, blob, op in edits:
        i = pos % (len(raw) + 1)
        if op == 0:
            raw[i : i + len(blob)] = blob
        elif op == 1:
            raw[i:i] = blob
        else:
            del raw[i : i + 1 + len(blob)]
    p = tmp_path / "f.toml"
    p.write_bytes(bytes(raw))
    with contextlib.suppress(VivrigError):
        load(p)


def test_the_units_each_dataset_states_are_the_channel_tables(record):
    """The record states each channel's unit as the one table declares it (docs/run-format.md
    shows the same table: tests/unit/test_schema.py)."""
    from vivrig.runtime.channels import recorded

    one_axis = {c.name: c.unit for c in recorded(axes=1) if c.group == "channels"}
    with h5py.File(record, "r") as f:
        assert {k: f["channels"][k].attrs["units"] for k in f["channels"]} == one_axis
