"""Timing records of a loop in bounded memory: lateness, overruns, any duration's quantiles.

Both processes keep them in their runs (the plant's wall-clock loop and its answer latency,
the flight computer's control loop and its step time) and report them. They read no
clock: the loop measures and records. Memory is fixed however long a run lasts (a soak
of hours stays flat): durations go into a histogram of 1 us bins up to 10 ms and bins 1 %
wide above, so a quantile is exact to 1 us below 10 ms and to 1 % above; the maximum is
exact.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field

FINE_LIMIT_US = 10_000  #: durations below this are binned to 1 us
COARSE_RATIO = 1.01  #: width of each bin above FINE_LIMIT_US, as a ratio of its edges
_COARSE_BINS = int(math.ceil(math.log(1e10 / FINE_LIMIT_US, COARSE_RATIO)))  # up to ~3 h


def _new_counts(n: int) -> array[int]:
    return array("Q", bytes(8 * n))


@dataclass(slots=True)
class DurationStats:
    """Count, mean, maximum and quantiles of non-negative durations (us), bounded memory."""

    count: int = 0  #: durations recorded
    total_us: float = 0.0  #: their sum, us
    max_us: float = 0.0  #: the largest, us (exact)
    fine: array[int] = field(default_factory=lambda: _new_counts(FINE_LIMIT_US))
    coarse: array[int] = field(default_factory=lambda: _new_counts(_COARSE_BINS + 1))

    def record(self, duration_us: float) -> None:
        """Add one duration.

        Parameters
        ----------
        duration_us : float
            The duration, us; negative values count as 0, non-finite ones are ignored.
        """
        if not math.isfinite(duration_us):
            return
        d = max(duration_us, 0.0)
        self.count += 1
        self.total_us += d
        self.max_us = max(self.max_us, d)
        if d < FINE_LIMIT_US:
            self.fine[int(d)] += 1
        else:
            k = int(math.log(d / FINE_LIMIT_US, COARSE_RATIO))
            self.coarse[min(k, _COARSE_BINS)] += 1

    def quantile(self, q: float) -> float:
        """The ``q`` quantile (0..1), us: the lower edge of the bin that holds it.

        Parameters
        ----------
        q : float
            Fraction of the durations at or below the value returned, in [0, 1].

        Returns
        -------
        float
            The quantile, us (to 1 us below 10 ms, to 1 % above; exact for whole
            microseconds below 10 ms); 0.0 when nothing was recorded.
        """
        if self.count == 0:
            return 0.0
        rank = int(q * (self.count - 1)) + 1  # the sorted list's index int(q (n - 1))
        seen = 0
        for us, n in enumerate(self.fine):
            seen += n
            if seen >= rank:
                return float(us)
        for k, n in enumerate(self.coarse):
            seen += n
            if seen >= rank:
                return float(FINE_LIMIT_US * COARSE_RATIO**k)
        return self.max_us

    def summary(self) -> dict[str, float]:
        """Count, p50, p99, max and mean, us (zeros when nothing was recorded).

        Returns
        -------
        dict
            ``count``, ``p50_us``, ``p99_us``, ``max_us``, ``mean_us``.
        """
        mean = self.total_us / self.count if self.count else 0.0
        return {
            "count": self.count,
            "p50_us": self.quantile(0.50),
            "p99_us": self.quantile(0.99),
            "max_us": self.max_us,
            "mean_us": mean,
        }


@dataclass(slots=True)
class LoopTiming:
    """Period error and overruns of a fixed-rate loop, kept as running statistics."""

    period_us: int  #: the loop's nominal period, us
    ticks: int = 0  #: loop iterations
    overruns: int = 0  #: iterations that started a full period or more late
    errors: DurationStats = field(default_factory=DurationStats)  #: start lateness, us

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
        self.errors.record(lateness_us)

    def summary(self) -> dict[str, float]:
        """p50, p99 and max start lateness (us) and the overrun count.

        Returns
        -------
        dict
            ``ticks``, ``overruns``, ``p50_us``, ``p99_us``, ``max_us``.
        """
        if self.ticks == 0:
            return {"ticks": 0, "overruns": 0, "p50_us": 0.0, "p99_us": 0.0, "max_us": 0.0}
        return {
            "ticks": self.ticks,
            "overruns": self.overruns,
            "p50_us": self.errors.quantile(0.50),
            "p99_us": self.errors.quantile(0.99),
            "max_us": self.errors.max_us,
        }
