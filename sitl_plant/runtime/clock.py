"""The plant's real-time clock: absolute deadlines, and the loop's timing record.

In lockstep the plant is the clock itself (its frames carry ``time_us``); cores never
read a clock, they get ``time_us`` or ``dt_s``.
"""

from __future__ import annotations

import time

from simlink.timing import LoopTiming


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
