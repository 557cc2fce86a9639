"""The CLI as a user runs it: its exit codes and output, in this process (`run_cli`), and a
real process where start-up is what is tested."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_cli
from runs import vivrig

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "examples" / "vcta" / "rig.toml"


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

    from vivrig.cli import app
    from vivrig.cli.bus import bus_app
    from vivrig.cli.campaign import campaign_app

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


def test_help_shows_every_bracket_it_was_written_with(monkeypatch):
    """Rich read `[m/s]`, `[backend]`, `[adaptive]` in help texts as markup and dropped them:
    `vivrig analyze --help` said "towing speed" with no unit. Every command's rendered help now
    holds each bracketed word of its docstring and of its flags' help."""
    import re

    import typer

    from vivrig.cli import app

    monkeypatch.setenv("COLUMNS", "250")  # no wrapping: a bracket is found whole
    root = typer.main.get_command(app)
    checked = 0

    def walk(cmd, path: list[str]) -> None:
        nonlocal checked
        if hasattr(cmd, "commands"):  # a group (typer's own click, not the installed one)
            for name, sub in cmd.commands.items():
                walk(sub, [*path, name])
            return
        written = " ".join([cmd.help or "", *(getattr(p, "help", None) or "" for p in cmd.params)])
        wanted = set(re.findall(r"\[[^\]\s][^\]]*\]", written.replace("\\[", "[")))
        out = " ".join(run_cli(*path, "--help").stdout.split())
        lost = [w for w in wanted if " ".join(w.split()) not in out]
        assert not lost, (path, lost)
        checked += len(wanted)

    walk(root, [])
    assert checked >= 30, checked  # units on the numeric flags, tables in the docstrings


def test_a_misspelt_shipped_name_gets_a_did_you_mean(tmp_path):
    """`vivrig run vcta/fre.toml` said only "no such file"; a name close to a shipped one (by
    its stem) is now suggested, and a name close to none gets no guess."""
    p = run_cli("run", "vcta/fre.toml", cwd=tmp_path)
    assert p.returncode == 2 and "did you mean vcta/free.toml?" in p.stderr, p.stderr
    p = run_cli("campaign", "run", "vcta/adaptive-clv-zro.toml", cwd=tmp_path)
    assert p.returncode == 2 and "did you mean vcta/adaptive-clv-zero.toml?" in p.stderr, p.stderr
    p = run_cli("run", "vcta/nothing.toml", cwd=tmp_path)
    assert p.returncode == 2 and "no such file" in p.stderr and "did you mean" not in p.stderr


def test_the_analyze_table_has_units_and_never_prints_nan(tmp_path):
    """`vivrig analyze` of a forced run in air (U = 0) printed `C_lv … nan` and no units:
    every row now has its SI unit, and an absent value says why instead of `nan`."""
    from vivrig.analysis.coefficients import SUMMARY_KEYS, SUMMARY_UNITS
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute

    assert set(SUMMARY_UNITS) == set(SUMMARY_KEYS)
    out = tmp_path / "forced.h5"
    execute(load_experiment(ROOT / "examples" / "vcta" / "forced.toml", ["duration_s=30"]), out)
    p = run_cli("analyze", out)
    assert p.returncode == 0, p.stderr
    assert "nan" not in p.stdout.lower()
    rows = {line.split("│")[1].strip(): line for line in p.stdout.splitlines() if line.count("│") >= 5}
    assert set(SUMMARY_KEYS) <= set(rows)
    assert "rad/s" in rows["omega"] and "N/m" in rows["k_eff"] and "°" in rows["phi_deg"]
    assert "needs a towing speed (U = 0)" in rows["C_lv"] and "—" in rows["C_lv"]


_HELP_AT_80 = """
import contextlib, io, json, sys
import typer.main
from vivrig.cli import app
root = typer.main.get_command(app)
def walk(c, path):
    if hasattr(c, "commands"):
        for n, s in c.commands.items():
            yield from walk(s, path + [n])
    else:
        yield path, c
got = {}
for path, c in walk(root, []):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        app(path + ["--help"], prog_name="vivrig")
    numeric = [(p.opts[0], p.help or "") for p in c.params
               if p.param_type_name == "option" and any(t in p.bare_type() for t in ("float", "int"))]
    got[" ".join(path)] = {"help": out.getvalue(), "numeric": numeric}
print(json.dumps(got))
"""


