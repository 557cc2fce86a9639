"""The notebook API (`import vivrig`): verbs, in-memory runs, frames, reprs, named signals."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

import vivrig
from vivrig.errors import ConfigError


def test_import_vivrig_is_light_and_every_exported_name_resolves():
    probe = "import sys, vivrig; print(','.join(m for m in ('numpy', 'control', 'matplotlib') if m in sys.modules))"
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "", p.stdout + p.stderr
    for name in vivrig.__all__:
        assert getattr(vivrig, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'desing'"):
        vivrig.desing  # noqa: B018


def test_a_design_shows_itself_briefly_and_as_a_table():
    """`Design`'s repr once dumped the whole rig."""
    d = vivrig.design_for(m_star=4, zeta_c=0.02, omega_n=5, compensation="auto")
    text = repr(d)
    assert len(text) < 250 and "ζ_c=0.02" in text and "stable=True" in text
    html = d._repr_html_()
    assert html.count("<tr>") >= 10 and "compensation &#x27;auto&#x27;" in html


def test_control_systems_name_their_signals():
    """python-control exports were u[0]/y[0] and sys[92]."""
    from vivrig.design import sampled_closed_loop
    from vivrig.model.plant import plant_ss

    d = vivrig.design_for(m_star=4, zeta_c=0.05, omega_n=5)
    cl = sampled_closed_loop(d.rig, d.controller)
    assert cl.input_labels == ["f_software", "F_w"] and cl.output_labels == ["y", "v_c", "u"]
    assert cl.name == "sampled closed loop"
    c = d.controller.continuous_ss()
    assert (c.name, c.input_labels, c.output_labels) == ("C", ["F_f"], ["v_c"])
    assert d.controller.discrete_ss().name == "C_d"
    p = plant_ss(d.rig)
    assert p.input_labels == ["v_c"] and p.output_labels == ["F_fi"]


def test_a_run_in_memory_is_the_record_on_disk(tmp_path):
    data = vivrig.run("vcta/free.toml", tmp_path / "r.h5", duration_s=60, structure={"omega_n": 4.0})
    assert data.verdict == "valid" and data.path == tmp_path / "r.h5"
    with h5py.File(data.path) as f:
        for key in ("channels/t", "channels/y", "channels/lift", "truth/y_c"):
            np.testing.assert_array_equal(f[key][...], data.channels[key])
    frame = data.frame()
    assert frame.index.name == "t" and len(frame) == len(data["t"]) == 24001
    np.testing.assert_array_equal(frame["y"].to_numpy(), data["y"])
    mem, disk = vivrig.analyze(data, skip_s=20), vivrig.analyze(data.path, skip_s=20)
    assert mem.summary == disk.summary
    # the lock-in response of m* = 4, ζ = 0.01 in water: A/D near the paper's 1.15
    assert 0.9 < mem.summary["A_D"][0] < 1.3
    cycles = mem.cycles_frame()
    assert len(cycles) == mem.n_cycles and "C_lv" in cycles
    assert mem.summary_frame().loc["A_D", "mean"] == mem.summary["A_D"][0]
    assert "cycles steady" in mem._repr_html_() and "RunData('free'" in repr(data)


def test_experiments_from_a_dict_and_keywords_are_checked_like_files():
    e = vivrig.experiment(
        {
            "mode": "free",
            "duration_s": 2.0,
            "fluid": "air",
            "structure": {"m_star": 4, "zeta_c": 0.02, "omega_n": 5},
        },
        structure={"omega_n": 4.5},
    )
    assert e.exp.structure.omega_n == 4.5 and e.exp.mode == "free"
    data = vivrig.run(e)
    assert data.verdict == "valid" and data["t"][-1] == pytest.approx(2.0)
    with pytest.raises(ConfigError, match=r"structure\.zeta_cc"):
        vivrig.experiment("vcta/pluck.toml", structure={"zeta_cc": 0.1})
    with pytest.raises(ConfigError, match="shipped example"):
        vivrig.experiment("vcta/nowhere.toml")
    with pytest.raises(ConfigError, match=r"skip_ss.*allowed"):
        vivrig.analyze(data, skip_ss=1)
    with pytest.raises(ConfigError, match="int given; allowed a TOML path"):
        vivrig.experiment(123)
    with pytest.raises(ConfigError, match="'bogus': allowed none, lead, filter-cutoff, auto"):
        vivrig.design_for(4, 0.02, 5, compensation="bogus")


