"""The tutorial notebook runs, cell by cell, in a real kernel, so it cannot rot."""

from pathlib import Path

import nbformat
from nbclient import NotebookClient

TUTORIAL = Path(__file__).resolve().parents[2] / "examples" / "tutorial.ipynb"


def test_the_tutorial_executes_and_shows_its_results(tmp_path):
    nb = nbformat.read(TUTORIAL, as_version=4)
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    html = "".join(o.get("data", {}).get("text/html", "") for o in outputs)
    assert "vivrig design" in html and "per-cycle analysis" in html and "vivrig run" in html
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # both figures shown inline
    text = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert "auto: δζ over 2–8 rad/s" in text
