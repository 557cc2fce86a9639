"""Virtual structures beyond the linear spring, run through the loop on the twin in air
(docs/structures.md): what each law must show against its closed-form physics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli
from vivrig.analysis.decay import analyze_decay
from vivrig.design.nonlinear import read_table
from vivrig.errors import ConfigError
from vivrig.experiments import structures
from vivrig.runtime.configure import controller_for, law_structure
from vivrig.runtime.experiment import load_experiment

ROOT = Path(__file__).resolve().parents[2]
PLUCK = ROOT / "examples" / "vcta" / "pluck.toml"
RELEASE_S = 2.05  # the shipped pluck's hold and release
OMEGA_N = 5.0


def pluck(tmp_path: Path, name: str, *sets: str, experiment: Path = PLUCK):
    """A pluck at m* = 8 with `auto`: its record and the mass M."""
    p = structures.pluck(tmp_path, name, *sets, experiment=experiment)
    return p.record, p.mass


def test_a_duffing_pluck_follows_its_backbone(tmp_path):
    """ω(A) = ω₀ √(1 + ¾ (k₃/k₁) A²) to first order; within 1 % over |¾ (k₃/k₁) A²| ≤ 0.3
    hardening, and as close to the exact (elliptic) frequency, of which the first-order law is
    itself 0.11 % high at 0.3. Softening is bounded by the well (k₃/k₁ > −1/(3 h²), h the hard
    travel): ¾|k₃/k₁|A² reaches 0.1 inside the soft travel."""
    hard = structures.duffing_backbone(tmp_path, 160.0, 0.05)
    soft = structures.duffing_backbone(tmp_path, -3.5, 0.2)
    assert hard["eps_max"] > 0.29 and soft["eps_max"] > 0.1, "the span the check claims"
    for got in (hard, soft):
        assert got["max_error_first_order"] < 0.01 and got["max_error_exact"] < 0.01, got


def test_an_undamped_duffing_keeps_its_energy_as_the_linear_structure_does(tmp_path):
    """At ζ_c = 0 the energy left after 50 cycles, as the potential at each peak: the Duffing
    structure's loss, as an equivalent ζ, within 1.5e-4 of the linear one's under `auto` (the
    rig's own parasitic damping, mostly its drive's backlash)."""
    linear = structures.energy_loss_zeta(tmp_path, 0.0)
    duffing = structures.energy_loss_zeta(tmp_path, 160.0)
    assert 0 < linear < 2e-3
    assert abs(duffing - linear) < 1.5e-4, (duffing, linear)


def test_a_piecewise_spring_rings_at_its_exact_period(tmp_path):
    """Stiff beyond ±2 cm (4 k₁), k₁ inside: each cycle's period against the exact period of
    that amplitude from integrating the piecewise potential, within 0.5 %."""
    got = structures.piecewise_period(tmp_path)
    assert got["cycles"] >= 10 and got["first_amplitude_m"] > 0.05
    assert got["max_error"] < 0.005, got
    # against a linear spring's 2π/ω_n the stiff stops shorten it a lot: the check has teeth
    assert got["shortest_linear_period_ratio"] > 1.2


@pytest.fixture(scope="module")
def parasitic(tmp_path_factory):
    """The rig's own damping under `auto` at ζ_c = 0, fitted as linear plus Coulomb."""
    return structures.rig_damping(tmp_path_factory.mktemp("rig"))


@pytest.mark.parametrize(("law", "value"), [("quadratic", 5.0), ("coulomb", 0.3)])
def test_a_damping_law_shows_its_own_decay_with_its_constant(tmp_path, parasitic, law, value):
    """A Coulomb decay falls linearly in time, a quadratic one as 1/(1 + c t): the per-cycle
    decay rates fit the law set (less the rig's own damping) within 3 % of its constant, and
    fit the other law far worse."""
    # the damped backlash takes no fixed energy a cycle, as the play operator did (F_c ≈ 0.095 N)
    assert abs(parasitic.coulomb) < 0.03 and parasitic.linear > 0
    got = structures.damping_law(tmp_path, law, value, parasitic)
    assert abs(got["fitted"] / value - 1) < 0.03, got
    assert got["other_law_misfit"] > 5 * got["misfit"], got


