"""The paper's procedures on small matrices, and the main job (`vivrig demo --quick`) end to end."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vivrig import paper_values
from vivrig.analysis.decay import log_decrement
from vivrig.design.correction import DeltaZetaLine
from vivrig.experiments import correction, forced, pluck

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"


def test_pluck_series_matches_the_paper_and_the_closed_loop_poles():
    rs = pluck.run_plucks(EX / "pluck.toml", (0.0, 0.02))  # the twin as shipped, backlash and all
    by = {(r.compensation, r.zeta_c): r for r in rs}
    for r in rs:
        assert r.zeta_measured == pytest.approx(r.zeta_model, abs=2e-4), r  # log decrement = dominant poles
        assert r.cycles >= 10
    # the paper's controller: ≈ 0.002 at ζ_c = 0, and the same discrepancy at other ζ_c
    assert by[("none", 0.0)].zeta_measured == pytest.approx(paper_values.PLUCK_ZETA_AT_ZERO, abs=3e-4)
    assert by[("none", 0.02)].discrepancy == pytest.approx(by[("none", 0.0)].discrepancy, abs=2e-4)
    assert abs(by[("auto", 0.0)].discrepancy) < 2e-4 and abs(by[("auto", 0.02)].discrepancy) < 2e-4


def test_log_decrement_of_an_exact_decay():
    import numpy as np

    t = np.arange(0, 40, 1 / 400)
    z, wn = 0.015, 4.0
    wd = wn * np.sqrt(1 - z * z)
    y = np.exp(-z * wn * t) * np.cos(wd * t)
    zm, wdm, n = log_decrement(t, y)
    assert zm == pytest.approx(z, rel=2e-3) and wdm == pytest.approx(wd, rel=2e-3) and n > 20


def test_damping_correction_in_free_vibration_reaches_the_target(tmp_path):
    """Target ζ_s = 0.018: the paper's correction (line from the model, ω_n → ω_f from a first
    series) and `auto` both land within the paper's ± 0.003; `auto` closer than uncorrected."""
    from vivrig.config import reference_rig
    from vivrig.design.correction import fit_line

    line = fit_line(reference_rig(), 4.0, 5.0)
    assert isinstance(line, DeltaZetaLine)
    res = correction.free_vibration_correction(EX / "free.toml", line, tmp_path, (4.0, 4.25, 4.5))
    for k in ("paper", "auto"):
        assert len(res[k]["zeta_s"]) == 3 and res[k]["max_error"] < paper_values.CORRECTION_SPREAD, res[k]
    assert res["auto"]["max_error"] < 1e-3
    assert res["auto"]["max_error"] < res["uncorrected"]["max_error"]
    assert len(res["omega_f_relation"]["omega_f"]) == 3


def test_forced_zero_crossing_and_free_interpolation():
    rows = [
        {"V_r": 6.0, "A_D": a, "C_lv": c, "status": "done"} for a, c in ((0.6, 0.5), (1.0, 0.2), (1.2, -0.2))
    ]
    assert forced.zero_crossings(rows)[6.0] == pytest.approx(1.1)
    free = [{"V_rm": v, "A_D": a, "status": "ok"} for v, a in ((5.0, 1.0), (6.0, 1.2))]
    assert forced.free_at(free, 5.5) == pytest.approx(1.1)


