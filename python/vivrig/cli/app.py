"""The `vivrig` application the verbs register on, and what they share: the consoles, the
rig argument, the version flag. Nothing heavy is imported here: numpy, scipy, python-control
and matplotlib load inside the command that needs them, so `vivrig --version` and `--help`
start in a tenth of a second (tests/integration/test_cli.py checks what loads;
`benchmarks/run.py cli` times it)."""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from vivrig import __version__
from vivrig.errors import DataError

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


OUTPUT_ARGUMENTS = {"dest"}  # the one positional path that is written, not read (`vivrig examples DEST`)


def existing_input(value: Path | None) -> Path | None:
    """An input file or folder (or a shipped example's name) that must exist: refused by name,
    with a "did you mean", while the command line is parsed, before the command imports
    anything heavy (scipy, h5py, python-control) to read it."""
    if value is None:
        return value
    from vivrig.shipped import did_you_mean, find

    try:
        there = find(value).exists()
    except (OSError, ValueError):  # a name too long, a NUL: the reader names what is wrong with it
        return value
    if not there:
        raise DataError(f"{value}: no such file or folder{did_you_mean(value)}")
    return value


def _is_input_path(base: object, meta: object, name: str) -> bool:
    """Whether a parameter is a path the command reads: every positional path (or optional
    one) but `OUTPUT_ARGUMENTS`. Options that read a path name `existing_input` themselves."""
    optional_path = typing.get_origin(base) in (typing.Union, types.UnionType) and Path in typing.get_args(
        base
    )
    return (
        isinstance(meta, typer.models.ArgumentInfo)
        and (base is Path or optional_path)
        and name not in OUTPUT_ARGUMENTS
    )


def _reflowed(doc: str) -> str:
    """A docstring's paragraphs each as one line, for rich to wrap to the terminal: kept as
    written, an 88-column docstring broke at its own newlines too, ragged at 80 columns."""
    return "\n\n".join(" ".join(par.split()) for par in doc.split("\n\n"))


def help_as_written(*apps: typer.Typer) -> None:
    """Escape every help text's brackets for rich, once, when the commands are registered.
    Rich reads `[m/s]`, `[backend]` or `[adaptive]` in a help text as markup and drops it, so
    every unit in the flags' help and every table named in a docstring was missing from
    `--help`. It also attaches `existing_input` to every input path argument."""
    import inspect

    from rich.markup import escape

    for a in apps:
        for cmd in a.registered_commands:
            cb = cmd.callback
            if cb is None:
                continue
            if cmd.help is None and cb.__doc__:
                cmd.help = escape(_reflowed(inspect.getdoc(cb) or ""))
            # the annotations are strings (PEP 563) that typer evaluates anew: evaluate them
            # once here, escape their help, and leave the evaluated ones for typer to read
            for name, hint in typing.get_type_hints(cb, include_extras=True).items():
                if typing.get_origin(hint) is not typing.Annotated:
                    continue
                base, *metas = typing.get_args(hint)
                for meta in metas:
                    if isinstance(getattr(meta, "help", None), str):
                        meta.help = escape(meta.help)
                    if _is_input_path(base, meta, name) and meta.callback is None:
                        meta.callback = existing_input
                cb.__annotations__[name] = hint
