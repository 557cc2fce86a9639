"""The `vivrig` command line: one module per verb (`vivrig.cli.<verb>`), each registering its
command on the one application (`vivrig.cli.app`)."""

from __future__ import annotations

from rich.text import Text

from vivrig import exit_codes
from vivrig.cli import (  # noqa: F401  (each registers its command)
    analyze,
    bode,
    bus,
    calibrate,
    campaign,
    demo,
    design,
    examples,
    freqresp,
    latency,
    monitor,
    repair,
    run,
)
from vivrig.cli.app import app, err_console, help_as_written
from vivrig.errors import VivrigError

app.add_typer(campaign.campaign_app, name="campaign")
app.add_typer(bus.bus_app, name="bus")
help_as_written(app, campaign.campaign_app, bus.bus_app)


def main() -> None:
    """The `vivrig` command: a `VivrigError` becomes one line on stderr and exit code 2."""
    try:
        app()
    except VivrigError as e:
        # one line, never folded by rich: a path in it stays whole to copy (the terminal wraps)
        err_console.print(Text.assemble(("error:", "bold red"), f" {e}"), highlight=False, soft_wrap=True)
        raise SystemExit(exit_codes.USAGE) from None
