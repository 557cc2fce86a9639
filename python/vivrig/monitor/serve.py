"""Start a monitor for a run request: its store, its sink and its server."""

from __future__ import annotations

from vivrig.errors import ConfigError
from vivrig.monitor.server import MonitorServer
from vivrig.monitor.sink import MonitorSink
from vivrig.monitor.store import RunStore
from vivrig.runtime.configure import limits_for
from vivrig.runtime.experiment import RunRequest


def parse_address(text: str) -> tuple[str, int]:
    """`HOST:PORT` (port 0: any free one); a malformed one is a `ConfigError` saying so."""
    host, sep, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not sep or not host or not 0 <= number <= 65535:
        raise ConfigError(f"--monitor-at {text!r}: allowed HOST:PORT, e.g. 127.0.0.1:8765 (port 0: any free)")
    return host, number


def start_monitor(L: RunRequest, address: str, allow_stop: bool) -> tuple[MonitorSink, MonitorServer]:
    """A serving monitor and the sink that feeds it, for the run of `L`."""
    host, port = parse_address(address)
    lim = limits_for(L)
    limits = {
        "soft_travel": lim.soft_travel,
        "hard_travel": lim.hard_travel,
        "max_velocity": lim.max_velocity,
    }
    if L.exp.structure.inline is not None:  # a two-axis run: the in-line axis's own travel
        x = limits_for(L, inline=True)
        limits |= {"inline_soft_travel": x.soft_travel, "inline_hard_travel": x.hard_travel}
    store = RunStore(limits=limits)
    server = MonitorServer(store, host, port, allow_stop).start()
    return MonitorSink(store, title=f"{L.exp.mode} run of {L.source}"), server
