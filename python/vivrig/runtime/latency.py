"""The latency test a lab runs first on a new PC (as LinuxCNC's latency test and cyclictest
do): the loop's thread wakes at the rig's rate, at its priority, for a while, and every
wake-up's lateness against its absolute deadline is counted. The verdict compares the worst
of them with the control period and the supervisor's deadline tolerance (docs/bus.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vivrig import _core

GOOD_FRACTION = 0.1  # of a period: the loop's compute (~0.1 ms at 1 kHz) still fits


@dataclass(frozen=True)
class LatencyResult:
    period_s: float
    count: int
    p50_s: float
    p99_s: float
    p999_s: float
    max_s: float
    bins: list[tuple[float, float, int]]
    sched_fifo: bool
    priority: int
    mlockall: bool
    tolerance_s: float

    def octaves(self) -> list[tuple[float, float, int]]:
        """The histogram's bins (eight per octave) summed by octave, for display."""
        rows: dict[int, list[float]] = {}
        for lo, hi, c in self.bins:
            k = math.floor(math.log2(max(hi, 1e-9) / 1e-9) - 1e-9)
            row = rows.setdefault(k, [lo, hi, 0])
            row[1], row[2] = hi, row[2] + c
        return [(r[0], r[1], int(r[2])) for _, r in sorted(rows.items())]

    @property
    def verdict(self) -> tuple[str, str]:
        T, tol = self.period_s, self.tolerance_s
        rt = "" if self.sched_fifo else " (without SCHED_FIFO: run as root or with CAP_SYS_NICE)"
        if self.max_s <= GOOD_FRACTION * T:
            return "good", f"worst wake-up {self.max_s * 1e6:.0f} µs is within a tenth of the period{rt}"
        if self.p999_s <= tol:
            return (
                "usable",
                f"worst {self.max_s * 1e6:.0f} µs, but 99.9 % within the supervisor's deadline tolerance "
                f"({tol * 1e6:.0f} µs): runs will count occasional missed deadlines{rt}",
            )
        return (
            "unsuitable",
            f"0.1 % of wake-ups are later than {self.p999_s * 1e6:.0f} µs, beyond the deadline tolerance "
            f"({tol * 1e6:.0f} µs): a PREEMPT_RT kernel, an isolated CPU (isolcpus) or a lower rate{rt}",
        )


def run_latency_test(period_s: float, seconds: float, priority: int, tolerance_s: float) -> LatencyResult:
    d = _core.latency_test(period_s, seconds, priority)
    return LatencyResult(
        period_s=d["period_s"], count=d["count"], p50_s=d["p50_s"], p99_s=d["p99_s"],
        p999_s=d["p999_s"], max_s=d["max_s"], bins=[(lo, hi, n) for lo, hi, n in d["bins"]],
        sched_fifo=d["sched_fifo"], priority=d["priority"], mlockall=d["mlockall"], tolerance_s=tolerance_s,
    )  # fmt: skip
