"""Telemetry logs in the standard ``.tlog`` layout: 8-byte big-endian time, then a frame.

The time is the simulated time in microseconds (``time_usec`` of the sensor frame in force),
so a lockstep log is the same on every run. Records are written unbuffered, one ``write``
per call, so a process killed with SIGKILL loses nothing the OS has accepted; a record is
never half-written by us, but a crash of the machine may leave a partial last frame, which
the readers in ``gcs_tools`` report and stop at.
"""

from __future__ import annotations

import struct
from pathlib import Path

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append MAVLink frames to a ``.tlog`` file (a shell object: it owns a file)."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("wb", buffering=0)
        self.records = 0

    def write(self, time_us: int, frames: list[bytes]) -> None:
        """Write frames stamped with ``time_us`` in one system call.

        Parameters
        ----------
        time_us : int
            Simulated time of the frames, us.
        frames : list of bytes
            Raw MAVLink 2 frames, as sent or received.
        """
        if not frames:
            return
        stamp = _STAMP.pack(max(int(time_us), 0))
        self._file.write(b"".join(stamp + bytes(f) for f in frames))
        self.records += len(frames)

    def write_records(self, records: list[tuple[int, bytes]]) -> None:
        """Write ``(time_us, frame)`` records, each with its own stamp, in one system call."""
        if not records:
            return
        self._file.write(b"".join(_STAMP.pack(max(int(t), 0)) + bytes(f) for t, f in records))
        self.records += len(records)

    def close(self) -> None:
        """Close the file (idempotent)."""
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
