"""`vivrig bode`: the plant model's Bode diagrams (Figs. 3–5) as PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from vivrig.cli.app import RigArg, app, console


@app.command()
def bode(
    rig_file: RigArg,
    out: Annotated[Path, typer.Option("--out", help="folder for the PNG figures")] = Path("out/bode"),
) -> None:
    """Write Bode diagrams equivalent to Figs. 3, 4, 5 and the δζ line of Fig. 7."""
    from vivrig.config import load_rig
    from vivrig.report.bode import write_bode_figures
    from vivrig.shipped import find

    rig = load_rig(find(rig_file))
    with console.status("drawing Figs. 3, 4, 5, 7"):
        paths = write_bode_figures(rig, out)
    for p in paths:
        console.print(f"wrote {p}")
