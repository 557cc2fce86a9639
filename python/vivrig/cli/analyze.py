"""`vivrig analyze`: per-cycle force coefficients of a record or a lab's CSV; a pluck's decay."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from vivrig.cli.app import app, console, existing_input
from vivrig.errors import VivrigError


@app.command()
def analyze(
    data: Annotated[Path, typer.Argument(help="run record RUN.h5 or DATA.csv (with DATA.toml beside it)")],
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    cycles: Annotated[Path | None, typer.Option("--cycles", help="write the per-cycle table (CSV)")] = None,
    force: Annotated[
        bool, typer.Option("--force", help="let --cycles replace a file that is not a cycle table")
    ] = False,
    U: Annotated[float | None, typer.Option("--U", help="towing speed [m/s]")] = None,
    D: Annotated[float | None, typer.Option("--D", help="diameter [m]")] = None,
    L: Annotated[float | None, typer.Option("--L", help="length [m]")] = None,
    rho: Annotated[float | None, typer.Option("--rho", help="density [kg/m³]")] = None,
    mass_outside: Annotated[
        float | None, typer.Option("--mass-outside", help="mass outside the load cells [kg]")
    ] = None,
    m_star: Annotated[float | None, typer.Option("--m-star", help="mass ratio m* [–]")] = None,
    omega_n: Annotated[float | None, typer.Option("--omega-n", help="natural frequency [rad/s]")] = None,
    amplifier_cutoff_hz: Annotated[
        float | None, typer.Option("--amplifier-cutoff-hz", help="load-cell amplifier cut-off [Hz]")
    ] = None,
    amplifier_order: Annotated[
        int | None, typer.Option("--amplifier-order", help="load-cell amplifier Butterworth order [poles]")
    ] = None,
    amplifier: Annotated[
        str | None, typer.Option("--amplifier", help="'none': the forces were not low-passed")
    ] = None,
    column: Annotated[
        list[str] | None,
        typer.Option(
            "--column", help="CSV: a channel from the lab's column, CHANNEL=NAME[:UNIT], e.g. y=y_mm:mm"
        ),
    ] = None,
    carry: Annotated[
        list[str] | None, typer.Option("--carry", help="CSV: another column to average per cycle")
    ] = None,
    cutoff_hz: Annotated[
        float | None, typer.Option("--cutoff-hz", help="override the automatic filter cut-off [Hz]")
    ] = None,
    min_cycles: Annotated[int, typer.Option("--min-cycles", min=1, help="fewest steady cycles [cycles]")] = 5,
    force_channel: Annotated[
        str | None,
        typer.Option(
            "--force-channel",
            help="'lift' (load cells) or 'f_ext' (software force); default from the record's mode",
        ),
    ] = None,
    skip_s: Annotated[
        float, typer.Option("--skip-s", min=0.0, help="ignore cycles starting in the first SKIP_S [s]")
    ] = 0.0,
    damping_laws: Annotated[
        str | None,
        typer.Option(
            "--damping-laws",
            help="a pluck: fit these laws to its decay, comma-separated, of linear, quadratic, coulomb",
        ),
    ] = None,
    parasitic: Annotated[
        Path | None,
        typer.Option(
            "--parasitic",
            help="a pluck of the rig alone: its linear + Coulomb damping comes off the fit",
            callback=existing_input,
        ),
    ] = None,
    axis: Annotated[
        str,
        typer.Option(
            "--axis",
            help="a two-axis record: 'y' cross-flow, or 'x' the in-line axis with its drag cells [axis]",
        ),
    ] = "y",
) -> None:
    """Force coefficients per oscillation cycle (Eqs. 1–7), mean ± std over the steady part;
    for a pluck record, ζ by logarithmic decrement, the backbone, and with --damping-laws the
    damping laws its decay shows (docs/structures.md); for a two-axis record, the orbit
    (A_x/D, f_x/f_y, the phase between the axes, its shape), and with --axis x all of it for
    the in-line axis."""
    import numpy as np

    from vivrig.analysis import CYCLE_COLUMNS, Options, load_record
    from vivrig.analysis import analyze as run_analysis

    overrides = {"U": U, "D": D, "L": L, "rho": rho, "mass_outside": mass_outside,
                 "m_star": m_star, "omega_n": omega_n, "amplifier_cutoff_hz": amplifier_cutoff_hz,
                 "amplifier_order": amplifier_order, "amplifier": amplifier}  # fmt: skip
    from vivrig.analysis.columns import parse_cli

    if cycles is not None:  # before anything is read: the table may never replace the data
        from vivrig.runtime.recorder import guard_output

        def a_cycle_table(p: Path) -> bool:
            with open(p, encoding="utf-8", errors="replace") as fh:
                return fh.readline().startswith(",".join(CYCLE_COLUMNS[:2]))

        guard_output(cycles, [data, data.with_suffix(".toml")], force=force, option="--cycles",
                     replaceable=a_cycle_table)  # fmt: skip
    rec = load_record(data, overrides, parse_cli(column or [], carry or []) or None)
    if axis not in ("y", "x"):
        raise VivrigError(f"--axis {axis!r}: allowed: y (cross-flow) or x (in-line)")
    orbit = None
    if rec.x is not None and rec.extra.get("mode") != "pluck":
        from vivrig.analysis.orbit import analyze_orbit

        orbit = analyze_orbit(rec)
    if axis == "x":
        from vivrig.analysis.orbit import inline_view

        rec = inline_view(rec)
    if rec.extra.get("mode") == "pluck":
        _print_decay(data, rec, as_json, skip_s, damping_laws, parasitic)
        return
    if damping_laws or parasitic:
        raise VivrigError("--damping-laws and --parasitic are for a pluck record (a free decay)")
    opts = Options(cutoff_hz=cutoff_hz, min_cycles=min_cycles, force_channel=force_channel, skip_s=skip_s)
    res = run_analysis(rec, opts)
    if cycles is not None:
        names = [*CYCLE_COLUMNS, *(f"mean_{c}" for c in rec.carried)]
        table = np.column_stack([res.cycles[k] for k in names])
        np.savetxt(cycles, table, delimiter=",", header=",".join(names), comments="")
    if as_json:
        out = res.summary_json()
        if orbit is not None:
            out["orbit"] = orbit.to_json()
        typer.echo(json.dumps(out, indent=2))
        return
    t = Table(title=f"vivrig analyze: {data} ({res.n_cycles} of {res.n_cycles_total} cycles steady)")
    from vivrig.analysis.coefficients import SUMMARY_UNITS

    t.add_column("quantity")
    t.add_column("unit")
    t.add_column("mean", justify="right")
    t.add_column("std", justify="right")
    for k, (m, sd) in res.summary.items():
        if m == m:  # a spread that cannot be estimated (one window of ω_f) shows as —
            t.add_row(k, SUMMARY_UNITS.get(k, ""), f"{m:.5g}", f"{sd:.3g}" if sd == sd else "—")
        else:  # absent: say why, never print nan
            t.add_row(k, SUMMARY_UNITS.get(k, ""), "—", _absent_because(k, rec))
    console.print(t)
    console.print(
        f"filter cut-off {res.cutoff_hz:.4g} Hz (amplitude distortion "
        f"{100 * res.amplitude_distortion:.3f} %, corrected); steady window "
        f"{res.steady_window_s[0]:.2f}–{res.steady_window_s[1]:.2f} s"
    )
    for n in res.notes:
        console.print(f"note: {n}")
    for w in res.warnings:
        console.print(f"warning: {w}", style="yellow", highlight=False)
    if orbit is not None:
        o = orbit
        console.print(
            f"orbit (second half): A_y/D {o.A_y_D:.4g}, A_x/D {o.A_x_D:.4g} about x̄/D {o.x_mean_D:.4g}, "
            f"f_x/f_y {o.frequency_ratio:.4g}, θ {o.phase_deg:.1f}° (2ω), θ₁ {o.phase_1_deg:.1f}° (ω): "
            f"{o.shape}"
        )
    if cycles is not None:
        console.print(f"wrote {cycles}")


def _absent_because(key: str, rec) -> str:
    """Why a summary quantity has no value for this record, in the table's std column."""
    towed = rec.constants.U > 0
    if key in ("C_lv", "C_la", "C_l", "V_rn", "V_rm", "V_f") and not towed:
        return "needs a towing speed (U = 0)"
    if key == "C_d":
        return "no drag channel" if rec.drag is None else "needs a towing speed (U = 0)"
    if key == "F_c":
        return "needs the two load cells' forces"
    if key == "P_harvest":
        return "no harvester in the structure"
    if key == "omega_a":
        return "m* + C_m <= 0 (Eq. 33)"
    return "not computable from this record"