def test_every_help_fits_80_columns_and_every_numeric_flag_has_its_unit():
    """At 80 columns `--allow-unstable-cont…` was cut off, comma lists ended in "…", and
    docstrings broke at their own newlines; `--omega-n`, `--M`, `--U` … had no unit."""
    import re

    env = {k: v for k, v in __import__("os").environ.items() if k not in ("COLUMNS", "LINES")}
    p = subprocess.run([sys.executable, "-c", _HELP_AT_80], capture_output=True, text=True, cwd=ROOT,
                       env=env | {"COLUMNS": "80", "TERMINAL_WIDTH": "80"})  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    got = json.loads(p.stdout)
    assert len(got) >= 18 and {"design", "run", "campaign run", "analyze", "bus scan"} <= set(got)
    numeric = 0
    for verb, g in got.items():
        lines = g["help"].splitlines()
        assert lines and max(len(line) for line in lines) <= 80, verb
        assert not [line for line in lines if "…" in line], (verb, [line for line in lines if "…" in line])
        for flag, text in g["numeric"]:
            assert re.search(r"\[[^\]]+\]", text.replace("\\[", "[")), (verb, flag, text)
            numeric += 1
    assert numeric >= 25
    design = " ".join(got["design"]["help"].split())
    assert "--allow-unstable-controller " in design and re.search(r"ω_n[ │]*\[rad/s\]", design)


_BLOCK_HEAVY = """
import contextlib, io, json, sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("scipy", "h5py", "matplotlib", "control", "sklearn", "dask", "xarray"):
            raise ImportError("heavy import " + name)
sys.meta_path.insert(0, Block())
from vivrig.cli import main
out = {}
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    sys.argv = ["vivrig", *argv]
    code = 0
    with contextlib.redirect_stderr(err):
        try:
            main()
        except SystemExit as e:
            code = e.code
        except ImportError as e:
            code, err = "import", io.StringIO(str(e))
    out[" ".join(argv)] = [code, " ".join(err.getvalue().split())]
print(json.dumps(out))
"""


def test_file_and_key_errors_come_before_anything_heavy_is_imported(tmp_path):
    """`vivrig analyze nothere.h5` took 4–6 s to say "no such file" because scipy loaded first.
    Counted in imports, not seconds: with scipy, h5py, matplotlib, python-control, sklearn,
    dask and xarray made unimportable, every verb still names a missing file, and `run` and
    `design` a misspelt key, with a "did you mean"."""
    cases = {
        "analyze nothere.h5": "nothere.h5: no such file or folder",
        "info nothere.h5": "no such file",
        "repair nothere.h5": "no such file",
        "report nothere": "no such file",
        "run nothere.toml": "no such file",
        "run vcta/fre.toml": "did you mean vcta/free.toml?",
        "design nothere.toml": "no such file",
        "bode nothere.toml": "no such file",
        "calibrate nothere.toml": "no such file",
        "freqresp-series nothere.toml": "no such file",
        "latency --rig nothere.toml": "no such file",
        "monitor nothere.h5": "no such file",
        "campaign run nothere.toml": "no such file",
        "campaign export nothere": "no such file",
        "analyze nothere.h5 --parasitic gone.h5": "no such file",
        "run vcta/free.toml --set structure.zeta=0.02": "structure.zeta: unknown key; did you mean zeta_c?",
        "run vcta/free.toml --set durtion_s=3": "durtion_s: unknown key; did you mean duration_s?",
        "design vcta/free.toml --set structure.omega=3": "structure.omega: unknown key; did you mean omega_n?",
    }
    argv = [c.split() for c in cases]
    p = subprocess.run([sys.executable, "-c", _BLOCK_HEAVY, json.dumps(argv)], capture_output=True, text=True,
                       cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    got = json.loads(p.stdout)
    for case, want in cases.items():
        code, err = got[case]
        assert code == 2 and want in err, (case, code, err)


def test_a_config_key_misspelt_in_a_file_gets_a_did_you_mean(tmp_path):
    (tmp_path / "rig.toml").write_text(RIG.read_text().replace("M_c = 8.0", "M_cc = 8.0"))
    (tmp_path / "exp.toml").write_text('rig = "rig.toml"\nmode = "free"\n[structure]\nzeta = 0.02\n')
    p = run_cli("run", tmp_path / "exp.toml", cwd=tmp_path)
    assert p.returncode == 2 and "did you mean M_c?" in p.stderr, p.stderr
    (tmp_path / "rig.toml").write_text(RIG.read_text())
    p = run_cli("run", tmp_path / "exp.toml", cwd=tmp_path)
    assert p.returncode == 2 and "structure.zeta: unknown key; did you mean zeta_c?" in p.stderr, p.stderr
    assert "allowed here: m_star, zeta_c, omega_n" in p.stderr


def test_the_readmes_examples_paths_work_outside_the_checkout(tmp_path):
    """The README's `vivrig design examples/vcta/rig.toml` failed from any other folder: a
    path under examples/ that is not there is the shipped example of that name."""
    p = run_cli("design", "examples/vcta/rig.toml", "--m-star", "4", "--zeta", "0.01", "--omega-n", "5",
                "--json", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["stable"] is True
