"""The kernel threads a bus frame passes through, and their priority against the loop's.

A frame sent or received on Linux is finished in the network softirq, which runs in
`ksoftirqd/N` when the CPU is busy or, on PREEMPT_RT, always. Those threads run at ordinary
priority by default, so a loop and a receive thread at SCHED_FIFO can keep them off the CPU
and hold their own frame back: on this project's 2-core virtual machines a raw-socket round
trip over a veth pair went from p99 0.45 ms to 5 ms that way (docs/bus.md, Timing). Raising
them above the loop (SCHED_FIFO 95, as for a NIC's interrupt thread) is the usual
remedy."""

from __future__ import annotations

import os
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path

LOOP_PRIORITY = 80
NETWORK_PRIORITY = 95


@dataclass(frozen=True)
class KernelThread:
    """A kernel thread's scheduling: policy (os.SCHED_*) and real-time priority."""

    pid: int
    name: str
    policy: int
    priority: int

    @property
    def below_loop(self) -> bool:
        return self.policy != os.SCHED_FIFO or self.priority <= LOOP_PRIORITY


def network_threads() -> list[KernelThread]:
    """ksoftirqd/N for every CPU, with their scheduling now."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            name = (d / "comm").read_text().strip()
        except OSError:
            continue
        if name.startswith("ksoftirqd/"):
            pid = int(d.name)
            try:
                policy, prio = os.sched_getscheduler(pid), os.sched_getparam(pid).sched_priority
            except OSError:
                continue
            out.append(KernelThread(pid, name, policy, prio))
    return sorted(out, key=lambda k: k.name)


def raise_network_threads(priority: int = NETWORK_PRIORITY) -> list[KernelThread]:
    """Set every ksoftirqd to SCHED_FIFO `priority`; returns their scheduling before. Needs
    root or CAP_SYS_NICE; a PermissionError says so."""
    before = network_threads()
    for k in before:
        try:
            os.sched_setscheduler(k.pid, os.SCHED_FIFO, os.sched_param(priority))
        except PermissionError:
            raise PermissionError(
                f"raising {k.name} to SCHED_FIFO {priority} needs root or CAP_SYS_NICE"
            ) from None
    return before


def restore(threads: list[KernelThread]) -> None:
    """Put each thread back to the scheduling it had."""
    for k in threads:
        with suppress(OSError):
            os.sched_setscheduler(k.pid, k.policy, os.sched_param(k.priority))


@contextmanager
def network_threads_raised(priority: int = NETWORK_PRIORITY):
    """`with network_threads_raised():` ksoftirqd above the loop, restored afterwards."""
    before = raise_network_threads(priority)
    try:
        yield before
    finally:
        restore(before)
