"""`vivrig campaign run FILE` and `vivrig campaign export DIR`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from vivrig import exit_codes
from vivrig.cli.app import console
from vivrig.errors import ConfigError

campaign_app = typer.Typer(no_args_is_help=True, help="Run a test matrix; export its results.")


@campaign_app.command("run")
def run_cmd(
    campaign: Annotated[
        Path,
        typer.Argument(
            help="campaign TOML (experiment, set, matrix or adaptive, analysis), or a shipped one's name",
        ),
    ],
    out: Annotated[
        Path | None, typer.Option("--out", help="campaign folder (default: next to the file)")
    ] = None,
    workers: Annotated[
        int,
        typer.Option("--workers", help="parallel workers [processes]; > 1 runs local processes by default"),
    ] = 1,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler, tcp://host:port")
    ] = None,
    executor: Annotated[
        str | None,
        typer.Option(
            "--executor", help="serial, processes or dask (default: from --workers; dask with --scheduler)"
        ),
    ] = None,
    batch: Annotated[
        int | None, typer.Option("--batch", help="runs per task [runs] (default ~4 tasks per worker)")
    ] = None,
    budget: Annotated[
        int | None,
        typer.Option(
            "--budget", help="an adaptive campaign's most runs [runs] (default: its adaptive.budget)"
        ),
    ] = None,
) -> None:
    """Execute every run of the matrix not already complete, or, for an `[adaptive]` campaign,
    the runs a Gaussian process chooses one batch at a time; catalogue each in
    DIR/catalog.sqlite. A failed run is recorded with its reason and the rest go on; the exit
    code is then 1 (0 when every run is done, aborted by the supervisor, or without steady
    motion; 2 for a bad campaign file; 4 when SIGINT, SIGTERM or SIGHUP stopped it)."""
    from vivrig.campaign import load_campaign, make_executor, run_jobs
    from vivrig.shipped import find

    given, campaign = campaign, find(campaign)  # a shipped one by name, as `vivrig run` takes
    if not campaign.is_file():
        from vivrig.shipped import did_you_mean

        hint = did_you_mean(given) or " (`vivrig examples --list` lists them)"
        raise ConfigError(f"{given}: no such campaign file, nor a shipped one{hint}")
    spec, jobs = load_campaign(campaign)
    # beside the file; a shipped campaign's folder goes in the working directory, not the package
    folder = out or (campaign.with_suffix("") if campaign == given else Path(campaign.stem))
    ex = make_executor(executor, workers, scheduler)
    if spec.adaptive is not None:
        from vivrig.cli.adaptive import run_adaptive_cmd

        run_adaptive_cmd(campaign, folder, ex, budget)
        return
    if budget is not None:
        raise ConfigError(f"--budget {budget}: applies to an [adaptive] campaign; {given} runs its [matrix]")
    with Progress(
        TextColumn("{task.description}", style="bold", markup=False),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task(f"{spec.name} ({ex.name})", total=len(jobs))

        def tick(done: int, total: int, row: dict) -> None:
            # `total` counts what runs: complete records are not redone
            bar.update(task, completed=done, total=total)

        rows = run_jobs(jobs, folder, ex, batch=batch, progress=tick, inputs={"campaign": campaign})
    skipped = sum(1 for r in rows if r.get("skipped"))
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    t = Table(title=f"{spec.name}: {len(rows)} runs in {folder}")
    for c in ("run", "status", "A/D [–]", "C_lv [–]", "reason"):
        t.add_column(c)
    for r in rows:
        s = r.get("summary", {})
        ad = f"{s['A_D'][0]:.4g}" if "A_D" in s else ""
        clv = f"{s['C_lv'][0]:.4g}" if "C_lv" in s and s["C_lv"][0] == s["C_lv"][0] else ""
        t.add_row(
            r["name"], r["status"] + (" (kept)" if r.get("skipped") else ""), ad, clv, r.get("reason") or ""
        )
    console.print(t)
    console.print(", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + f"; {skipped} already complete")
    if counts.get("interrupted") or counts.get("not-run"):
        console.print("interrupted: the run going stopped under its supervisor; `campaign run` again resumes")
        raise typer.Exit(exit_codes.INTERRUPTED)
    if counts.get("failed"):
        raise typer.Exit(1)


@campaign_app.command("export")
def export_cmd(
    folder: Annotated[Path, typer.Argument(help="campaign folder (holds catalog.sqlite)")],
    csv: Annotated[bool, typer.Option("--csv/--no-csv", help="write results.csv")] = True,
    parquet: Annotated[bool, typer.Option("--parquet/--no-parquet", help="write results.parquet")] = True,
) -> None:
    """Export the catalog as one row per run: set keys, status, every coefficient ± std."""
    from vivrig.campaign import Catalog

    path = folder / "catalog.sqlite"
    if not path.is_file():
        raise ConfigError(f"{folder}: no catalog.sqlite; run `vivrig campaign run` first")
    from vivrig.runtime.recorder import guard_output

    for wanted, name in ((csv, "results.csv"), (parquet, "results.parquet")):
        if wanted:  # the campaign folder's own exports, which a new export replaces
            guard_output(folder / name, [path], option="export", replaceable=lambda p: True)
    with Catalog(path) as cat:
        if csv:
            console.print(f"wrote {cat.export_csv(folder / 'results.csv')}")
        if parquet:
            console.print(f"wrote {cat.export_parquet(folder / 'results.parquet')}")
