"""Telemetry logs in the standard ``.tlog`` layout: 8-byte big-endian time, then a frame.

The time is the simulated time in microseconds (``time_usec`` of the sensor frame in force),
so a lockstep log is the same on every run. Records are written unbuffered, one ``write``
per call, so a process killed with SIGKILL loses nothing the OS has accepted; a record is
never half-written by us, but a crash of the machine may leave a partial last frame, which
the readers in ``gcs_tools`` report and stop at. A write the system refuses (a full disk)
raises :class:`LogWriteError`, whose message names the file.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import BinaryIO

_STAMP = struct.Struct(">Q")


class LogWriteError(OSError):
    """A log file could not be opened or written; the message names it and the reason."""

    def __init__(self, path: Path, action: str, exc: OSError) -> None:
        reason = exc.strerror or (os.strerror(exc.errno) if exc.errno else str(exc))
        super().__init__(f"cannot {action} {path}: {reason}")
        self.path = path


class TlogWriter:
    """Append MAVLink frames to a ``.tlog`` file (a shell object: it owns a file)."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file: BinaryIO = self.path.open("wb", buffering=0)
        except OSError as exc:
            raise LogWriteError(self.path, "create", exc) from exc
        self.records = 0

    def _write(self, data: bytes) -> None:
        try:
            self._file.write(data)
        except OSError as exc:
            raise LogWriteError(self.path, "write", exc) from exc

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
        self._write(b"".join(stamp + bytes(f) for f in frames))
        self.records += len(frames)

    def write_records(self, records: list[tuple[int, bytes]]) -> None:
        """Write ``(time_us, frame)`` records, each with its own stamp, in one system call."""
        if not records:
            return
        self._write(b"".join(_STAMP.pack(max(int(t), 0)) + bytes(f) for t, f in records))
        self.records += len(records)

    def close(self) -> None:
        """Close the file (idempotent; a failure to flush is not raised twice)."""
        if not self._file.closed:
            try:
                self._file.close()
            except OSError as exc:
                raise LogWriteError(self.path, "close", exc) from exc

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
