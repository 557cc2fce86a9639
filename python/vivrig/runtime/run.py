"""Run a request on its backend and record it: the core's `Runner` owns the run (backend,
driver, supervisor, verdict); this module hands it the configuration (`configure.configure`),
fans what it drains out to the sinks and writes the record."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vivrig import _core
from vivrig.design import Controller
from vivrig.errors import ConfigError
from vivrig.provenance import provenance
from vivrig.runtime import interrupts
from vivrig.runtime.channels import Channel, recorded
from vivrig.runtime.configure import CHUNK, configure
from vivrig.runtime.experiment import RunRequest
from vivrig.runtime.recorder import check_free_space, guard_output
from vivrig.runtime.sinks import RecordSink, Sink


@dataclass
class RunResult:
    path: Path | None
    verdict: str
    abort_reason: str
    timing: dict[str, Any]
    n_samples: int
    # the signal (SIGINT, SIGTERM, SIGHUP) that asked the supervisor to stop the run, if one did
    interrupted: str | None = None


def runner_for(L: RunRequest, controller: Controller | None = None, *, realtime: bool = False):
    """The core's runner for a request, and the attributes of its record."""
    c = configure(L, controller, realtime=realtime)
    try:
        return _core.Runner(c.config.to_core()), c
    except ValueError as err:  # the core's refusal names the field; the user gets it as a message
        raise ConfigError(f"{L.source}: {err}") from None


def execute(
    L: RunRequest,
    out: str | Path | None = None,
    *,
    sinks: Sequence[Sink] = (),
    realtime: bool = False,
    progress: Callable[[float], None] | None = None,
    force: bool = False,
    controller: Controller | None = None,
) -> RunResult:
    """Run a request and hand its samples to every sink as they arrive; with `out`, one of
    them is the HDF5 record there.

    `out` may replace an earlier vivrig record; any other file only with `force`, and never
    the request's own inputs. `controller` skips designing it again where the caller already
    has the request's controller."""
    sinks = list(sinks)
    runner, c = runner_for(L, controller, realtime=realtime)
    record: RecordSink | None = None
    if out is not None:
        guard_output(out, list(L.inputs.values()), force=force)
        n_samples = math.ceil(L.exp.duration_s * L.rig.loop.log_rate_hz) + 1
        check_free_space(out, n_samples, len(recorded(axes=c.axes)))
        record = RecordSink(out, provenance=provenance(dict(L.inputs)))
        sinks.insert(0, record)
    attrs = c.attrs | {"clock": runner.clock, "backend": runner.backend}
    for s in sinks:  # a sink that offers a stop (the monitor's) may ask the supervisor for one
        if hasattr(s, "attach_stop"):
            s.attach_stop(runner.request_stop)
        if hasattr(s, "attach_timing"):  # and read the loop's timing as it accumulates
            s.attach_timing(runner.live)
    channels = recorded(axes=c.axes)
    opened: list[Sink] = []
    try:
        for s in sinks:
            s.open(channels, attrs)
            opened.append(s)
        drain = _Drain(runner, sinks, channels, progress)
        try:
            runner.start()
        except RuntimeError as e:  # the hardware refused to come up: what did not match
            why = f"{L.rig_source}: [backend]: {e}"
            if record is not None:  # sealed failed, without samples: nothing ran
                record.close(
                    "failed", why, {"verdict": "failed", "reason": why, "trip": None, "fault": str(e)}
                )
                opened.remove(record)
            raise ConfigError(why) from None
        idle = 0.05 if runner.clock == "realtime" else 0.0005
        signals_before = interrupts.count()
        with interrupts.handled(runner.request_stop, runner.request_estop):
            while not runner.is_done():
                if not drain():
                    time.sleep(idle)
            drain()
        interrupted = interrupts.name_of(signals_before)
        outcome: dict[str, Any] = dict(runner.outcome())
        if interrupted is not None:  # the supervisor stopped it; the record says who asked
            outcome["interrupted_by"] = interrupted
            outcome["reason"] = f"interrupted by {interrupted}: {outcome['reason']}"
        if record is not None and record.failed is not None:  # the disk filled: it could not go on
            outcome["verdict"], outcome["record_failed"] = "failed", record.failed
            outcome["reason"] = f"the record could not be written on: {record.failed}; {outcome['reason']}"
        verdict, reason = outcome["verdict"], outcome["reason"]
        live = [s for s in sinks if s.live]
        for s in live:  # first, so that what they missed goes into the record
            s.close(verdict, reason, outcome)
        outcome["live_sink_drops"] = {type(s).__name__: getattr(s, "dropped_samples", 0) for s in live}
        for s in sinks:
            if not s.live:
                s.close(verdict, reason, outcome)
        opened.clear()
    finally:
        if not runner.is_done():  # an error or an interrupt mid-run: a controlled stop
            runner.request_stop()
        for s in opened:  # and the record keeps what was flushed
            if isinstance(s, RecordSink):
                s.abort()
    return RunResult(Path(out) if out is not None else None, verdict, reason, outcome, drain.n, interrupted)


class _Drain:
    """Moves the ring's records into every sink; drops are the live sinks' own (sinks.py)."""

    def __init__(self, runner: Any, sinks: list[Sink], channels: tuple[Channel, ...], progress):
        self.runner, self.sinks, self.progress, self.n = runner, sinks, progress, 0
        self.t = channels[0].column

    def __call__(self) -> bool:
        """Drain what waits; False if nothing did."""
        got = False
        while True:
            block = self.runner.drain(CHUNK)
            if block.shape[0] == 0:
                return got
            got = True
            for s in self.sinks:
                s.write(block)
            self.n += block.shape[0]
            if self.progress is not None:
                self.progress(float(block[-1, self.t]))
