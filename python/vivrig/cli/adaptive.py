"""`vivrig campaign run FILE` for a campaign with an `[adaptive]` table: progress as runs
against the budget with the accuracy reached, then the runs and where the map was written."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
from rich.table import Table

from vivrig import exit_codes
from vivrig.campaign.executors import Executor
from vivrig.cli.app import console


def run_adaptive_cmd(campaign: Path, folder: Path, ex: Executor, budget: int | None = None) -> None:
    """Run an adaptive campaign file into `folder` with a progress bar; print its runs, the
    accuracy reached and where the map is; exit 4 when a signal stopped it, 1 when a run failed."""
    from vivrig.campaign.adaptive import run_adaptive
    from vivrig.campaign.adaptive_map import ACCURACY_MEANING, MAP_NC, MAP_PNG
    from vivrig.campaign.spec import load_adaptive

    spec, problem = load_adaptive(campaign, budget)
    a = problem.spec
    with Progress(
        TextColumn("{task.description}", style="bold", markup=False),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[acc]}", markup=False),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task(f"{spec.name} ({ex.name}, {a.goal} of {a.learn})", total=a.budget, acc="")

        def tick(done: int, budget: int, acc: float | None) -> None:
            if acc is None:
                bar.update(task, completed=done, total=budget)
            else:
                bar.update(task, completed=done, total=budget, acc=f"accuracy {acc:.3g}")

        res = run_adaptive(problem, folder, ex, progress=tick, inputs={"campaign": campaign})
    t = Table(title=f"{spec.name}: {len(res.samples)} runs of {a.budget} in {folder}")
    for c in ("run", *problem.domain.names, "status", a.learn, "reason"):
        t.add_column(c)
    for s in res.samples:
        v = problem.value(s.row)
        t.add_row(str(s.index + 1), *(f"{x:.4g}" for x in s.point.values()), s.row["status"],
                  "" if v is None else f"{v:.4g}", s.row.get("reason") or "")  # fmt: skip
    console.print(t)
    for r in res.refused:
        console.print(f"refused: {r['name']}: {r['reason']}", highlight=False)
    if res.accuracy:
        n, acc = res.accuracy[-1]
        console.print(f"accuracy after {n} runs: {acc:.4g} ({ACCURACY_MEANING[a.goal]})", highlight=False)
    if res.stopped:
        console.print(f"stopped early: {res.stopped}", highlight=False)
    if (folder / MAP_NC).is_file():
        png = f", {folder / MAP_PNG}" if (folder / MAP_PNG).is_file() else ""
        console.print(f"map: {folder / MAP_NC}{png}", highlight=False)
    if res.stopped.startswith("interrupted"):
        console.print("interrupted: the run going stopped under its supervisor; `campaign run` again resumes")
        raise typer.Exit(exit_codes.INTERRUPTED)
    if any(s.row["status"] == "failed" for s in res.samples):
        raise typer.Exit(1)
