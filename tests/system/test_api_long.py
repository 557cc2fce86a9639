"""The notebook API's long checks: a campaign from the notebook, one row per run, and the
API reference built offline by Sphinx (`make docs`)."""

import subprocess
import sys

import vivrig


def test_a_campaign_returns_one_row_per_run(tmp_path):
    df = vivrig.run_campaign("vcta/campaign.toml", tmp_path / "c", workers=2)
    assert len(df) == 8 and set(df["status"]) == {"done"}
    assert sorted(set(df["structure.omega_n"])) == [3.5, 4.0, 4.5, 5.0]
    low, high = (df[df["structure.zeta_c"] == z]["A_D"].max() for z in (0.01, 0.05))
    assert 0.9 < low < 1.3 and high < low  # more damping, less response
    again = vivrig.run_campaign("vcta/campaign.toml", tmp_path / "c")  # resumed: nothing reruns
    assert (again["hash"] == df["hash"]).all()


def test_the_api_reference_builds_offline_without_a_warning(tmp_path):
    """`make docs`: Sphinx from the docstrings, warnings as errors."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    cmd = [
        sys.executable,
        "-m",
        "sphinx",
        "-W",
        "-q",
        "-b",
        "html",
        str(root / "docs" / "api"),
        str(tmp_path),
    ]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    index = (tmp_path / "index.html").read_text()
    for name in ("design_for", "run_campaign", "RunData", "load_experiment", "Analysis", "execute"):
        assert name in index, name
