"""The paper's frequency-response series on the ideal twin: the model line and the paper's
pattern (Figs. 7-8), from the API and from `vivrig freqresp-series --quick`."""

import json
from pathlib import Path

import numpy as np

from conftest import run_cli
from vivrig.experiments.freqresp import fit_delta_zeta, run_series, write_results

ROOT = Path(__file__).resolve().parents[2]


EX = ROOT / "examples" / "vcta" / "freqresp.toml"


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


def test_series_cli_quick(tmp_path):
    p = run_cli("freqresp-series", EX, "--out", tmp_path, "--quick", "--set", "twin.ideal=true")
    assert p.returncode == 0, p.stderr
    assert "δζ =" in p.stdout and (tmp_path / "freqresp.json").is_file()
