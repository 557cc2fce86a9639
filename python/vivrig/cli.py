"""vivrig command line: `vivrig design`, `vivrig bode`, `vivrig demo`, `vivrig --version`."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from vivrig import __version__
from vivrig.config import load_rig, reference_rig_path
from vivrig.design import Compensation, Design, design_controller, from_mbk, from_nondimensional
from vivrig.errors import VivrigError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="vivrig: a virtual mass–spring–damper for VIV experiments.",
)
console = Console()
err_console = Console(stderr=True)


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


RigArg = Annotated[Path, typer.Argument(help="rig TOML file, e.g. examples/vcta/rig.toml")]


def _structure(rig, m_star, zeta, omega_n, M, B, K):
    mbk = [x is not None for x in (M, B, K)]
    nd = [x is not None for x in (m_star, zeta, omega_n)]
    if any(mbk) and any(nd):
        raise VivrigError(
            "give the structure as --m-star/--zeta/--omega-n or as --M/--B/--K, not both"
        )
    if any(mbk):
        if not all(mbk):
            raise VivrigError("--M, --B and --K must be given together")
        return from_mbk(rig, M, B, K)
    if not all(nd):
        raise VivrigError("give --m-star, --zeta and --omega-n (or --M, --B and --K)")
    return from_nondimensional(rig, m_star, zeta, omega_n)


def _summary(d: Design) -> None:
    c, st, m, p = d.controller, d.controller.structure, d.margins, d.prediction
    t = Table(title=f"vivrig design: {d.rig.name}, compensation '{c.compensation.value}'")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    rows = [
        ("simulated M, B, K", f"{st.M:.4g} kg, {st.B:.4g} N s/m, {st.K:.4g} N/m"),
        ("m*, ζ_c, ω_n", f"{st.m_star:.4g}, {st.zeta_c:.4g}, {st.omega_n:.4g} rad/s"),
        ("loop rate, delay τ", f"{c.sample_rate_hz:g} Hz, {d.rig.loop.delay_s * 1e3:.3g} ms"),
        ("Tustin pre-warp", f"{c.prewarp:.4g} rad/s"),
        ("sections", f"{len(c.sos)}"),
        ("controller max |z|", f"{d.controller_radius:.8f}"),
        ("closed loop max |z|", f"{d.closed_loop_radius:.8f}"),
        (
            "gain margin",
            "none"
            if m.gain_margin_db is None
            else f"{m.gain_margin_db:.2f} dB at {m.gain_margin_at_rad_s:.4g} rad/s",
        ),
        ("modulus margin", f"{m.modulus_margin:.3f} at {m.modulus_rad_s:.4g} rad/s"),
        ("50–300 rad/s: max |L|", f"{m.structural_max_loop_gain:.3f}"),
        ("δζ slope vs ω_mod", f"{p.slope * 1e3:.4f} ms/rad (intercept {p.intercept:.5f})"),
        ("δζ over 2–8 rad/s", f"{p.delta_zeta.min():+.5f} … {p.delta_zeta.max():+.5f}"),
        (
            "achieved natural frequency",
            "n/a" if p.natural_frequency is None else f"{p.natural_frequency:.5g} rad/s",
        ),
        ("stable", "yes" if d.stable else "no"),
    ]
    for k, v in rows:
        t.add_row(k, v)
    console.print(t)


@app.command()
def design(
    rig_file: RigArg,
    m_star: Annotated[float | None, typer.Option("--m-star", help="mass ratio m* = M/ρ∇")] = None,
    zeta: Annotated[
        float | None, typer.Option("--zeta", help="commanded damping ratio ζ_c")
    ] = None,
    omega_n: Annotated[
        float | None, typer.Option("--omega-n", help="natural frequency ω_n [rad/s]")
    ] = None,
    M: Annotated[float | None, typer.Option("--M", help="simulated mass [kg]")] = None,
    B: Annotated[float | None, typer.Option("--B", help="simulated damping [N s/m]")] = None,
    K: Annotated[float | None, typer.Option("--K", help="simulated stiffness [N/m]")] = None,
    compensation: Annotated[
        Compensation, typer.Option(help="phase-lag compensation")
    ] = Compensation.none,
    allow_unstable_controller: Annotated[
        bool,
        typer.Option(
            help="accept a controller pole on/outside |z| = 1 if the closed loop is stable"
        ),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Design the Eq. 29 controller for a simulated structure and predict its fidelity."""
    rig = load_rig(rig_file)
    st = _structure(rig, m_star, zeta, omega_n, M, B, K)
    d = design_controller(
        rig, st, compensation, allow_unstable_controller=allow_unstable_controller
    )
    if as_json:
        typer.echo(json.dumps(d.to_json(), indent=2))
    else:
        _summary(d)


@app.command()
def bode(
    rig_file: RigArg,
    out: Annotated[Path, typer.Option("--out", help="folder for the PNG figures")] = Path(
        "out/bode"
    ),
) -> None:
    """Write Bode diagrams equivalent to Figs. 3, 4, 5 and the δζ line of Fig. 7."""
    from vivrig.report.bode import write_bode_figures

    rig = load_rig(rig_file)
    with console.status("drawing Figs. 3, 4, 5, 7"):
        paths = write_bode_figures(rig, out)
    for p in paths:
        console.print(f"wrote {p}")


@app.command()
def demo(
    out: Annotated[Path, typer.Option("--out", help="output folder")] = Path("out/demo"),
) -> None:
    """Main job on the built-in reference rig: design its controller and draw its figures."""
    rig = load_rig(reference_rig_path())
    st = from_nondimensional(rig, 4.0, 0.05, 5.0)
    for comp in Compensation:
        _summary(design_controller(rig, st, comp))
    out.mkdir(parents=True, exist_ok=True)
    d = design_controller(rig, st, Compensation.none)
    (out / "design.json").write_text(json.dumps(d.to_json(), indent=2))
    console.print(f"wrote {out / 'design.json'}")
    bode(reference_rig_path(), out)


def main() -> None:
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="vivrig")
    np.seterr(all="ignore")
    try:
        app()
    except VivrigError as e:
        err_console.print(f"[bold red]error:[/] {e}", highlight=False)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
