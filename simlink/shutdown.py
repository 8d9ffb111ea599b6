"""A clean stop on SIGINT and SIGTERM for both processes: a flag, never an exception.

A signal that raised KeyboardInterrupt could land inside a compiled kernel (and leave a
``SystemError`` and no report); instead the handler only records the signal, and each
process's loop reads :meth:`StopSignal.requested` once per turn, then closes its logs and
writes its report.
"""

from __future__ import annotations

import signal
from types import FrameType


class StopSignal:
    """Installs handlers for SIGINT and SIGTERM that set a flag (a shell object)."""

    def __init__(self) -> None:
        self.name: str | None = None  #: the signal that asked us to stop
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.name = signal.Signals(signum).name

    def requested(self) -> bool:
        """Whether a stop signal arrived.

        Returns
        -------
        bool
            True once SIGINT or SIGTERM was received.
        """
        return self.name is not None
