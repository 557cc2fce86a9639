"""The paper's frequency-response series, on a small matrix of the ideal twin."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_a_procedure_template_valid_only_with_its_updates_runs(tmp_path):
    """The demo's forced-motion template leaves the forcing at its defaults (0.5 m, beyond the
    soft travel): the procedure's typed updates are applied before the experiment is checked."""
    from vivrig.experiments import forced
    from vivrig.experiments.paper import write_experiments

    template = write_experiments(ROOT / "examples" / "vcta" / "rig.toml", tmp_path / "exp")["forced"]
    rows = forced.run_series(template, tmp_path / "c", (6.0,), (0.9,))
    assert [r["status"] for r in rows] == ["done"]
    assert rows[0]["forcing.amplitude"] == pytest.approx(0.9 * 0.0762)
