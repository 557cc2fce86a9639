"""`vivrig repair`: seal a run record its writer left open (docs/run-format.md, "A record
left open")."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from vivrig.cli.app import app, console


@app.command()
def repair(
    record: Annotated[Path, typer.Argument(help="run record (HDF5) left open by a killed writer")],
) -> None:
    """Seal a record whose writer was killed: keep every complete sample, mark it aborted with
    the reason, keep the original beside it as RECORD.unrepaired."""
    from vivrig.analysis.repair import repair as do_repair

    r = do_repair(record)
    console.print(
        f"repaired {r.path}: {r.kept} complete samples kept (to t = {r.t_end:.3f} s) of the {r.found} "
        f"its writer left; verdict aborted; the original is {r.backup}",
        highlight=False,
    )
