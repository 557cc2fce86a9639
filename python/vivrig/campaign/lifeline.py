"""A campaign's workers live no longer than the campaign: each watches the process that
started it (local process pools and Dask LocalCluster workers alike)."""

from __future__ import annotations

import os
import threading
import time

PARENT_POLL_S = 0.25


def die_with_parent() -> None:
    """In a worker process: exit as soon as the process that started it is gone.

    A campaign killed with SIGKILL gets no chance to stop its workers, and a worker blocked
    on its task pipe would wait forever. When the parent dies the worker is re-parented, so
    its parent pid changes: a daemon thread watches for that (portable, and immune to the
    thread-exit pitfalls of Linux's PR_SET_PDEATHSIG)."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="vivrig-parent-watch", daemon=True).start()