def test_a_harvester_records_the_power_it_absorbs(tmp_path):
    """ζ_h = 0.01 beside ζ_c = 0.002: p_harvest is c_h ẏ², its mean c_h⟨ẏ²⟩ from the measured
    motion within 1 %, and it damps as much as ζ_c = 0.012 does."""
    got = structures.harvester(tmp_path)
    assert got["mean_power_W"] == pytest.approx(got["c_h_mean_v2_W"], rel=0.01)
    assert got["held_power_max_W"] < 1e-6  # held still: nothing but the load cells' noise
    assert abs(got["zeta"] - got["zeta_linear"]) < 1e-4 and got["zeta"] > 0.012, got


def test_in_steady_water_the_fluid_feeds_the_structure_and_the_harvester(tmp_path):
    """The shipped tow (m* = 4, ζ_c = 0.01, ω_n = 3.8 rad/s) with ζ_h = 0.01: the fluid's mean
    power input equals the structural plus harvester damping power within 3 % (the rest is
    `auto`'s δζ: 1.022 on the shipped twin, as without backlash), and the analysis's
    P_harvest is c_h⟨ẏ²⟩."""
    got = structures.harvester_in_water(tmp_path)
    assert got["fluid_over_damping_power"] == pytest.approx(1.0, abs=0.03), got
    assert got["P_harvest_W"] == pytest.approx(got["c_h_mean_v2_W"], rel=0.01), got
    assert 0.8 < got["A_D"] < 1.2, got  # in lock-in, a little below the 1.1 without a harvester


def test_the_general_integrator_runs_a_linear_law_as_the_linear_structure(tmp_path):
    """A 'piecewise' spring with one stiffness everywhere takes the nonlinear path through
    the loop, and gives today's linear record to rounding (the ideal twin: no quantization
    for a rounding difference to tip)."""
    common = ["twin.ideal=true", "pluck.displacement_m=0.03", "duration_s=10"]
    lin, _ = pluck(tmp_path, "lin", *common)
    nl, _ = pluck(tmp_path, "nl", *common, "structure.spring.kind=piecewise", "structure.spring.breaks_m=[0.1]",
                  "structure.spring.stiffness_ratios=[1.0, 1.0]")  # fmt: skip
    assert np.max(np.abs(lin.y - nl.y)) < 1e-9
    assert np.max(np.abs(lin.lift - nl.lift)) < 1e-7


def test_a_tabulated_spring_is_the_law_it_tabulates(tmp_path):
    """A CSV sampling the hardening cubic every 1 cm rings on the cubic's backbone."""
    alpha = 160.0
    k1 = controller_for(
        load_experiment(PLUCK, ["structure.m_star=8", "design.compensation=auto"])
    ).structure.K
    x = np.linspace(-0.35, 0.35, 71)
    table = tmp_path / "spring.csv"
    table.write_text(
        "position_m,force_N\n" + "".join(f"{float(v)!r},{float(k1 * (v + alpha * v**3))!r}\n" for v in x)
    )
    exp = tmp_path / "pluck.toml"
    exp.write_text(PLUCK.read_text().replace('rig = "rig.toml"', f'rig = "{PLUCK.parent / "rig.toml"}"'))
    r_table, M = pluck(tmp_path, "table", "structure.spring.kind=table", 'structure.spring.table="spring.csv"',
                       "pluck.displacement_m=0.05", "duration_s=20", experiment=exp)  # fmt: skip
    assert k1 == pytest.approx(M * OMEGA_N**2, rel=1e-12)
    r_cubic, _ = pluck(tmp_path, "cubic", "structure.spring.kind=cubic", f"structure.spring.k3_over_k1_per_m2={alpha}",
                       "pluck.displacement_m=0.05", "duration_s=20")  # fmt: skip
    w_t = analyze_decay(r_table, after_s=RELEASE_S).omega
    w_c = analyze_decay(r_cubic, after_s=RELEASE_S).omega
    n = min(len(w_t), len(w_c))
    assert np.max(np.abs(w_t[:n] / w_c[:n] - 1)) < 2e-3


