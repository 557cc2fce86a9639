"""The paper's frequency-response series, on a small matrix of the ideal twin."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vivrig.experiments.freqresp import fit_delta_zeta, run_series, write_results

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta" / "freqresp.toml"


@pytest.mark.slow
def test_series_reproduces_the_model_line_and_the_papers_pattern(tmp_path):
    pts = run_series(
        EX,
        ["twin.ideal=true"],
        systems=((5.0, 0.01), (3.0, 0.01)),
        omegas=(2.0, 4.0, 6.0, 8.0),
        min_cycles=20,
    )
    assert len(pts) == 8 and all(p.n_cycles >= 20 for p in pts)
    assert max(abs(p.zeta_s - p.zeta_s_model) for p in pts) < 5e-4
    fit = fit_delta_zeta(pts)
    assert fit["slope_s_per_rad"] < 0 and fit["max_residual"] < 2e-3  # δζ on one line in ω_mod
    off = [p for p in pts if abs(p.omega / p.omega_n - 1) > 0.15]
    np.testing.assert_allclose([p.magnitude_ratio for p in off], 1.0, atol=0.02)  # magnitude achieved
    s = write_results(pts, tmp_path)
    assert (tmp_path / "freqresp.csv").is_file() and (tmp_path / "fig7_freqresp.png").is_file()
    assert json.loads((tmp_path / "freqresp.json").read_text())["n_runs"] == 8 == s["n_runs"]


@pytest.mark.slow
def test_series_cli_quick(tmp_path):
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "vivrig.cli",
            "freqresp-series",
            str(EX),
            "--out",
            str(tmp_path),
            "--quick",
            "--set",
            "twin.ideal=true",
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert "δζ =" in p.stdout and (tmp_path / "freqresp.json").is_file()


def test_a_procedure_template_valid_only_with_its_updates_runs(tmp_path):
    """The demo's forced-motion template leaves the forcing at its defaults (0.5 m, beyond the
    soft travel): the procedure's typed updates are applied before the experiment is checked."""
    from vivrig.experiments import forced
    from vivrig.experiments.paper import write_experiments

    template = write_experiments(ROOT / "examples" / "vcta" / "rig.toml", tmp_path / "exp")["forced"]
    rows = forced.run_series(template, tmp_path / "c", (6.0,), (0.9,))
    assert [r["status"] for r in rows] == ["done"]
    assert rows[0]["forcing.amplitude"] == pytest.approx(0.9 * 0.0762)