@pytest.fixture(scope="module")
def quick_demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "demo"
    p = subprocess.run([sys.executable, "-m", "vivrig.cli", "demo", "--quick", "--out", str(out)],
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    return out, p


def test_demo_quick_writes_report_and_headline(quick_demo):
    out, p = quick_demo
    head = json.loads((out / "summary.json").read_text())["headline"]
    for z, paper in ((0.01, 1.15), (0.02, 1.1), (0.05, 0.85)):
        h = head[f"peak_A_D_zeta_s_{z:g}"]
        assert h["paper"] == paper and h["ours"] == pytest.approx(paper, rel=0.10)
        assert head[f"peak_C_lv_zeta_s_{z:g}"]["ours"] > 0
    assert head["delta_zeta_slope_ms_per_rad_paper_controller"]["ours"] == pytest.approx(-2.54, abs=0.3)
    assert abs(head["delta_zeta_slope_ms_per_rad_auto"]["ours"]) < 0.1
    assert head["pluck_zeta_at_zeta_c_0_none"]["ours"] == pytest.approx(0.002, abs=3e-4)
    assert (
        head["damping_correction_max_error_auto"]["ours"] < head["damping_correction_max_error_auto"]["paper"]
    )
    # records only where asked: the water series keep their rows and results (0.6 GB once)
    assert not list(out.rglob("*.h5"))
    assert sum(f.stat().st_size for f in out.rglob("*") if f.is_file()) < 20e6
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64") >= 10 and "Fig. 15" in html and "0.018" in html
    # derived paper values say so, and an empty margin column says why
    assert "derived: −τ/2 with τ = 1/W" in html and "No phase margin" in html
    assert "headline" in p.stdout


def test_report_refuses_a_folder_without_results(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "report", str(tmp_path)], capture_output=True, text=True
    )
    err = " ".join(p.stderr.split())
    assert p.returncode == 2 and "no results" in err and "Traceback" not in err
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "free.json").write_text("{not json")
    p = subprocess.run(
        [sys.executable, "-m", "vivrig.cli", "report", str(tmp_path)], capture_output=True, text=True
    )
    err = " ".join(p.stderr.split())
    assert p.returncode == 2 and "free.json" in err and "not valid JSON" in err


def test_report_figures_read_as_intended(quick_demo):
    """The report's defects a reader found: Fig. 6's twin phase at +180° against the model's
    −180°, the twin drawn as stars (stars mark the paper), Fig. 10's title cut off, Fig. 11's
    axis reading `phi_deg`, a 5 pt legend in Fig. 7, Fig. 8's model as tick marks."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from vivrig.report.figures import all_figures
    from vivrig.report.html import load_results

    figs = all_figures(load_results(quick_demo[0]))
    assert len(figs) >= 10
    for name, fig in figs.items():
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        width = fig.bbox.width
        texts = [fig._suptitle] if fig._suptitle else []
        for ax in fig.axes:
            texts += [ax.title, ax.xaxis.label, ax.yaxis.label]
            texts += ax.get_legend().get_texts() if ax.get_legend() else []
        for text in texts:
            if text.get_text() and text.get_visible():
                box = text.get_window_extent(renderer=canvas.get_renderer())
                assert box.x0 >= -1 and box.x1 <= width + 1, f"{name}: {text.get_text()!r} leaves the figure"
        for ax in fig.axes:
            assert "phi_deg" not in ax.get_ylabel() + ax.get_xlabel(), name
            if ax.get_legend():
                assert min(t.get_fontsize() for t in ax.get_legend().get_texts()) >= 7, name
            for line in ax.get_lines():
                if line.get_marker() == "*":  # the paper's values only: black, or edged in black
                    edge = line.get_markeredgecolor()
                    assert line.get_label().startswith("paper") or edge in ("k", "black", (0, 0, 0, 1)), name
    for line in figs["fig8_detail.png"].axes[0].get_lines():
        assert line.get_marker() != "_", "Fig. 8: a model drawn as tick marks"
    phase_ax = figs["fig6_bode.png"].axes[1]
    for line in phase_ax.get_lines():
        assert max(line.get_ydata()) <= 0.0 and min(line.get_ydata()) > -360.0  # one branch


def test_free_vibration_figures_are_points_and_fitted_paths_with_the_paper_where_its_text_is(quick_demo):
    """Figs. 11–14: each ζ_s series as points (no line joining runs) and one fitted line; the
    paper's stars at the V_rm its text gives (paper_values), not at a hard-coded 5.2; the
    peak's place in the headline beside its height."""
    from vivrig import paper_values as pv
    from vivrig.report.figures import all_figures
    from vivrig.report.html import load_results

    figs = all_figures(load_results(quick_demo[0]))
    for name in ("fig11_Cl_phi.png", "fig12_Clv_Cla.png", "fig13_free_vs_Vrm.png", "fig14_free_vs_Vf.png"):
        for ax in figs[name].axes:
            runs = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
            fits = [
                ln
                for ln in ax.get_lines()
                if ln.get_marker() in ("None", None, "") and ln.get_linestyle() == "-"
            ]
            assert runs and all(ln.get_linestyle() == "None" for ln in runs), name  # points only
            assert len(fits) == len(runs), name  # one fitted path per ζ_s series
    a_d, _, c_lv, c_la, *_ = figs["fig13_free_vs_Vrm.png"].axes
    for ax, band, values in ((a_d, pv.PEAK_A_D_V_RM, pv.PEAK_A_D.values()),
                             (c_lv, pv.PEAK_C_LV_V_RM, pv.PEAK_C_LV.values()),
                             (c_la, pv.MIN_C_LA_V_RM, [pv.MIN_C_LA])):  # fmt: skip
        (stars,) = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert list(stars.get_xdata()) == [sum(band) / 2] * len(values)
        assert list(stars.get_ydata()) == list(values)
    head = json.loads((quick_demo[0] / "summary.json").read_text())["headline"]
    for z in pv.PEAK_A_D:
        assert pv.PEAK_A_D_V_RM[0] <= head[f"peak_A_D_V_rm_zeta_s_{z:g}"]["ours"] <= pv.PEAK_A_D_V_RM[1]


