"""Start a monitor for a run request (its store, its sink and its server), refuse an address
beyond this machine unless asked for, and keep the page up after the end."""

from __future__ import annotations

import threading
import time
from pathlib import Path

from vivrig.errors import ConfigError
from vivrig.monitor.server import MonitorServer, is_loopback
from vivrig.monitor.sink import MonitorSink
from vivrig.monitor.store import RunStore
from vivrig.runtime import interrupts
from vivrig.runtime.configure import limits_for
from vivrig.runtime.experiment import RunRequest

CLOSED_GRACE_S = 5.0  # a page gone this long was closed, not reloaded


def parse_address(text: str, public: bool = False, flag: str = "--monitor-at") -> tuple[str, int]:
    """`HOST:PORT` (port 0: any free one); a malformed one is a `ConfigError` saying so, and so
    is a HOST beyond this machine's loopback without `public`."""
    host, sep, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not sep or not host or not 0 <= number <= 65535:
        raise ConfigError(f"{flag} {text!r}: allowed HOST:PORT, e.g. 127.0.0.1:8765 (port 0: any free)")
    if not is_loopback(host) and not public:
        raise ConfigError(
            f"{flag} {text!r} serves the page beyond this machine, over plain HTTP: add --public to "
            "mean it, or use 127.0.0.1 (docs/monitor.md, Security)"
        )
    return host, number


def public_warning(host: str, allow_stop: bool) -> str | None:
    """What a user is told when the page is served beyond loopback, or None."""
    if is_loopback(host):
        return None
    stop = " and the stop token travels unencrypted" if allow_stop else ""
    return (
        f"warning: the monitor is served on {host} over plain HTTP: anyone who can reach this "
        f"machine can watch the run{stop}"
    )


def start_monitor(
    L: RunRequest, address: str, allow_stop: bool, record: Path | None = None, public: bool = False
) -> tuple[MonitorSink, MonitorServer]:
    """A serving monitor and the sink that feeds it, for the run of `L` recorded at `record`."""
    host, port = parse_address(address, public)
    lim = limits_for(L)
    limits = {
        "soft_travel": lim.soft_travel,
        "hard_travel": lim.hard_travel,
        "max_velocity": lim.max_velocity,
    }
    if L.exp.structure.inline is not None:  # a two-axis run: the in-line axis's own travel
        x = limits_for(L, inline=True)
        limits |= {"inline_soft_travel": x.soft_travel, "inline_hard_travel": x.hard_travel}
    store = RunStore(limits=limits, record=str(record) if record is not None else "")
    server = MonitorServer(store, host, port, allow_stop).start()
    return MonitorSink(store, title=f"{L.exp.mode} run of {L.source}"), server


def linger(server: MonitorServer, seconds: float | None, say) -> None:
    """Keep the page up after the end: `seconds`, or with None until the last page that was
    open is closed (gone for `CLOSED_GRACE_S`, so a reload is not a close); Ctrl-C, SIGTERM
    or SIGHUP end it either way."""
    done = threading.Event()
    with interrupts.ending(done.set):
        if seconds is not None:
            if seconds > 0:
                say(f"monitor: the page stays up for {seconds:g} s")
                done.wait(seconds)
            return
        say(f"monitor: the page stays up at {server.url} until you close it or press Ctrl-C")
        gone_since = None
        while not done.wait(0.25):
            if server.clients > 0 or not server.served_pages:
                gone_since = None
            elif gone_since is None:
                gone_since = time.monotonic()
            elif time.monotonic() - gone_since > CLOSED_GRACE_S:
                return


def until_stopped(busy) -> None:
    """Wait while `busy()` holds (every 0.2 s), until Ctrl-C, SIGTERM or SIGHUP."""
    done = threading.Event()
    with interrupts.ending(done.set):
        while busy() and not done.wait(0.2):
            pass