def test_every_public_function_and_class_says_what_it_is():
    """About half the public functions had no docstring (run_series, run_plucks, Analysis,
    Design); a dataclass's generated signature does not count as one."""
    import importlib
    import inspect
    import pkgutil

    missing = []
    for m in pkgutil.walk_packages(vivrig.__path__, "vivrig."):
        if m.name == "vivrig._core":
            continue
        mod = importlib.import_module(m.name)
        for name, obj in vars(mod).items():
            public = not name.startswith("_") and getattr(obj, "__module__", "") == m.name
            if public and (inspect.isfunction(obj) or inspect.isclass(obj)):
                doc = obj.__doc__ or ""
                if not doc.strip() or doc.startswith(f"{obj.__name__}("):
                    missing.append(f"{m.name}.{name}")
    assert not missing, missing


def test_a_pluck_is_analysed_as_the_cli_analyses_it_and_every_result_draws_itself(tmp_path):
    """`vivrig.analyze(pluck)` refused and pointed to `analyze_decay`, while `vivrig analyze`
    handled plucks; and a notebook user drew every figure by hand. The API now gives the CLI's
    decay, and runs, analyses and decays each return a Figure with labelled axes, leaving the
    backend as it was."""
    import json

    import matplotlib
    from matplotlib.figure import Figure

    from conftest import run_cli
    from vivrig.analysis import Decay

    backend = matplotlib.get_backend()
    pluck = vivrig.run("vcta/pluck.toml", tmp_path / "pluck.h5", duration_s=20)
    d = vivrig.analyze(pluck)
    assert isinstance(d, Decay) and d.cycles > 5
    cli = json.loads(run_cli("analyze", tmp_path / "pluck.h5", "--json", check=True).stdout)
    assert cli["zeta"] == d.zeta and cli["cycles"] == d.cycles
    assert vivrig.analyze(tmp_path / "pluck.h5").zeta == d.zeta
    with pytest.raises(ConfigError, match="takes only skip_s"):
        vivrig.analyze(pluck, min_cycles=3)
    fig = d.plot()
    assert isinstance(fig, Figure) and [a.get_ylabel() for a in fig.axes] == ["y [m]", "ω [rad/s]"]
    (peaks,) = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "o"]
    assert (
        list(peaks.get_ydata()) == list(d.peaks) and len(d.peaks) == d.cycles
    )  # the peaks the decrement used
    fig = pluck.plot(("y", "lift"))
    assert [a.get_ylabel() for a in fig.axes] == ["y [m]", "lift [N]"] and fig.axes[
        -1
    ].get_xlabel() == "t [s]"
    with pytest.raises(KeyError, match="no such channel"):
        pluck.plot(("nothing",))
    free = vivrig.run("vcta/free.toml", duration_s=60, structure={"omega_n": 4.0})
    a = vivrig.analyze(free)
    fig = a.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["A/D", "C_lv", "C_la", "φ [°]"]
    (per_cycle,) = [ln for ln in fig.axes[1].get_lines() if ln.get_marker() == "o"]
    assert list(per_cycle.get_ydata()) == list(a.cycles["C_lv"])
    fig = a.plot_cycles()
    assert fig.axes[0].get_xlabel() == "A/D" and len(fig.axes[0].collections[0].get_offsets()) == a.n_cycles
    with pytest.raises(KeyError, match="not per-cycle"):
        a.plot(("nothing",))
    assert matplotlib.get_backend() == backend
