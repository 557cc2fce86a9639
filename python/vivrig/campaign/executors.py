"""Executors: the one interface a campaign's batches run through.

`map(fn, batches, on_result)` calls `fn(batch)` for every batch and hands each result to
`on_result` in the calling process as it arrives (completion order), so the catalog is written
by one process only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import AbstractContextManager, contextmanager
from typing import Any, Protocol

from vivrig.campaign.lifeline import die_with_parent
from vivrig.errors import ConfigError
from vivrig.runtime import interrupts


class Executor(Protocol):
    """Where a campaign's batches run: `map(fn, batches, on_result)` calls `on_result` in
    this process as each batch's rows come back."""

    name: str
    workers: int

    def map(
        self, fn: Callable[[Any], Any], batches: Iterable[Any], on_result: Callable[[Any], None]
    ) -> None: ...

    def kept_open(self) -> AbstractContextManager[Any]:
        """Keep the workers up across several `map` calls (an adaptive campaign's rounds)."""
        ...


class SerialExecutor:
    """Every batch in this process, one after another."""

    name = "serial"
    workers = 1

    @contextmanager
    def kept_open(self) -> Iterator[SerialExecutor]:
        yield self

    def map(self, fn, batches, on_result) -> None:
        for b in batches:
            if interrupts.count():  # a stop signal came: nothing more starts
                return
            on_result(fn(b))


class ProcessExecutor:
    """Local processes (the runs are CPU-bound and hold the GIL in Python's analysis)."""

    name = "processes"

    def __init__(self, workers: int):
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, initializer=die_with_parent)

    @contextmanager
    def kept_open(self) -> Iterator[ProcessExecutor]:
        if self._pool is not None:  # already open: the outermost holder closes it
            yield self
            return
        with self._new_pool() as pool:
            self._pool = pool
            try:
                yield self
            finally:
                self._pool = None

    def map(self, fn, batches, on_result) -> None:
        if self._pool is not None:
            self._map(self._pool, fn, batches, on_result)
            return
        with self._new_pool() as pool:
            self._map(pool, fn, batches, on_result)

    @staticmethod
    def _map(pool: ProcessPoolExecutor, fn, batches, on_result) -> None:
        futures = [pool.submit(fn, b) for b in batches]
        for f in as_completed(futures):
            if interrupts.count():  # what has not started never will; what runs stops itself
                for other in futures:
                    other.cancel()
            if not f.cancelled():
                on_result(f.result())


class DaskExecutor:
    """Dask distributed: a LocalCluster of `workers` single-threaded processes, or an existing
    scheduler at `scheduler` (tcp://host:port)."""

    name = "dask"

    def __init__(self, workers: int = 2, scheduler: str | None = None):
        self.workers, self.scheduler = workers, scheduler
        self._open: Any = None

    @contextmanager
    def _client(self) -> Iterator[Any]:
        from distributed import Client, LocalCluster

        from vivrig.campaign.dask_plugin import DieWithParent

        if self.scheduler:
            try:
                client = Client(self.scheduler, timeout=10)
            except OSError as err:
                raise ConfigError(f"--scheduler {self.scheduler}: cannot connect ({err})") from None
            cluster = None
        else:
            cluster = LocalCluster(
                n_workers=self.workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
            client.register_plugin(DieWithParent())
        try:
            yield client
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    @contextmanager
    def kept_open(self) -> Iterator[DaskExecutor]:
        if self._open is not None:  # already open: the outermost holder closes it
            yield self
            return
        with self._client() as client:
            self._open = client
            try:
                yield self
            finally:
                self._open = None

    def map(self, fn, batches, on_result) -> None:
        if self._open is not None:
            self._map(self._open, fn, batches, on_result)
            return
        with self._client() as client:
            self._map(client, fn, batches, on_result)

    @staticmethod
    def _map(client: Any, fn, batches, on_result) -> None:
        from distributed import as_completed

        futures = client.map(fn, list(batches), pure=False)
        for f in as_completed(futures):
            if interrupts.count():  # nothing more starts; a Dask worker's run goes to its end
                client.cancel([o for o in futures if o.status == "pending"])
            if f.status != "cancelled":
                on_result(f.result())


def make_executor(kind: str | None, workers: int, scheduler: str | None) -> Executor:
    """`--executor` (serial, processes, dask); by default serial for one worker, local
    processes for more (on one machine they beat a Dask LocalCluster's scheduling), Dask for
    any --scheduler."""
    if workers < 1:
        raise ConfigError(f"--workers {workers}: allowed 1 or more")
    if kind is None:
        kind = "dask" if scheduler else ("processes" if workers > 1 else "serial")
    if kind == "serial":
        return SerialExecutor()
    if kind == "processes":
        return ProcessExecutor(workers)
    if kind == "dask":
        return DaskExecutor(workers, scheduler)
    raise ConfigError(f"--executor {kind}: allowed serial, processes, dask")
