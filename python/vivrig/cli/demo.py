"""`vivrig demo` and `vivrig report`: the paper's whole evaluation on the reference rig, and its report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from vivrig.cli.app import app, console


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
            help="comma-separated stages, of design, freqresp, correction, pluck, free, forced; and "
            "structures (nonlinear virtual structures, run only when named)",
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
            if task is not None:
                bar.update(task, completed=done, total=total)

        stages = tuple(x.strip() for x in only.split(",")) if only else None
        head = run_all(reference_rig_path(), out, QUICK if quick else FULL, ex, stage=started, only=stages,
                       keep_records=keep_records, progress=ran)  # fmt: skip
        started("report")
        report = build_report(out)
        if task is not None:
            bar.update(task, completed=1, total=1)
    from vivrig.report.verdicts import reading, verdict

    t = Table(title=f"headline ({'quick' if quick else 'full'} demo, {time.perf_counter() - t0:.0f} s)")
    for col in ("quantity", "unit", "ours", "paper", "verdict"):
        t.add_column(col, justify="left" if col in ("quantity", "unit") else "right")
    for k, v in head.items():
        r = reading(k)
        nums = (f"{x:.4g}" if isinstance(x, float) else "—" for x in (v["ours"], v["paper"]))
        t.add_row(r.name, r.unit, *nums, verdict(r, v["ours"], v["paper"])[1])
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
