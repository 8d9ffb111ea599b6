"""Timing record of a fixed-rate loop: how late each iteration started, and the overruns.

Both processes keep one in their real-time runs (the plant's wall-clock loop, the flight
computer's control loop) and report it. It reads no clock: the loop measures and records.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(slots=True)
class LoopTiming:
    """Period error and overruns of a fixed-rate loop, kept as running statistics."""

    period_us: int  #: the loop's nominal period, us
    ticks: int = 0  #: loop iterations
    overruns: int = 0  #: iterations that started a full period or more late
    errors_us: list[float] = field(default_factory=list)  #: start lateness per tick, us

    def record(self, lateness_us: float) -> None:
        """Record how late one iteration started against its absolute deadline.

        Parameters
        ----------
        lateness_us : float
            Start time minus deadline, us (>= period_us counts as an overrun).
        """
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
