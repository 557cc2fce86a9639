"""`vivrig examples`: the shipped rig, experiments, campaigns and tutorial, copied out."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from vivrig.cli.app import app, console


@app.command()
def examples(
    dest: Annotated[Path, typer.Argument(help="folder to copy the shipped examples into")] = Path(
        "vivrig-examples"
    ),
    force: Annotated[bool, typer.Option("--force", help="replace files that exist already")] = False,
    list_only: Annotated[bool, typer.Option("--list", help="list the shipped files; copy nothing")] = False,
) -> None:
    """Copy the shipped rig, experiments and campaign into DEST, to edit and run from anywhere."""
    from vivrig.shipped import EXAMPLES, copy_examples, names

    if list_only:
        for n in names():
            console.print(str(EXAMPLES / n))
        return
    written = copy_examples(dest, overwrite=force)
    console.print(f"wrote {len(written)} files to {dest}; try: vivrig run {dest / 'vcta' / 'pluck.toml'}")
