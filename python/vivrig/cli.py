"""vivrig command line: `design`, `bode`, `run`, `analyze`, `campaign`, `report`, `demo`, …"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from vivrig import __version__
from vivrig.choices import Compensation
from vivrig.errors import ConfigError, DataError, VivrigError
from vivrig.shipped import example

if TYPE_CHECKING:
    from vivrig.design import Design

# Nothing heavy is imported above this line: numpy, scipy, python-control and matplotlib load
# inside the command that needs them, so `vivrig --version` and `--help` start in a tenth of a
# second (tests/integration/test_cli.py checks what loads; `benchmarks/run.py cli` times it).

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="vivrig: a virtual mass–spring–damper for VIV experiments.",
)
# no markup anywhere: paths, reasons and names are the user's text, and `[/x]` in one must
# print as typed, not be parsed (styles are given as styles instead)
console = Console(markup=False)
err_console = Console(stderr=True, markup=False)


def _register_subcommands() -> None:
    from vivrig.bus.cli import bus_app
    from vivrig.campaign.cli import campaign_app

    app.add_typer(campaign_app, name="campaign")
    app.add_typer(bus_app, name="bus")


_register_subcommands()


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
        Compensation, typer.Option(help="phase-lag compensation (none: the paper's Eq. 29)")
    ] = Compensation.none,
    allow_unstable_controller: Annotated[
        bool,
        typer.Option(help="accept a controller pole on/outside |z| = 1 if the closed loop is stable"),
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
    from vivrig.design import design_controller
    from vivrig.shipped import find

    path = find(rig_file)
    equivalent, inline = None, None
    if "mode" in read_toml(path):  # an experiment, not a rig
        from vivrig.design.nonlinear import equivalents, nonlinear_structure
        from vivrig.runtime.experiment import load_experiment

        L = load_experiment(path, sets or [])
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
            s = nonlinear_structure(L.exp, st, d.controller.law.mass, L.tables)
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
        for col in ("A [m]", "ω_eq [rad/s]", "k_eq [N/m]", "c_eq [N s/m]", "ζ_eq", "δζ"):
            t.add_column(col, justify="right")
        for e in equivalent:
            t.add_row(f"{e.amplitude_m:.4g}", f"{e.omega_rad_s:.5g}", f"{e.k_eq:.5g}", f"{e.c_eq:.4g}",
                      f"{e.zeta_eq:.5f}", f"{e.delta_zeta:+.5f}")  # fmt: skip
        console.print(t)


@app.command()
def bode(
    rig_file: RigArg,
    out: Annotated[Path, typer.Option("--out", help="folder for the PNG figures")] = Path("out/bode"),
) -> None:
    """Write Bode diagrams equivalent to Figs. 3, 4, 5 and the δζ line of Fig. 7."""
    from vivrig.config import load_rig
    from vivrig.report.bode import write_bode_figures
    from vivrig.shipped import find

    rig = load_rig(find(rig_file))
    with console.status("drawing Figs. 3, 4, 5, 7"):
        paths = write_bode_figures(rig, out)
    for p in paths:
        console.print(f"wrote {p}")


@app.command()
def demo(
    out: Annotated[Path, typer.Option("--out", help="output folder")] = Path("out/demo"),
    quick: Annotated[
        bool, typer.Option("--quick", help="small matrices: the whole chain in under a minute")
    ] = False,
    workers: Annotated[
        int, typer.Option("--workers", min=1, help="parallel workers for the water series [processes]")
    ] = 2,
    executor: Annotated[
        str | None, typer.Option("--executor", help="serial, processes or dask (default: processes)")
    ] = None,
    only: Annotated[
        str | None,
        typer.Option(
            "--only",
            help="comma-separated stages: design,freqresp,correction,pluck,free,forced; and structures "
            "(nonlinear virtual structures, run only when named)",
        ),
    ] = None,
    keep_records: Annotated[
        bool,
        typer.Option(
            "--keep-records", help="keep every water run's HDF5 record (about 0.6 GB for the full demo)"
        ),
    ] = False,
) -> None:
    """Main job on the built-in reference rig and water model: the paper's whole evaluation
    (design, frequency response and δζ, damping correction, plucks, free and forced vibration),
    the HTML report, and the headline numbers beside the paper's in summary.json. `--only`
    runs some stages on their own, adding to what the folder holds."""
    import time

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from vivrig.campaign import make_executor
    from vivrig.config import reference_rig_path
    from vivrig.experiments.paper import FULL, QUICK, run_all
    from vivrig.report.html import build_report

    ex = make_executor(executor or ("processes" if workers > 1 else "serial"), workers, None)
    t0 = time.perf_counter()
    columns = (TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
               TextColumn("runs"), TimeElapsedColumn(), TextColumn("left"),
               TimeRemainingColumn())  # fmt: skip
    with Progress(*columns, console=console) as bar:
        task = None

        def started(label: str) -> None:
            nonlocal task
            if task is not None:
                bar.update(task, completed=bar.tasks[task].total or 1, total=bar.tasks[task].total or 1)
            task = bar.add_task(label, total=None)

        def ran(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        stages = tuple(x.strip() for x in only.split(",")) if only else None
        head = run_all(reference_rig_path(), out, QUICK if quick else FULL, ex, stage=started, only=stages,
                       keep_records=keep_records, progress=ran)  # fmt: skip
        started("report")
        report = build_report(out)
        bar.update(task, completed=1, total=1)
    from vivrig.report.verdicts import reading, verdict

    t = Table(title=f"headline ({'quick' if quick else 'full'} demo, {time.perf_counter() - t0:.0f} s)")
    for col in ("quantity", "ours", "paper", "verdict"):
        t.add_column(col, justify="right" if col != "quantity" else "left")
    for k, v in head.items():
        r = reading(k)
        nums = (f"{x:.4g}" if isinstance(x, float) else "—" for x in (v["ours"], v["paper"]))
        t.add_row(r.name, *nums, verdict(r, v["ours"], v["paper"])[1])
    if head:
        console.print(t)
    else:  # stages beyond the paper's (--only structures) have no paper values to set beside
        console.print(f"no headline numbers in {out} yet: the paper's stages have not run there")
    console.print(f"wrote {report} and {out / 'summary.json'}")


@app.command()
def report(folder: Annotated[Path, typer.Argument(help="a folder written by `vivrig demo`")]) -> None:
    """Write DIR/report.html: every figure and table of the evaluation, the paper's values beside ours."""
    from vivrig.report.html import build_report

    console.print(f"wrote {build_report(folder)}")