def _damping_fit(rec, d, laws: str, parasitic: Path | None):
    """The decay's damping laws, less those of a pluck of the rig alone (docs/structures.md)."""
    from vivrig.analysis import analyze_decay, load_record
    from vivrig.analysis.decay import fit_damping
    from vivrig.physics import displaced_mass

    def mass(r) -> float:
        c = r.constants
        return c.m_star * displaced_mass(c.rho, c.D, c.L)

    rig = None
    if parasitic is not None:
        p = load_record(parasitic)
        if p.extra.get("mode") != "pluck":
            raise VivrigError(f"--parasitic {parasitic}: not a pluck record (mode {p.extra.get('mode')!r})")
        rig = fit_damping(analyze_decay(p, after_s=p.extra["release_s"]), mass(p), ("linear", "coulomb"))
    return fit_damping(d, mass(rec), tuple(x.strip() for x in laws.split(",")), rig)


def _print_decay(
    data: Path, rec, as_json: bool, skip_s: float, laws: str | None = None, parasitic: Path | None = None
) -> None:
    """A pluck record: ζ by logarithmic decrement and the backbone ω(A), per cycle; with
    `laws`, the damping laws fitted to its decay."""
    from vivrig.analysis import analyze_decay

    d = analyze_decay(rec, after_s=max(rec.extra["release_s"], skip_s))
    if parasitic is not None and not laws:
        raise VivrigError("--parasitic needs --damping-laws: the laws to fit on top of the rig's own")
    fit = _damping_fit(rec, d, laws, parasitic) if laws else None
    if as_json:
        out = {"mode": "pluck", **d.to_json()}
        if fit is not None:
            out["damping_fit"] = fit.to_json()
        typer.echo(json.dumps(out, indent=2))
        return
    if fit is not None:
        got = ", ".join(f"{k} {v:.5g}" for k, v in fit.to_json().items() if v is not None and k != "cycles")
        console.print(f"damping laws over {fit.cycles} cycles: {got}", highlight=False)
    console.print(
        f"{data}: pluck, {d.cycles} cycles: ζ = {d.zeta:.5g} (logarithmic decrement), "
        f"ω_d = {d.omega_d:.5g} rad/s",
        highlight=False,
    )
    t = Table(title="backbone")
    t.add_column("amplitude [mm]", justify="right")
    t.add_column("ω [rad/s]", justify="right")
    step = max(len(d.amplitude) // 12, 1)
    for a, w in zip(d.amplitude[::step], d.omega[::step], strict=True):
        t.add_row(f"{a * 1e3:.4g}", f"{w:.5g}")
    console.print(t)