def test_the_describing_function_is_the_closed_form_for_each_law():
    """k_eq = k₁(1 + ¾ (k₃/k₁) A²) for the cubic; c_eq = B + (8/3π) c₂ A ω for quadratic
    damping and + 4 F_c/(π A ω) for (sharply smoothed) Coulomb friction."""
    L = load_experiment(PLUCK, ["structure.spring.kind=cubic", "structure.spring.k3_over_k1_per_m2=100",
                                "structure.damper.quadratic_N_s2_m2=3", "structure.damper.coulomb_N=0.2",
                                "structure.damper.coulomb_velocity_m_s=1e-6", "structure.zeta_c=0.01"])  # fmt: skip
    ctrl = controller_for(L)
    s = law_structure(L, ctrl)
    k1, b = ctrl.structure.K, ctrl.structure.B
    for amp, w in ((0.01, 4.0), (0.05, 6.0)):
        k_eq, c_eq = s.equivalent(amp, w)
        assert k_eq == pytest.approx(k1 * (1 + 0.75 * 100 * amp**2), rel=1e-9)
        expected = b + 8 / (3 * math.pi) * 3 * amp * w + 4 * 0.2 / (math.pi * amp * w)
        assert c_eq == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize(
    ("sets", "says"),
    [
        (["structure.spring.kind=cubic", "structure.spring.k3_over_k1_per_m2=-10"],
         r"k3_over_k1_per_m2: -10 1/m² softens to no stiffness at \|y\| = 0.1826 m, inside supervisor.hard_travel_m "
         r"= 0.3 m; allowed: k3_over_k1_per_m2 > -3.704"),
        (["structure.spring.kind=cubic"], "a cubic spring needs k₃/k₁ ≠ 0"),
        (["structure.spring.kind=piecewise", "structure.spring.breaks_m=[0.01]"], "stiffness_ratios: 0 given for 1"),
        (["structure.spring.kind=piecewise", "structure.spring.breaks_m=[0.02, 0.01]",
          "structure.spring.stiffness_ratios=[1.0, 1.0, 1.0]"], r"breaks_m: \[0.02, 0.01\] must increase"),
        (["structure.spring.kind=table"], "a CSV path for kind"),
        (["structure.damper.coulomb_velocity_m_s=0"], "coulomb_velocity_m_s"),
        (["structure.damper.quadratic_N_s2_m2=-1"], "quadratic_N_s2_m2"),
    ],
)  # fmt: skip
def test_an_impossible_structure_is_refused_naming_its_key(sets, says):
    with pytest.raises(ConfigError, match=says):
        load_experiment(PLUCK, sets)


@pytest.mark.parametrize(
    ("rows", "says"),
    [
        ("position_m,force_N\n-0.4,-1\n0,0\n0.4,1\n", None),
        ("x,f\n-0.4,-1\n0,0\n0.4,1\n", "the header must be position_m,force_N"),
        ("position_m,force_N\n-0.4,-1\n0.4,1\n", "2 rows; a table needs at least 3"),
        ("position_m,force_N\n-0.4,-1\n0,zero\n0.4,1\n", "line 3: .* is not two numbers"),
        ("position_m,force_N\n-0.4,-1\n0.4,1\n0,0\n", "must increase strictly down the table"),
        (
            "position_m,force_N\n-0.1,-1\n0,0\n0.1,1\n",
            r"spans \[-0.1, 0.1\] m; it must cover ±supervisor.hard_travel_m",
        ),
        ("position_m,force_N\n-0.4,-1\n0,0.5\n0.4,1\n", r"r\(0\) must be 0"),
        ("position_m,force_N\n-0.4,1\n0,0\n0.4,1\n", "force_N must increase strictly"),
    ],
)
def test_a_spring_table_is_read_and_checked(tmp_path, rows, says):
    (tmp_path / "s.csv").write_text(rows)
    exp = tmp_path / "pluck.toml"
    exp.write_text(PLUCK.read_text().replace('rig = "rig.toml"', f'rig = "{PLUCK.parent / "rig.toml"}"'))
    sets = ["structure.spring.kind=table", 'structure.spring.table="s.csv"']
    if says is None:
        L = load_experiment(exp, sets)
        assert L.inputs["structure_spring_table"] == str(tmp_path / "s.csv")
        t = read_table(tmp_path / "s.csv", ("position_m", "force_N"), "t")
        assert t.slope.tolist() == pytest.approx([2.5, 2.5, 2.5])
    else:
        with pytest.raises(ConfigError, match=says):
            load_experiment(exp, sets)


