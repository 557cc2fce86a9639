"""`vivrig freqresp-series`: the paper's frequency-response tests (Figs. 6–8)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from vivrig.cli.app import app, console
from vivrig.errors import ConfigError
from vivrig.shipped import example


def _system(text: str) -> tuple[float, float]:
    """`--system OMEGA_N:ZETA_C` of a frequency-response series."""
    wn_text, sep, zc_text = text.partition(":")
    try:
        wn, zc = float(wn_text), float(zc_text)
    except ValueError:
        wn, zc = math.nan, math.nan
    if not sep or not (wn > 0 and 0 <= zc < 1):
        raise ConfigError(
            f"--system {text!r}: allowed OMEGA_N:ZETA_C with ω_n > 0 rad/s and 0 <= ζ_c < 1, e.g. 5:0.01"
        )
    return wn, zc


@app.command("freqresp-series")
def freqresp_series(
    experiment: Annotated[
        Path | None,
        typer.Argument(help="frequency-response experiment TOML [default: the shipped vcta/freqresp.toml]"),
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="folder for table, summary and figure")] = Path(
        "out/freqresp"
    ),
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a key of every run")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="one system, three frequencies, 20 cycles")] = False,
    omega: Annotated[
        list[float] | None, typer.Option("--omega", help="forcing frequency; repeatable [rad/s]")
    ] = None,
    system: Annotated[
        list[str] | None,
        typer.Option("--system", help="simulated system as OMEGA_N:ZETA_C, e.g. 5:0.01; repeatable"),
    ] = None,
    cycles: Annotated[
        int | None, typer.Option("--cycles", min=5, help="steady cycles analysed per run [count]")
    ] = None,
    m_star: Annotated[
        float, typer.Option("--m-star", min=0.1, help="mass ratio m* = M/ρ∇ of every system [–]")
    ] = 4.0,
    keep_records: Annotated[
        Path | None,
        typer.Option(
            "--keep-records", help="folder to keep every run's record in (aborted runs' always kept)"
        ),
    ] = None,
) -> None:
    """The paper's frequency-response series in air: ζ_s and δζ against ω_mod (Figs. 7–8).

    The shipped experiment runs the reference rig's twin as the rig file describes it, 1 mm of
    backlash in the drive included, damped as the paper's was (docs/experiments.md); `--set
    twin.backlash_m=0` runs it without."""
    from rich.progress import Progress

    from vivrig.experiments.freqresp import PAPER_OMEGAS, PAPER_SYSTEMS, run_series, write_results
    from vivrig.shipped import find

    experiment = find(experiment) if experiment else example("vcta/freqresp.toml")
    systems = tuple(_system(s) for s in system) if system else ((5.0, 0.01),) if quick else PAPER_SYSTEMS
    omegas = tuple(omega) if omega else (2.0, 5.0, 8.0) if quick else PAPER_OMEGAS
    if any(w <= 0 for w in omegas):
        shown = ", ".join(f"{w:g}" for w in omegas)
        raise ConfigError(f"--omega {shown}: allowed forcing frequencies > 0 rad/s")
    if len(systems) * len(omegas) < 2:
        raise ConfigError("a series needs two runs or more for its δζ line: give two --omega or two --system")
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("frequency-response runs", total=len(systems) * len(omegas))
        pts = run_series(experiment, set_ or [], systems, omegas,
                         min_cycles=cycles or (20 if quick else 50), m_star=m_star,
                         progress=lambda k, n: bar.update(task, completed=k),
                         keep_records=keep_records, failed_records=out / "aborted-runs")  # fmt: skip
    summary = write_results(pts, out)
    t = Table(title=f"frequency-response series ({len(pts)} runs)")
    for col in ("ω_n [rad/s]", "ζ_c [–]", "ω [rad/s]", "ζ_s measured [–]", "ζ_s model [–]", "cycles"):
        t.add_column(col, justify="right")
    for p in pts:
        row = (p.omega_n, p.zeta_c, p.omega)
        t.add_row(*(f"{v:g}" for v in row), f"{p.zeta_s:.5f}", f"{p.zeta_s_model:.5f}", str(p.n_cycles))
    console.print(t)
    f = summary["fit"]
    console.print(
        f"δζ = {f['slope_s_per_rad'] * 1e3:.3f} ms/rad · ω_mod + {f['intercept']:.5f}; "
        f"max |measured − model| {summary['max_abs_measured_minus_model']:.2e}; wrote {out}"
    )
