"""The Dask worker plugin that ties a LocalCluster's worker processes to the campaign.

Its own module so that the Dask import stays off every other campaign's path, and so that the
plugin pickles by reference to the worker processes.
"""

from __future__ import annotations

from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from vivrig.campaign.lifeline import die_with_parent


class DieWithParent(WorkerPlugin):
    """Each worker process exits when the process that started the cluster is gone."""

    name = "vivrig-die-with-parent"

    def setup(self, worker: Any) -> None:
        die_with_parent()
