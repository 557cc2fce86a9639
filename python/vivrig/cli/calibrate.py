"""`vivrig calibrate`: a rig identified from an in-air sweep."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from vivrig.cli.app import RigArg, app, console
from vivrig.errors import ConfigError


def _identified_rig(p: Path) -> bool:
    """A rig file an earlier `vivrig calibrate` wrote, which a new one may replace."""
    with open(p, encoding="utf-8", errors="replace") as fh:
        return fh.readline().startswith("# Identified by `vivrig calibrate`")


@app.command()
def calibrate(
    rig_file: RigArg,
    out: Annotated[Path, typer.Option("--out", help="identified rig TOML to write")] = Path(
        "identified.toml"
    ),
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="override a key of the sweep experiment, e.g. a twin.truth"),
    ] = None,
    omega_min: Annotated[
        float, typer.Option("--omega-min", min=0.1, help="lowest sweep frequency [rad/s]")
    ] = 5.0,
    omega_max: Annotated[
        float, typer.Option("--omega-max", min=0.1, help="highest sweep frequency [rad/s]")
    ] = 400.0,
    points: Annotated[
        int, typer.Option("--points", min=8, help="sweep frequencies, log-spaced [count, at least 8]")
    ] = 16,
    force: Annotated[
        bool, typer.Option("--force", help="let --out replace a file that is not an identified rig")
    ] = False,
    keep_records: Annotated[
        Path | None,
        typer.Option(
            "--keep-records", help="folder to keep every sweep run's record in (a tripped run's always kept)"
        ),
    ] = None,
) -> None:
    """Identify loop delay, filter cut-off and order, inertia mass and structural mode from an
    in-air forced-motion sweep through the loop (on the rig's twin, or over its bus when the rig
    file's [backend] is EtherCAT); write the identified rig."""
    import numpy as np
    from rich.progress import Progress

    from vivrig.identify import calibrate as run_calibration
    from vivrig.runtime.recorder import guard_output
    from vivrig.shipped import find

    if omega_max <= omega_min:
        raise ConfigError(
            f"--omega-max = {omega_max:g} rad/s must be above --omega-min = {omega_min:g} rad/s"
        )
    omegas = np.geomspace(omega_min, omega_max, points)
    guard_output(out, [find(rig_file)], force=force, option="--out", replaceable=_identified_rig)
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("in-air sweep", total=points)
        ident, toml = run_calibration(
            find(rig_file), set_ or [], omegas, progress=lambda k: bar.update(task, completed=k),
            keep_records=keep_records, failed_records=out.parent / f"{out.stem}-aborted-runs",
        )  # fmt: skip
    out.write_text(toml)
    t = Table(title=f"identified from {rig_file} (95 % intervals)")
    t.add_column("parameter")
    t.add_column("estimate", justify="right")
    t.add_row("loop delay τ [s]", str(ident.delay_s))
    t.add_row("mass outside the load cells M_c [kg]", str(ident.inertia_mass_kg))
    t.add_row("filter cut-off [Hz]", str(ident.filter_cutoff_hz))
    t.add_row("filter order", str(ident.filter_order))
    t.add_row("first held structural mode [rad/s]", str(ident.mode_rad_s))
    t.add_row("structural damping scale", str(ident.mode_zeta))
    t.add_row("relative residual rms", f"{ident.residual_rms:.3g}")
    console.print(t)
    console.print(f"wrote {out}")
