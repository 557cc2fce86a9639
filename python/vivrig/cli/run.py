"""`vivrig run` and `vivrig info`: an experiment through the loop, recorded; what a record holds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from vivrig import exit_codes
from vivrig.cli.app import app, console


@app.command()
def run(
    experiment: Annotated[
        Path, typer.Argument(help="experiment TOML, or a shipped one by name, e.g. vcta/freqresp.toml")
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="run record to write (HDF5); out/EXPERIMENT.h5 unless told otherwise"),
    ] = None,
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
        str, typer.Option("--monitor-at", help="HOST:PORT of the page; a HOST beyond loopback needs --public")
    ] = "127.0.0.1:8765",
    public: Annotated[
        bool, typer.Option("--public", help="serve the page beyond this machine (plain HTTP: warned)")
    ] = False,
    allow_stop: Annotated[
        bool, typer.Option("--allow-stop", help="offer the supervisor's controlled stop on the page (token)")
    ] = False,
    linger: Annotated[
        float | None,
        typer.Option("--linger", min=0.0, help="keep the page up after the run [s]; default: until closed"),
    ] = None,
) -> None:
    """Run an experiment through the fixed-rate loop on the digital twin and record it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from vivrig.runtime.experiment import load_experiment
    from vivrig.shipped import find

    L = load_experiment(find(experiment), set_ or [])  # a bad key is named before scipy loads
    from vivrig.runtime.run import execute

    if out is None:  # beside the user's other outputs, never loose in the working directory
        out = Path("out") / f"{Path(experiment).stem}.h5"
    total = L.exp.duration_s
    sinks, server = [], None
    if monitor:
        from vivrig.monitor.serve import public_warning, start_monitor

        sink, server = start_monitor(L, monitor_at, allow_stop, record=out, public=public)
        sinks.append(sink)
        console.print(f"monitor: {server.url}", highlight=False)
        if warning := public_warning(server.host, allow_stop):
            console.print(warning, style="yellow", highlight=False)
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
        from vivrig.monitor.serve import linger as keep_page

        keep_page(server, linger, lambda s: console.print(s, highlight=False))
        server.stop()
    code = exit_codes.for_run(res.verdict, res.interrupted)
    if code != exit_codes.DONE:  # docs/runtime.md, "Interrupts and exit codes"
        raise typer.Exit(code)


@app.command()
def info(record: Annotated[Path, typer.Argument(help="run record (HDF5)")]) -> None:
    """Summarise a run record: mode, verdict, length, timing, channel ranges."""
    from vivrig.analysis.record import bounded_read

    console.print(bounded_read(_info_table, record))


def _info_table(record: Path) -> Table:
    from vivrig.analysis.record import being_written, json_table, open_h5

    with open_h5(record) as f:
        a = f.attrs
        t = f["channels/t"][...]
        table = Table(title=f"{record}")
        table.add_column("")
        table.add_column("", justify="left")
        if being_written(record):
            table.add_row(
                "state", "left open by its writer (still running, or killed): `vivrig repair` seals it"
            )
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
        timing = json_table(a, "timing", str(record))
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
