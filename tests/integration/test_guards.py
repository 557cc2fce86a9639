"""Outputs never clobber: every file a command writes goes through one guard, which refuses the
command's own inputs, an existing file vivrig did not write (without --force), a directory and a
campaign folder that is a file. Before it, `vivrig analyze X --cycles X` destroyed X (CSV and
HDF5) and exited 0, and `campaign run base.toml --out base.toml` gave a FileExistsError."""

import hashlib
import shutil

from conftest import run_cli


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_analyze_refuses_to_write_its_cycle_table_over_its_own_input(record, tmp_path):
    rec = tmp_path / "run.h5"
    shutil.copy(record, rec)
    before = _digest(rec)
    p = run_cli("analyze", rec, "--cycles", rec)
    assert p.returncode == 2 and "own input" in p.stderr and "Traceback" not in p.stderr
    assert _digest(rec) == before


def test_analyze_refuses_to_write_over_a_csv_it_reads_or_its_sidecar(tmp_path):
    csv, side = tmp_path / "d.csv", tmp_path / "d.toml"
    csv.write_text("t,y,lift\n0,0,0\n0.01,0.001,0.1\n")
    side.write_text('mode = "free"\n')
    for target in (csv, side):
        before = _digest(target)
        p = run_cli("analyze", csv, "--cycles", target)
        assert p.returncode == 2 and "own input" in p.stderr, p.stderr
        assert _digest(target) == before


def test_analyze_replaces_only_its_own_tables_without_force(record, tmp_path):
    note = tmp_path / "notes.csv"
    note.write_text("my,own,notes\n")
    p = run_cli("analyze", record, "--cycles", note)
    assert (
        p.returncode == 2 and "not a file vivrig wrote" in p.stderr and note.read_text() == "my,own,notes\n"
    )
    for bad, says in ((tmp_path, "is a directory"), (note / "x.csv", "is a file, not a directory")):
        p = run_cli("analyze", record, "--cycles", bad)
        assert p.returncode == 2 and says in p.stderr, p.stderr


def test_a_campaign_folder_that_is_a_file_is_refused_by_name(tmp_path):
    base = tmp_path / "base.toml"
    from vivrig.shipped import example

    base.write_text(
        f'name = "b"\nexperiment = "{example("vcta/pluck.toml").as_posix()}"\n[matrix]\n"structure.zeta_c" = [0.01]\n'
    )
    before = _digest(base)
    p = run_cli("campaign", "run", base, "--out", base)
    assert p.returncode == 2 and "is a file, not a campaign folder" in p.stderr, p.stderr + p.stdout
    assert _digest(base) == before


def test_a_run_duration_outside_one_second_to_a_day_is_refused_by_name():
    import pytest

    from vivrig.errors import ConfigError
    from vivrig.runtime.experiment import load_experiment
    from vivrig.shipped import example

    for bad, says in (("1e-9", "greater than or equal to 1"), ("1e300", "less than or equal to 86400")):
        with pytest.raises(ConfigError, match=f"duration_s: Input should be {says}"):
            load_experiment(example("vcta/pluck.toml"), [f"duration_s={bad}"])


def test_calibrate_never_writes_over_its_rig_or_a_file_it_did_not_write(tmp_path):
    from vivrig.shipped import example

    rig = tmp_path / "rig.toml"
    shutil.copy(example("vcta/rig.toml"), rig)
    before = _digest(rig)
    p = run_cli("calibrate", rig, "--out", rig)
    assert p.returncode == 2 and "own input" in p.stderr and _digest(rig) == before
    notes = tmp_path / "notes.toml"
    notes.write_text("mine\n")
    p = run_cli("calibrate", rig, "--out", notes)
    assert p.returncode == 2 and "not a file vivrig wrote" in p.stderr and notes.read_text() == "mine\n"


def test_freqresp_series_keeps_an_aborted_runs_record_and_names_it(tmp_path):
    """Before, the series ran in a temporary folder and an aborted run's record went with it."""
    import h5py

    out = tmp_path / "fr"
    p = run_cli("freqresp-series", "--quick", "--out", out, "--set", 'faults=[{kind="nan", at_s=5.0}]')
    kept = out / "aborted-runs" / "fr_5.0_0.01_2.0.h5"
    assert p.returncode == 2 and "its record is" in p.stderr and kept.is_file(), p.stderr
    with h5py.File(kept) as f:
        assert str(f.attrs["verdict"]) == "aborted" and f["channels/t"][-1] > 5.0


def test_a_missing_data_file_is_named_before_scipy_is_imported(tmp_path):
    """`vivrig analyze nothere.h5` took 4–6 s to say so, because the analysis (scipy) was loaded
    first; the check now comes before any import of it."""
    import subprocess
    import sys

    code = (
        "import sys\nfrom vivrig.cli import main\nsys.argv = ['vivrig', 'analyze', 'nothere.h5']\n"
        "try:\n    main()\nexcept SystemExit as e:\n    print(e.code, 'scipy' in sys.modules, 'h5py' in sys.modules)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert p.stdout.split() == ["2", "False", "False"], (p.stdout, p.stderr)
    assert "nothere.h5: no such file" in p.stderr