def test_drawing_a_figure_leaves_the_backend_alone():
    """Importing the report's figure modules switched a notebook's backend to Agg."""
    probe = (
        "import matplotlib\n"
        "matplotlib.use('pdf')\n"
        "from vivrig.report import bode, figures\n"
        "from vivrig.config import reference_rig\n"
        "fig = bode.fig3_plant(reference_rig())\n"
        "print(type(fig).__name__, matplotlib.get_backend())\n"
    )
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-1000:]
    assert p.stdout.split() == ["Figure", "pdf"]


def _chromium() -> str:
    import shutil

    path = shutil.which("chromium")
    assert path, "Debian's chromium is missing: `make test` installs it (apt-get install chromium)"
    return path


def test_report_opens_in_chromium_with_every_figure_and_nothing_too_wide(quick_demo):
    """The report in a real browser: every figure decodes, no table or figure overflows the
    page, the misses come first with their reasons, provenance at the top."""
    from playwright.sync_api import sync_playwright

    report = quick_demo[0] / "report.html"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=_chromium(), args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(report.as_uri())
        images = page.eval_on_selector_all("img", "els => els.map(e => [e.complete, e.naturalWidth])")
        assert len(images) >= 10 and all(done and width > 0 for done, width in images), images
        page_width = page.evaluate("document.documentElement.clientWidth")
        too_wide = page.eval_on_selector_all(
            "table, figure, img", "els => els.filter(e => e.getBoundingClientRect().right > "
            "document.documentElement.clientWidth + 1).map(e => e.outerHTML.slice(0, 80))"
        )  # fmt: skip
        assert not too_wide, too_wide
        assert page.evaluate("document.documentElement.scrollWidth") <= page_width + 1
        headings = page.eval_on_selector_all("h2", "els => els.map(e => e.textContent)")
        assert headings[:3] == [
            "Provenance",
            "Where we differ from the paper",
            "Headline: ours beside the paper",
        ]
        verdicts = page.eval_on_selector_all(
            "h2 + ul + h2 + table tbody tr td:last-child, h2 + p + h2 + table tbody tr td:last-child",
            "els => els.map(e => e.textContent)",
        )
        assert verdicts and set(verdicts) <= {"agrees", "better than the paper", "MISS", "—"}
        rows = page.eval_on_selector_all(
            "h2 + ul + h2 + table tbody tr, h2 + p + h2 + table tbody tr",
            "els => els.map(e => [e.cells[0].textContent, e.cells[e.cells.length - 1].textContent])",
        )
        by_name = dict(rows)
        assert by_name["δζ against ω_mod: slope, auto compensation"] == "better than the paper"
        assert by_name["δζ against ω_mod: slope, the paper's controller"] == "agrees"
        assert any(n.startswith("free vibration: V_rm of the peak A/D") for n in by_name)
        assert verdicts == sorted(verdicts, key=lambda v: v != "MISS")  # misses listed first
        browser.close()
