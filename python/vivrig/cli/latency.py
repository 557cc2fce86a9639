"""`vivrig latency`: the wake-up latency test a new rig PC runs first."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from vivrig.cli.app import app, console, existing_input


@app.command()
def latency(
    rig: Annotated[
        Path,
        typer.Option(
            "--rig",
            help="rig TOML whose loop rate to test (or a shipped one by name)",
            callback=existing_input,
        ),
    ] = Path("vcta/rig.toml"),
    seconds: Annotated[float, typer.Option("--seconds", min=0.01, help="how long to measure [s]")] = 10.0,
    priority: Annotated[
        int, typer.Option("--priority", min=0, max=98, help="SCHED_FIFO priority, the loop's [1–98; 0: none]")
    ] = 80,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Wake-up latency and jitter of the loop's thread at the rig's rate, with a histogram and a
    verdict (in the manner of cyclictest): run it first on a new PC."""
    from vivrig.config import load_rig
    from vivrig.runtime.latency import run_latency_test
    from vivrig.shipped import find

    r = load_rig(find(rig))
    T = r.loop.period
    res = run_latency_test(T, seconds, priority, tolerance_s=0.5 * T)
    word, why = res.verdict
    if as_json:
        typer.echo(json.dumps({**res.__dict__, "verdict": word, "why": why}, indent=2))
        return
    console.print(
        f"latency at {1 / T:g} Hz for {seconds:g} s: {res.count} wake-ups; SCHED_FIFO "
        f"{'yes (priority ' + str(res.priority) + ')' if res.sched_fifo else 'no'}, mlockall "
        f"{'yes' if res.mlockall else 'no'}",
        highlight=False,
    )
    t = Table(title="lateness against the absolute deadline")
    t.add_column("from [µs]", justify="right")
    t.add_column("to [µs]", justify="right")
    t.add_column("wake-ups", justify="right")
    t.add_column("")
    rows = res.octaves()
    peak = max(c for _, _, c in rows)
    for lo, hi, c in rows:
        t.add_row(f"{lo * 1e6:.1f}", f"{hi * 1e6:.1f}", str(c), "█" * max(1, round(30 * c / peak)))
    console.print(t)
    console.print(
        f"p50 {res.p50_s * 1e6:.1f} µs, p99 {res.p99_s * 1e6:.1f} µs, p99.9 {res.p999_s * 1e6:.1f} µs, "
        f"max {res.max_s * 1e6:.1f} µs",
        highlight=False,
    )
    console.print(Text.assemble(("verdict: ", "bold"), (word, "bold green" if word == "good" else
                                "bold yellow" if word == "usable" else "bold red"), f": {why}"))  # fmt: skip
