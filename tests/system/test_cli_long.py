"""The CLI's long commands as a user types them: the shipped examples from any directory, the
four Bode figures, and the frequency-response series the README quotes."""

import json
import subprocess
import sys
from pathlib import Path

from runs import vivrig

ROOT = Path(__file__).resolve().parents[2]


RIG = ROOT / "examples" / "vcta" / "rig.toml"


def test_shipped_examples_run_from_any_directory(tmp_path):
    """The default experiment of freqresp-series was a path relative to the checkout."""
    p = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "examples", str(tmp_path / "ex")],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    copied = sorted(str(f.relative_to(tmp_path / "ex")) for f in (tmp_path / "ex").rglob("*.toml"))
    assert "vcta/campaign.toml" in copied and "vcta/rig.toml" in copied and "vcta/pluck.toml" in copied
    again = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "examples", str(tmp_path / "ex")],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert again.returncode == 2 and "--force" in again.stderr
    run = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "run", "ex/vcta/pluck.toml", "--set", "duration_s=3",
         "--out", "p.h5"], capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0 and (tmp_path / "p.h5").is_file(), run.stderr
    by_name = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "run", "vcta/pluck.toml", "--set", "duration_s=3",
         "--out", "q.h5"], capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert by_name.returncode == 0 and (tmp_path / "q.h5").is_file(), by_name.stderr
    design = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "design", "vcta/rig.toml", "--m-star", "4", "--zeta", "0.02",
         "--omega-n", "5", "--json"], capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert design.returncode == 0 and json.loads(design.stdout)["stable"], design.stderr


def test_bode_writes_the_four_figures(tmp_path):
    vivrig("bode", str(RIG), "--out", str(tmp_path))
    for name in (
        "fig3_plant.png",
        "fig4_closed_loop.png",
        "fig5_detail.png",
        "fig7_delta_zeta.png",
    ):
        f = tmp_path / name
        assert f.is_file() and f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_freqresp_series_says_its_twin_and_matches_the_readme(tmp_path):
    """The shipped twin carries the rig's 1 mm backlash, damped as the paper found its own (no
    significant effect): its quick series agrees with the model within 1e-3. Nearly free
    play across the gap (1e3 N·s/m) reads as damping, 5e-3 and more."""
    helptext = vivrig("freqresp-series", "--help").stdout
    assert "backlash" in helptext and "twin.backlash_m=0" in helptext

    def worst(*sets):
        vivrig("freqresp-series", "--quick", "--out", str(tmp_path / str(len(sets))), *sets)
        return json.loads((tmp_path / str(len(sets)) / "freqresp.json").read_text())[
            "max_abs_measured_minus_model"
        ]

    assert worst() < 1e-3
    assert worst("--set", 'twin.truth={"drive.backlash_damping"=1e3}') > 3e-3
