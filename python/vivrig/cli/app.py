"""The `vivrig` application the verbs register on, and what they share: the consoles, the
rig argument, the version flag. Nothing heavy is imported here: numpy, scipy, python-control
and matplotlib load inside the command that needs them, so `vivrig --version` and `--help`
start in a tenth of a second (tests/integration/test_cli.py checks what loads;
`benchmarks/run.py cli` times it)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from vivrig import __version__

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="vivrig: a virtual mass–spring–damper for VIV experiments.",
)
# no markup anywhere: paths, reasons and names are the user's text, and `[/x]` in one must
# print as typed, not be parsed (styles are given as styles instead)
console = Console(markup=False)
err_console = Console(stderr=True, markup=False)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"vivrig {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    pass


RigArg = Annotated[
    Path, typer.Argument(help="rig TOML file, e.g. examples/vcta/rig.toml (`vivrig examples` copies it out)")
]
