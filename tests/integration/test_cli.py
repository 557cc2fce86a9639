"""The CLI as a user runs it: a real subprocess, real files."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "examples" / "vcta" / "rig.toml"


def vivrig(*args, check=True):
    p = subprocess.run([sys.executable, "-m", "vivrig.cli", *args], capture_output=True, text=True, cwd=ROOT)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def test_version():
    from vivrig import __version__

    assert vivrig("--version").stdout.strip() == f"vivrig {__version__}"


HEAVY = ("numpy", "scipy", "control", "matplotlib", "h5py", "pandas", "vivrig._core")


def test_version_and_help_load_nothing_heavy():
    """`vivrig --version` took 2 s because the CLI imported python-control and matplotlib at
    start-up; what it loads is checked here, the time in `benchmarks/run.py cli`."""
    probe = (
        "import sys\n"
        "from vivrig.cli import app\n"
        "for argv in (['--version'], ['--help'], ['run', '--help'], ['campaign', '--help']):\n"
        "    try:\n"
        "        app(argv, prog_name='vivrig')\n"
        "    except SystemExit:\n"
        "        pass\n"
        f"print('loaded:' + ','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "loaded:", p.stdout[-300:]


def test_every_numeric_flag_states_its_unit():
    """Flags such as --omega-n, --U and --rho once had no unit in their help."""
    import types
    import typing

    from vivrig.bus.cli import bus_app
    from vivrig.campaign.cli import campaign_app
    from vivrig.cli import app

    missing, seen = [], 0
    for typer_app in (app, campaign_app, bus_app):
        for cmd in typer_app.registered_commands:
            hints = typing.get_type_hints(cmd.callback, include_extras=True)
            for name, hint in hints.items():
                if typing.get_origin(hint) is not typing.Annotated:
                    continue
                kind, *meta = typing.get_args(hint)
                kinds = set(typing.get_args(kind)) if isinstance(kind, types.UnionType) else {kind}
                options = [m for m in meta if type(m).__name__ == "OptionInfo"]
                if kinds & {int, float} and options:
                    seen += 1
                    if "[" not in (options[0].help or ""):
                        missing.append(f"{cmd.callback.__name__} --{name}")
    assert seen >= 15, seen  # the walk found the numeric flags (analyze alone has ten)
    assert not missing, missing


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


@pytest.mark.slow
def test_design_json_has_the_documented_keys():
    out = json.loads(
        vivrig("design", str(RIG), "--m-star", "4", "--zeta", "0.05", "--omega-n", "5", "--json").stdout
    )
    assert set(out["structure"]) >= {"M", "B", "K", "m_star", "zeta_c", "omega_n"}
    assert set(out["rig"]) >= {
        "filter_cutoff_hz",
        "filter_order",
        "inertia_mass_kg",
        "delay_s",
        "control_rate_hz",
        "rolloff",
        "lead_W_rad_s",
    }
    assert out["rig"]["lead_W_rad_s"] is None
    disc = out["controller"]["discrete"]
    assert disc["sample_rate_hz"] == 1000.0 and disc["prewarp_rad_s"] == 5.0
    assert all(len(row) == 6 for row in disc["sos"])
    assert out["stable"] is True and "margins" in out
    pred = out["prediction"]
    for k in ("omega_rad_s", "zeta_s", "delta_zeta", "magnitude_ratio", "phase_error_deg"):
        assert len(pred[k]) == len(pred["omega_rad_s"]) > 10
    lead = json.loads(
        vivrig(
            "design",
            str(RIG),
            "--M",
            "36.48",
            "--B",
            "18.24",
            "--K",
            "912.1",
            "--compensation",
            "lead",
            "--json",
        ).stdout
    )
    assert lead["rig"]["lead_W_rad_s"] == 180.0
    assert lead["structure"]["omega_n"] == pytest.approx(5.0, rel=1e-3)


def test_design_human_summary():
    out = vivrig("design", str(RIG), "--m-star", "4", "--zeta", "0.01", "--omega-n", "3").stdout
    assert "δζ slope" in out and "stable" in out


@pytest.mark.slow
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


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (
            ["design", "missing.toml", "--m-star", "4", "--zeta", "0.05", "--omega-n", "5"],
            "no such file",
        ),
        (["design", str(RIG), "--m-star", "4"], "--zeta"),
        (["design", str(RIG), "--m-star", "-4", "--zeta", "0.05", "--omega-n", "5"], "m_star"),
        (
            ["design", str(RIG), "--m-star", "4", "--zeta", "0", "--omega-n", "5"],
            "allow-unstable-controller",
        ),
    ],
)
def test_bad_input_is_a_message_not_a_traceback(args, says):
    p = vivrig(*args, check=False)
    assert p.returncode == 2
    assert says in p.stderr
    assert "Traceback" not in p.stderr


def test_malformed_rig_file_names_the_key(tmp_path):
    bad = tmp_path / "rig.toml"
    bad.write_text(RIG.read_text().replace("M_c = 8.0", "M_c = 0.0"))
    p = vivrig("design", str(bad), "--m-star", "4", "--zeta", "0.05", "--omega-n", "5", check=False)
    assert p.returncode == 2 and "cylinder.M_c" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.slow
def test_freqresp_series_says_its_twin_and_matches_the_readme(tmp_path):
    """The README quoted 5e-4 for `vivrig freqresp-series`, which held only without the rig's
    1 mm backlash that the shipped twin carries."""
    helptext = vivrig("freqresp-series", "--help").stdout
    assert "backlash" in helptext and "twin.backlash_m=0" in helptext

    def worst(*sets):
        vivrig("freqresp-series", "--quick", "--out", str(tmp_path / str(len(sets))), *sets)
        return json.loads((tmp_path / str(len(sets)) / "freqresp.json").read_text())[
            "max_abs_measured_minus_model"
        ]

    assert worst() > 2e-3  # the backlash reads as damping: 5.3e-3 on the quick series
    assert worst("--set", "twin.backlash_m=0") < 5e-4
