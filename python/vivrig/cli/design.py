"""`vivrig design`: the controller for a structure on a rig, its margins and predicted fidelity."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table
from rich.text import Text

from vivrig.choices import Compensation
from vivrig.cli.app import RigArg, app, console
from vivrig.errors import VivrigError

if TYPE_CHECKING:
    from vivrig.design import Design


def _structure(rig, m_star, zeta, omega_n, M, B, K):
    from vivrig.design import from_mbk, from_nondimensional

    mbk = [x is not None for x in (M, B, K)]
    nd = [x is not None for x in (m_star, zeta, omega_n)]
    if any(mbk) and any(nd):
        raise VivrigError("give the structure as --m-star/--zeta/--omega-n or as --M/--B/--K, not both")
    if any(mbk):
        if not all(mbk):
            raise VivrigError("--M, --B and --K must be given together")
        return from_mbk(rig, M, B, K)
    if not all(nd):
        raise VivrigError("give --m-star, --zeta and --omega-n (or --M, --B and --K)")
    return from_nondimensional(rig, m_star, zeta, omega_n)


def _summary(d: Design) -> None:
    from vivrig.design.summary import design_rows, design_title

    t = Table(title=design_title(d))
    t.add_column("quantity")
    t.add_column("value", justify="right")
    for k, v in design_rows(d):
        t.add_row(k, v)
    console.print(t)


@app.command()
def design(
    rig_file: RigArg,
    m_star: Annotated[float | None, typer.Option("--m-star", help="mass ratio m* = M/ρ∇ [–]")] = None,
    zeta: Annotated[
        float | None, typer.Option("--zeta", help="commanded damping ratio ζ_c [–], > 0 (see docs/design.md)")
    ] = None,
    omega_n: Annotated[float | None, typer.Option("--omega-n", help="natural frequency ω_n [rad/s]")] = None,
    M: Annotated[float | None, typer.Option("--M", help="simulated mass [kg]")] = None,
    B: Annotated[float | None, typer.Option("--B", help="simulated damping [N s/m]")] = None,
    K: Annotated[float | None, typer.Option("--K", help="simulated stiffness [N/m]")] = None,
    compensation: Annotated[
        Compensation,
        typer.Option(
            metavar="MODE",
            help="phase-lag compensation: none (the paper's Eq. 29), lead, filter-cutoff or auto",
        ),
    ] = Compensation.none,
    allow_unstable_controller: Annotated[
        bool,
        typer.Option(
            "--allow-unstable-controller",
            help="accept a controller pole on/outside |z| = 1 if the closed loop is stable",
            show_default=False,
        ),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    amplitude: Annotated[
        list[float] | None,
        typer.Option(
            "--amplitude",
            help="with an experiment file: the equivalent linear structure and its δζ at this amplitude [m]",
        ),
    ] = None,
    sets: Annotated[
        list[str] | None, typer.Option("--set", help="with an experiment file: key=value, as for vivrig run")
    ] = None,
) -> None:
    """Design the Eq. 29 controller for a simulated structure and predict its fidelity.

    RIG_FILE may be an experiment file instead: its rig, structure (nonlinear springs and
    dampers too, and a second, in-line axis with its own design) and compensation; with
    --amplitude, the describing function's equivalent linear structure at each amplitude and
    the δζ the design gives it (docs/structures.md)."""
    from vivrig.config import load_rig, read_toml
    from vivrig.shipped import find

    path = find(rig_file)
    equivalent, inline = None, None
    is_experiment = "mode" in read_toml(path)  # an experiment, not a rig
    if is_experiment:
        from vivrig.runtime.experiment import load_experiment

        L = load_experiment(path, sets or [])  # a bad key is named before scipy loads
    from vivrig.design import design_controller

    if is_experiment:
        from vivrig.design.nonlinear import equivalents, nonlinear_structure

        if any(x is not None for x in (m_star, zeta, omega_n, M, B, K)):
            raise VivrigError(
                "an experiment file gives the structure: drop --m-star/--zeta/--omega-n/--M/--B/--K"
            )
        rig, sp = L.rig, L.exp.structure
        st = _structure(rig, sp.m_star, sp.zeta_c, sp.omega_n, None, None, None)
        compensation = Compensation(L.exp.design.compensation)
        allow_unstable_controller = allow_unstable_controller or L.exp.design.allow_unstable_controller
        d = design_controller(rig, st, compensation, allow_unstable_controller=allow_unstable_controller)
        if amplitude:
            s = nonlinear_structure(L.exp, st, d.controller.loop_law.mass, L.tables)
            equivalent = equivalents(rig, st, s, compensation, amplitude)
        if sp.inline is not None:  # a two-axis structure: the in-line axis's own design
            from vivrig.config import inline_rig

            rig_x = inline_rig(rig)
            st_x = _structure(rig_x, *sp.inline_parameters(), None, None, None)
            inline = design_controller(
                rig_x, st_x, compensation, allow_unstable_controller=allow_unstable_controller
            )
    else:
        if amplitude or sets:
            raise VivrigError("--amplitude and --set need an experiment file (its structure)")
        rig = load_rig(path)
        st = _structure(rig, m_star, zeta, omega_n, M, B, K)
        d = design_controller(rig, st, compensation, allow_unstable_controller=allow_unstable_controller)
    if as_json:
        out = d.to_json()
        if equivalent is not None:
            out["equivalent_linear"] = [e.to_json() for e in equivalent]
        if inline is not None:
            out["inline"] = inline.to_json()
        typer.echo(json.dumps(out, indent=2))
        return
    _summary(d)
    if inline is not None:
        m, z, w = L.exp.structure.inline_parameters()
        head = f"in-line axis: m*_x = {m:g}, ζ_x = {z:g}, ω_nx = {w:g} rad/s, on the rig's [inline] axis"
        console.print(Text(head, style="bold"))
        _summary(inline)
    if equivalent is not None:
        t = Table(title="equivalent linear structure at amplitude (describing function)")
        for col in ("A [m]", "ω_eq [rad/s]", "k_eq [N/m]", "c_eq [N s/m]", "ζ_eq [–]", "δζ [–]"):
            t.add_column(col, justify="right")
        for e in equivalent:
            t.add_row(f"{e.amplitude_m:.4g}", f"{e.omega_rad_s:.5g}", f"{e.k_eq:.5g}", f"{e.c_eq:.4g}",
                      f"{e.zeta_eq:.5f}", f"{e.delta_zeta:+.5f}")  # fmt: skip
        console.print(t)
