"""Sphinx configuration of vivrig's API reference (`make docs`; offline, no theme download).

A page per public module: the pages are written here, at each build, from `SECTIONS` (every
module of the package but the CLI and the private ones, `_*`), into `modules/` (not kept in
git), so a new module appears without anyone listing it, and the index's navigation and the
search box cover every one.
"""

from pathlib import Path

import vivrig

project = "vivrig"
author = "the vivrig developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_param = True
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
python_use_unqualified_type_names = True
# the annotations are strings (PEP 563): show these aliases by name, not as the unions they are
autodoc_type_aliases = {"ArrayLike": "ArrayLike", "PathLike": "PathLike", "Complex": "Complex"}
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
html_theme = "alabaster"  # ships with Sphinx
html_theme_options = {
    "description": "a virtual mass–spring–damper for VIV experiments",
    "fixed_sidebar": True,
}
html_sidebars = {"**": ["about.html", "searchbox.html", "navigation.html", "relations.html"]}
exclude_patterns = ["_build", "modules/sections.rst"]  # included by the index, not a page
suppress_warnings = ["ref.python", "docutils"]

# (title, the package prefix its modules share); a module goes under the first that matches
SECTIONS = [
    ("Notebook verbs (import vivrig)", "vivrig.api"),
    (
        "Rig, experiments and errors",
        (
            "vivrig.config",
            "vivrig.errors",
            "vivrig.choices",
            "vivrig.exit_codes",
            "vivrig.shipped",
            "vivrig.physics",
            "vivrig.paper_values",
            "vivrig.provenance",
            "vivrig.reprs",
            "vivrig.typegen",
        ),
    ),
    ("Rig model", "vivrig.model"),
    ("Controller design", "vivrig.design"),
    ("Identification", "vivrig.identify"),
    ("Runs and the twin", ("vivrig.runtime", "vivrig.twin")),
    ("EtherCAT", "vivrig.bus"),
    ("Analysis", "vivrig.analysis"),
    ("Experiments of the paper", "vivrig.experiments"),
    ("Campaigns", "vivrig.campaign"),
    ("Live monitor", "vivrig.monitor"),
    ("Report and figures", "vivrig.report"),
]


ROOT = Path(vivrig.__file__).parent


def public_modules() -> list[str]:
    """Every module of vivrig but the CLI and the private ones, read off the source tree (so
    that a folder without an __init__.py, a namespace package such as vivrig.runtime, counts)."""
    found = set()
    for f in ROOT.rglob("*.py"):
        parts = ("vivrig", *f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if len(parts) == 1 or any(p.startswith("_") for p in parts) or "cli" in parts or "examples" in parts:
            continue  # the package itself is the notebook verbs' page, vivrig.api
        found.add(".".join(parts))
    return sorted(found)


def _section(name: str) -> int:
    for i, (_, prefix) in enumerate(SECTIONS):
        prefixes = (prefix,) if isinstance(prefix, str) else prefix
        if any(name == p or name.startswith(p + ".") for p in prefixes):
            return i
    raise ValueError(f"docs/api/conf.py: {name} belongs to no section of SECTIONS")


def write_pages(here: Path) -> None:
    """modules/<module>.rst for every public module, and modules/sections.rst, the index's
    navigation (a toctree per section)."""
    out = here / "modules"
    out.mkdir(exist_ok=True)
    by_section: dict[int, list[str]] = {}
    modules = public_modules()
    for old in out.glob("vivrig*.rst"):  # a module since removed leaves no orphan page
        if old.stem not in modules:
            old.unlink()
    packages = {".".join(("vivrig", *f.parent.relative_to(ROOT).parts)) for f in ROOT.rglob("__init__.py")}
    for name in modules:
        by_section.setdefault(_section(name), []).append(name)
        # a package re-exports its modules' names: its page shows them, indexed on theirs
        page = f"{name}\n{'=' * len(name)}\n\n.. automodule:: {name}\n"
        page += "   :no-index:\n" if name in packages else ""
        target = out / f"{name}.rst"
        if not target.is_file() or target.read_text() != page:  # unchanged pages keep their cache
            target.write_text(page)
    lines = []
    for i, (title, _) in enumerate(SECTIONS):
        lines += [".. toctree::", f"   :caption: {title}", "   :maxdepth: 1", ""]
        lines += [f"   modules/{name}" for name in by_section.get(i, [])] + [""]
    (out / "sections.rst").write_text("\n".join(lines))


write_pages(Path(__file__).parent)
