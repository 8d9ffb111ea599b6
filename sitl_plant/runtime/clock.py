"""The plant's real-time clock: absolute deadlines, and the loop's timing record.

In lockstep the plant is the clock itself (its frames carry ``time_us``); cores never
read a clock, they get ``time_us`` or ``dt_s``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass(slots=True)
class LoopTiming:
    """Period error and overruns of a fixed-rate loop, kept as running statistics."""

    period_us: int  #: the loop's nominal period, us
    ticks: int = 0  #: loop iterations
    overruns: int = 0  #: iterations that started a full period or more late
    errors_us: list[float] = field(default_factory=list)  #: start lateness per tick, us

    def record(self, lateness_us: float) -> None:
        """Record how late one iteration started against its absolute deadline."""
        self.ticks += 1
        if lateness_us >= self.period_us:
            self.overruns += 1
        if len(self.errors_us) < 1_000_000:
            self.errors_us.append(lateness_us)

    def summary(self) -> dict[str, float]:
        """p50, p99 and max start lateness (us) and the overrun count."""
        if not self.errors_us:
            return {"ticks": 0, "overruns": 0, "p50_us": 0.0, "p99_us": 0.0, "max_us": 0.0}
        errs = sorted(self.errors_us)
        return {
            "ticks": self.ticks,
            "overruns": self.overruns,
            "p50_us": errs[len(errs) // 2],
            "p99_us": errs[int(0.99 * (len(errs) - 1))],
            "max_us": errs[-1],
        }


class WallClock:
    """The wall clock, for interactive real-time runs: absolute deadlines, no drift."""

    def __init__(self, period_us: int) -> None:
        self._start_ns = time.monotonic_ns()
        self._period_ns = period_us * 1000
        self._next_ns = self._start_ns
        self.timing = LoopTiming(period_us)

    def now_us(self) -> int:
        """Microseconds since the clock started."""
        return (time.monotonic_ns() - self._start_ns) // 1000

    def remaining_s(self) -> float:
        """Seconds until the next deadline (negative if it has passed)."""
        return (self._next_ns + self._period_ns - time.monotonic_ns()) * 1e-9

    def wait_next_tick(self) -> int:
        """Sleep until the next absolute deadline, record the lateness, return its time.

        A late loop does not try to catch up with a burst: deadlines that have already
        passed are skipped (and counted as overruns).
        """
        self._next_ns += self._period_ns
        remaining = self._next_ns - time.monotonic_ns()
        if remaining > 200_000:
            time.sleep((remaining - 150_000) * 1e-9)
        while time.monotonic_ns() < self._next_ns:
            pass
        late_ns = time.monotonic_ns() - self._next_ns
        self.timing.record(late_ns / 1000.0)
        if late_ns >= self._period_ns:
            self._next_ns += (late_ns // self._period_ns) * self._period_ns
        return (self._next_ns - self._start_ns) // 1000
