"""Every stop goes through the supervisor: SIGINT, SIGTERM and SIGHUP ask it for a controlled
stop instead of ending the process, and a second SIGINT for an e-stop (docs/runtime.md,
"Interrupts and exit codes").

While a run is going, `handled(stop, estop)` holds the three handlers; the drain loop goes on,
the supervisor brings the drive to rest, and the record is sealed with how the run ended. A
campaign asks `count()` between runs and starts no more once one came.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, suppress
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

# the signals this process has been asked to stop by, in order (process-wide: a campaign's
# worker and its parent each keep their own)
_received: list[int] = []


def count() -> int:
    """How many stop signals this process has had: a run compares it before and after."""
    return len(_received)


def clear() -> None:
    """Forget earlier signals: a campaign starts with none (a process may run several)."""
    _received.clear()


def name_of(index: int) -> str | None:
    """The name of the stop signal at `index` in the order they came, or None."""
    return signal.Signals(_received[index]).name if index < len(_received) else None


@contextmanager
def _routed(on_signal: Callable[[int, FrameType | None], None]) -> Iterator[None]:
    """`on_signal` for SIGINT, SIGTERM and SIGHUP while the block runs, the handlers before it
    restored after. Off the main thread (a notebook's worker, a test's thread) signals cannot
    be caught, and nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {s: signal.signal(s, on_signal) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in before.items():
            signal.signal(s, h)


def handled(stop: Callable[[], None], estop: Callable[[], None]) -> AbstractContextManager[None]:
    """Route SIGINT, SIGTERM and SIGHUP to `stop` (the first while the block runs) and a
    repeated SIGINT to `estop`."""
    start = len(_received)  # a notebook's kernel lives on: earlier runs' signals are not this one's

    def on_signal(signum: int, frame: FrameType | None) -> None:
        again = len(_received) > start
        _received.append(signum)
        if again and signum == signal.SIGINT:
            estop()
        else:
            stop()

    return _routed(on_signal)


def ending(stop: Callable[[], None]) -> AbstractContextManager[None]:
    """Outside a run (the monitor's page kept up after it): SIGINT, SIGTERM and SIGHUP call
    `stop`, which ends the wait, whatever the process inherited: a job a shell started in the
    background without job control inherits SIGINT ignored, and no KeyboardInterrupt comes."""
    return _routed(lambda signum, frame: stop())


def remembered() -> AbstractContextManager[None]:
    """A campaign's parent between runs: a stop signal is remembered (`count()`), not fatal, so
    the campaign catalogues what ran and starts nothing more. SIGTERM and SIGHUP, which come to
    this process alone, are passed on to its worker processes, whose runs stop under their
    supervisors; a terminal's SIGINT reaches them by itself."""

    def on_signal(signum: int, frame: FrameType | None) -> None:
        _received.append(signum)
        if signum != signal.SIGINT:
            for child in multiprocessing.active_children():
                with suppress(ProcessLookupError):
                    os.kill(child.pid or 0, signum)

    return _routed(on_signal)
