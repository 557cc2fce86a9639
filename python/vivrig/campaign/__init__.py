"""Campaigns: a matrix of runs, or runs a GP chooses (adaptive); run through one executor
interface, resumable, catalogued."""

from typing import TYPE_CHECKING

from vivrig._lazy import lazy_exports

_WHERE = {
    "Catalog": ".catalog",
    "DaskExecutor": ".executors",
    "Executor": ".executors",
    "ProcessExecutor": ".executors",
    "SerialExecutor": ".executors",
    "make_executor": ".executors",
    "Job": ".jobs",
    "run_batch": ".jobs",
    "run_jobs": ".runner",
    "load_campaign": ".spec",
    "load_adaptive": ".spec",
    "run_adaptive": ".adaptive",
}
__all__ = [
    "Catalog",
    "DaskExecutor",
    "Executor",
    "Job",
    "ProcessExecutor",
    "SerialExecutor",
    "load_adaptive",
    "load_campaign",
    "make_executor",
    "run_adaptive",
    "run_batch",
    "run_jobs",
]
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

if TYPE_CHECKING:
    from vivrig.campaign.adaptive import run_adaptive
    from vivrig.campaign.catalog import Catalog
    from vivrig.campaign.executors import (
        DaskExecutor,
        Executor,
        ProcessExecutor,
        SerialExecutor,
        make_executor,
    )
    from vivrig.campaign.jobs import Job, run_batch
    from vivrig.campaign.runner import run_jobs
    from vivrig.campaign.spec import load_adaptive, load_campaign