def test_vivrig_design_gives_the_equivalent_linear_structure_at_an_amplitude():
    """`vivrig design EXPERIMENT --amplitude A`: ω_eq on the Duffing backbone, ζ_eq with the
    quadratic damper's share, and the δζ `auto` gives that structure (well inside 1e-3)."""
    import json

    sets = ["structure.spring.kind=cubic", "structure.spring.k3_over_k1_per_m2=100",
            "structure.damper.quadratic_N_s2_m2=3", "design.compensation=auto", "structure.m_star=8"]  # fmt: skip
    argv = ["design", str(PLUCK), "--json", "--amplitude", "0.01",
            "--amplitude", "0.1"] + [a for s in sets for a in ("--set", s)]  # fmt: skip
    p = run_cli(*argv)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    M, B = out["structure"]["M"], out["structure"]["B"]
    for e in out["equivalent_linear"]:
        a, w = e["amplitude_m"], e["omega_eq_rad_s"]
        assert w == pytest.approx(OMEGA_N * math.sqrt(1 + 0.75 * 100 * a * a), rel=1e-9)
        c = B + 8 / (3 * math.pi) * 3 * a * w
        assert e["zeta_eq"] == pytest.approx(c / (2 * M * w), rel=1e-6)
        assert abs(e["delta_zeta"]) < 1e-3
    bad = run_cli("design", str(PLUCK), "--amplitude", "-0.1")
    assert bad.returncode != 0 and "--amplitude -0.1: allowed a finite amplitude > 0 [m]" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_vivrig_analyze_fits_a_plucks_damping_laws_less_the_rigs(tmp_path):
    """`vivrig analyze PLUCK.h5 --damping-laws coulomb --parasitic RIG.h5` gives the friction
    the structure was set to have; a bad law or a lone --parasitic is a message, not a trace."""
    import json

    def vivrig(*args):
        return run_cli(*args)

    common = ["--set", "structure.m_star=8", "--set", "design.compensation=auto", "--set", "structure.zeta_c=0",
              "--set", "pluck.displacement_m=0.05", "--set", "duration_s=40"]  # fmt: skip
    rig, plucked = tmp_path / "rig.h5", tmp_path / "friction.h5"
    assert vivrig("run", str(PLUCK), "--out", str(rig), *common).returncode == 0
    assert vivrig("run", str(PLUCK), "--out", str(plucked), *common, "--set",
                  "structure.damper.coulomb_N=0.3").returncode == 0  # fmt: skip
    p = vivrig("analyze", str(plucked), "--json", "--damping-laws", "coulomb", "--parasitic", str(rig))
    assert p.returncode == 0, p.stderr
    fit = json.loads(p.stdout)["damping_fit"]
    assert fit["coulomb_N"] == pytest.approx(0.3, rel=0.03) and fit["linear_N_s_m"] is None
    for bad, says in ((["--damping-laws", "viscous"], "allowed a non-empty choice of linear, quadratic, coulomb"),
                      (["--parasitic", str(rig)], "--parasitic needs --damping-laws")):  # fmt: skip
        p = vivrig("analyze", str(plucked), *bad)
        assert p.returncode != 0 and says in " ".join(p.stderr.split()) and "Traceback" not in p.stderr