@app.command()
def analyze(
    data: Annotated[Path, typer.Argument(help="run record RUN.h5 or DATA.csv (with DATA.toml beside it)")],
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    cycles: Annotated[Path | None, typer.Option("--cycles", help="write the per-cycle table (CSV)")] = None,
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
            help="a pluck: fit these laws to its decay, comma-separated from linear,quadratic,coulomb",
        ),
    ] = None,
    parasitic: Annotated[
        Path | None,
        typer.Option(
            "--parasitic", help="a pluck of the rig alone: its linear + Coulomb damping comes off the fit"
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
    t.add_column("quantity")
    t.add_column("mean", justify="right")
    t.add_column("std", justify="right")
    for k, (m, sd) in res.summary.items():
        t.add_row(k, f"{m:.5g}", f"{sd:.3g}")
    console.print(t)
    console.print(
        f"filter cut-off {res.cutoff_hz:.4g} Hz (amplitude distortion "
        f"{100 * res.amplitude_distortion:.3f} %, corrected); steady window "
        f"{res.steady_window_s[0]:.2f}–{res.steady_window_s[1]:.2f} s"
    )
    for n in res.notes:
        console.print(f"note: {n}")
    if orbit is not None:
        o = orbit
        console.print(
            f"orbit (second half): A_y/D {o.A_y_D:.4g}, A_x/D {o.A_x_D:.4g} about x̄/D {o.x_mean_D:.4g}, "
            f"f_x/f_y {o.frequency_ratio:.4g}, θ {o.phase_deg:.1f}° (2ω), θ₁ {o.phase_1_deg:.1f}° (ω): "
            f"{o.shape}"
        )
    if cycles is not None:
        console.print(f"wrote {cycles}")


@app.command()
def run(
    experiment: Annotated[
        Path, typer.Argument(help="experiment TOML, or a shipped one by name, e.g. vcta/freqresp.toml")
    ],
    out: Annotated[Path, typer.Option("--out", help="run record to write (HDF5)")] = Path("run.h5"),
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="override a dotted key: --set structure.zeta_c=0.02"),
    ] = None,
    realtime: Annotated[
        bool, typer.Option("--realtime", help="wall-clock real time instead of simulated")
    ] = False,
    force: Annotated[
        bool, typer.Option("--force", help="replace --out even if it is not a vivrig run record")
    ] = False,
    monitor: Annotated[
        bool, typer.Option("--monitor", help="serve a live page of the run (docs/monitor.md)")
    ] = False,
    monitor_at: Annotated[
        str, typer.Option("--monitor-at", help="HOST:PORT of the page; 127.0.0.1 unless told otherwise")
    ] = "127.0.0.1:8765",
    allow_stop: Annotated[
        bool, typer.Option("--allow-stop", help="offer the supervisor's controlled stop on the page (token)")
    ] = False,
    linger: Annotated[
        float, typer.Option("--linger", min=0.0, help="keep the page up after the run [s]")
    ] = 0.0,
) -> None:
    """Run an experiment through the fixed-rate loop on the digital twin and record it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute
    from vivrig.shipped import find

    L = load_experiment(find(experiment), set_ or [])
    total = L.exp.duration_s
    sinks, server = [], None
    if monitor:
        from vivrig.monitor.serve import start_monitor

        sink, server = start_monitor(L, monitor_at, allow_stop)
        sinks.append(sink)
        console.print(f"monitor: {server.url}", highlight=False)
        if allow_stop:
            console.print(
                f"  stop token: {server.token} (or open {server.url}?token={server.token})", highlight=False
            )
    with Progress(
        TextColumn("{task.description}", style="bold", markup=False),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s"),
        TimeRemainingColumn(), console=console, transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task(f"{L.exp.mode} ({'real time' if realtime else 'simulated'})", total=total)
        res = execute(
            L,
            out,
            sinks=sinks,
            realtime=realtime,
            force=force,
            progress=lambda t: bar.update(task, completed=min(t, total)),
        )
    colour = {"valid": "green", "invalid": "yellow", "aborted": "red", "failed": "red"}[res.verdict]
    console.print(
        Text.assemble(f"wrote {res.path}: {res.n_samples} samples, verdict ", (res.verdict, colour)),
        highlight=False,
    )
    if res.abort_reason:
        console.print(f"  {res.abort_reason}", highlight=False)
    if res.timing["backend"] == "rig_free":
        tm = res.timing
        console.print(f"  rig-free: {tm['wall_s']:.3g} s of wall time at h = {tm['step_s']:g} s")
    else:
        c = res.timing["compute_s"]
        console.print(
            f"  compute per tick p50 {c['p50'] * 1e6:.2f} µs, p99 {c['p99'] * 1e6:.2f} µs, "
            f"max {c['max'] * 1e6:.1f} µs"
        )
    if realtime:
        j = res.timing["period_jitter_s"]
        console.print(
            f"  period jitter p50 {j['p50'] * 1e6:.1f} µs, p99 {j['p99'] * 1e6:.1f} µs, "
            f"p99.9 {j['p999'] * 1e6:.1f} µs,"
            f" max {j['max'] * 1e6:.1f} µs; overruns {res.timing['overruns']}; SCHED_FIFO "
            f"{'yes' if res.timing.get('sched_fifo') else 'no'}, "
            f"mlockall {'yes' if res.timing.get('mlockall') else 'no'}"
        )
    if server is not None:
        if linger > 0:
            import time

            console.print(f"monitor: the page stays up for {linger:g} s", highlight=False)
            time.sleep(linger)
        server.stop()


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
) -> None:
    """The paper's frequency-response series in air: ζ_s and δζ against ω_mod (Figs. 7–8).

    The shipped experiment runs the reference rig's twin as the rig file describes it, 1 mm of
    backlash in the drive included; `--set twin.backlash_m=0` runs it without (as the demo does)."""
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
                         progress=lambda k, n: bar.update(task, completed=k))  # fmt: skip
    summary = write_results(pts, out)
    t = Table(title=f"frequency-response series ({len(pts)} runs)")
    for col in ("ω_n", "ζ_c", "ω", "ζ_s measured", "ζ_s model", "cycles"):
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
) -> None:
    """Identify loop delay, filter cut-off and order, inertia mass and structural mode from an
    in-air forced-motion sweep through the loop (on the rig's twin, or over its bus when the rig
    file's [backend] is EtherCAT); write the identified rig."""
    import numpy as np
    from rich.progress import Progress

    from vivrig.identify import calibrate as run_calibration
    from vivrig.shipped import find

    if omega_max <= omega_min:
        raise ConfigError(
            f"--omega-max = {omega_max:g} rad/s must be above --omega-min = {omega_min:g} rad/s"
        )
    omegas = np.geomspace(omega_min, omega_max, points)
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("in-air sweep", total=points)
        ident, toml = run_calibration(
            find(rig_file), set_ or [], omegas, progress=lambda k: bar.update(task, completed=k)
        )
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


@app.command("monitor")
def monitor_cmd(
    record: Annotated[Path, typer.Argument(help="a run record (HDF5) being written, or a campaign folder")],
    at: Annotated[
        str, typer.Option("--at", help="HOST:PORT of the page; 127.0.0.1 unless told otherwise")
    ] = ("127.0.0.1:8765"),
    linger: Annotated[
        float, typer.Option("--linger", min=0.0, help="keep the page up after the record is sealed [s]")
    ] = 60.0,
) -> None:
    """Serve a live page of a run record as it is written (SWMR), or of a campaign folder's
    runs (done, failed with reasons, running, left, time left); read-only."""
    import time

    from vivrig.monitor.follow import follow
    from vivrig.monitor.serve import parse_address
    from vivrig.monitor.server import MonitorServer
    from vivrig.monitor.store import RunStore

    if not record.exists():
        raise DataError(f"{record}: no such run record or campaign folder")
    host, port = parse_address(at)
    if record.is_dir():
        from vivrig.monitor.campaign import campaign_status

        campaign_status(record)  # a folder that is not a campaign is refused now, by name
        server = MonitorServer(None, host, port, campaign=record).start()
        console.print(
            f"monitor: {server.url} watching the campaign in {record}; Ctrl-C ends it", highlight=False
        )
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            server.stop()
        return
    store = RunStore()
    server = MonitorServer(store, host, port).start()
    console.print(f"monitor: {server.url} following {record}", highlight=False)
    follower = follow(record, store)
    try:
        while follower.is_alive():
            time.sleep(0.2)
        console.print(f"{record}: sealed, verdict {store.verdict}; the page stays up for {linger:g} s")
        time.sleep(linger)
    except KeyboardInterrupt:
        pass
    finally:
        follower.stop()
        server.stop()


@app.command()
def examples(
    dest: Annotated[Path, typer.Argument(help="folder to copy the shipped examples into")] = Path(
        "vivrig-examples"
    ),
    force: Annotated[bool, typer.Option("--force", help="replace files that exist already")] = False,
    list_only: Annotated[bool, typer.Option("--list", help="list the shipped files; copy nothing")] = False,
) -> None:
    """Copy the shipped rig, experiments and campaign into DEST, to edit and run from anywhere."""
    from vivrig.shipped import EXAMPLES, copy_examples, names

    if list_only:
        for n in names():
            console.print(str(EXAMPLES / n))
        return
    written = copy_examples(dest, overwrite=force)
    console.print(f"wrote {len(written)} files to {dest}; try: vivrig run {dest / 'vcta' / 'pluck.toml'}")


@app.command()
def info(record: Annotated[Path, typer.Argument(help="run record (HDF5)")]) -> None:
    """Summarise a run record: mode, verdict, length, timing, channel ranges."""
    from vivrig.analysis.record import bounded_read

    console.print(bounded_read(_info_table, record))


def _info_table(record: Path) -> Table:
    from vivrig.analysis.record import open_h5

    with open_h5(record) as f:
        a = f.attrs
        t = f["channels/t"][...]
        table = Table(title=f"{record}")
        table.add_column("")
        table.add_column("", justify="left")
        for k in (
            "mode",
            "clock",
            "verdict",
            "abort_reason",
            "seed",
            "sample_rate_hz",
            "control_rate_hz",
            "software_version",
        ):
            if k in a:
                table.add_row(k, str(a[k]))
        table.add_row("samples", f"{len(t)} ({t[-1] if len(t) else 0:.3f} s)")
        for k in ("git_commit", "date_utc", "rig_sha256"):
            if "provenance" in f and k in f["provenance"].attrs:
                table.add_row(k, str(f["provenance"].attrs[k]))
        try:
            timing = json.loads(a.get("timing", "{}") or "{}")
        except json.JSONDecodeError:
            raise DataError(f"{record}: root attribute 'timing' is not JSON") from None
        if timing.get("compute_s"):
            table.add_row("compute p99", f"{timing['compute_s']['p99'] * 1e6:.2f} µs")
        if "supervisor_state" in timing:
            table.add_row("supervisor state", timing["supervisor_state"])
        for e in timing.get("supervisor_events", []):
            table.add_row(
                "supervisor",
                f"t = {e['t']:.4f} s: {e['action']} ({e['cause']}, value {e['value']:.4g})",
            )
        for name in ("y", "lift", "v_cmd", "f_ext"):
            if name in f["channels"] and len(t):
                v = f["channels"][name][...]
                table.add_row(name, f"{v.min():.4g} … {v.max():.4g}")
    return table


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


@app.command()
def latency(
    rig: Annotated[
        Path, typer.Option("--rig", help="rig TOML whose loop rate to test (or a shipped one by name)")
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


def main() -> None:
    """The `vivrig` command: a `VivrigError` becomes one line on stderr and exit code 2."""
    try:
        app()
    except VivrigError as e:
        err_console.print(Text.assemble(("error:", "bold red"), f" {e}"), highlight=False)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
