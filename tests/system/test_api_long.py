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
    pages = {
        "vivrig.api": ("design_for", "run_campaign", "RunData"),
        "vivrig.runtime.experiment": ("load_experiment",),
        "vivrig.analysis.coefficients": ("Analysis",),
        "vivrig.runtime.run": ("execute",),
    }
    for module, names in pages.items():
        page = (tmp_path / "modules" / f"{module}.html").read_text()
        for name in names:
            assert name in page, (module, name)


def test_every_notebook_verb_has_an_example_and_every_example_runs():
    """The API reference's examples are doctests: each verb's, run here as written."""
    import doctest

    import vivrig.api

    for verb in vivrig.api.__all__ if hasattr(vivrig.api, "__all__") else VERBS:
        doc = getattr(vivrig.api, verb).__doc__ or ""
        assert "Examples\n    --------" in doc and ">>> " in doc, verb
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    got = doctest.testmod(vivrig.api, extraglobs={"vivrig": vivrig}, optionflags=flags, report=True)
    assert got.failed == 0 and got.attempted >= 20, got


VERBS = ("design_for", "experiment", "run", "analyze", "load_record", "run_campaign")


def test_the_reference_has_a_page_per_module_with_navigation_and_search(tmp_path):
    """The reference was one page 70 000 px tall with an empty navigation bar, and config,
    model, monitor, twin and errors were missing. Now: a page per public module, each in the
    index's navigation, a search box, one description per parameter, short type aliases."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    p = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(root / "docs" / "api"),
                        str(tmp_path)], capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    pages = {f.stem for f in (tmp_path / "modules").glob("*.html")}
    for module in ("vivrig.api", "vivrig.config", "vivrig.model", "vivrig.model.plant", "vivrig.monitor.server",
                   "vivrig.twin", "vivrig.errors", "vivrig.analysis.coefficients", "vivrig.campaign.adaptive"):  # fmt: skip
        assert module in pages, module
    index = (tmp_path / "index.html").read_text()
    linked = set(re.findall(r'href="modules/([\w.]+)\.html"', index))
    assert linked == pages and len(pages) >= 80
    assert 'id="searchbox"' in index or "searchbox" in index
    assert (tmp_path / "search.html").is_file() and (tmp_path / "searchindex.js").stat().st_size > 10_000
    api = (tmp_path / "modules" / "vivrig.api.html").read_text()
    text = re.sub(r"<[^>]+>", "", api)
    for param, unit in (("m_star", "[–]"), ("zeta_c", "[–]"), ("omega_n", "[rad/s]")):
        m = re.search(rf"{param} \(float\) – ([^\n]+)", text)
        assert m and unit in m.group(1), (param, m and m.group(1))
    assert text.count("Mass ratio m*") == 1  # no merged description copied to three parameters
    plant = re.sub(r"<[^>]+>", "", (tmp_path / "modules" / "vivrig.model.plant.html").read_text())
    assert "plant_ss" in plant and "ArrayLike" in plant and "_SupportsArray" not in plant
