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


def help_as_written(*apps: typer.Typer) -> None:
    """Escape every help text's brackets for rich, once, when the commands are registered.
    Rich reads `[m/s]`, `[backend]` or `[adaptive]` in a help text as markup and drops it, so
    every unit in the flags' help and every table named in a docstring was missing from
    `--help`."""
    import inspect
    import typing

    from rich.markup import escape

    for a in apps:
        for cmd in a.registered_commands:
            cb = cmd.callback
            if cb is None:
                continue
            if cmd.help is None and cb.__doc__:
                cmd.help = escape(inspect.getdoc(cb) or "")
            # the annotations are strings (PEP 563) that typer evaluates anew: evaluate them
            # once here, escape their help, and leave the evaluated ones for typer to read
            for name, hint in typing.get_type_hints(cb, include_extras=True).items():
                if typing.get_origin(hint) is not typing.Annotated:
                    continue
                for meta in typing.get_args(hint)[1:]:
                    if isinstance(getattr(meta, "help", None), str):
                        meta.help = escape(meta.help)
                cb.__annotations__[name] = hint
