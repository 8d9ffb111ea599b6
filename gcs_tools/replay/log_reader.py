"""Read ``.tlog`` files: 8-byte big-endian time stamp (simulated us) + one MAVLink frame.

A log cut short (a crash mid-write) is read up to the last whole record; the reader says
where it stopped instead of raising, so everything before the break stays usable.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

_STAMP = struct.Struct(">Q")
_V2_MAGIC, _V1_MAGIC = 0xFD, 0xFE


@dataclass(slots=True)
class ReadReport:
    """How a log read went."""

    path: Path  #: the file
    records: int = 0  #: whole records read
    bad_frames: int = 0  #: records whose frame failed to parse (checksum, unknown id)
    truncated_at: int | None = None  #: byte offset of an incomplete last record, if any
    notes: list[str] = field(default_factory=list)  #: human-readable remarks

    def summary(self) -> str:
        """One line for the terminal."""
        text = f"{self.path.name}: {self.records} records"
        if self.bad_frames:
            text += f", {self.bad_frames} unreadable"
        if self.truncated_at is not None:
            text += f", truncated at byte {self.truncated_at} (read up to the break)"
        return text


def _frame_length(buf: bytes, offset: int) -> int | None:
    if offset >= len(buf):
        return None
    magic = buf[offset]
    if magic == _V2_MAGIC and offset + 3 <= len(buf):
        signed = buf[offset + 2] & 0x01
        return 12 + buf[offset + 1] + (13 if signed else 0)
    if magic == _V1_MAGIC and offset + 2 <= len(buf):
        return 8 + buf[offset + 1]
    return None


def read_tlog(
    path: Path | str, dialect: ModuleType, report: ReadReport | None = None
) -> Iterator[tuple[int, Any]]:
    """Yield ``(time_us, message)`` for every readable record of a ``.tlog``.

    Parameters
    ----------
    path : Path or str
        The log.
    dialect : module
        pymavlink dialect to decode with.
    report : ReadReport, optional
        Filled with counts and where a truncated log stopped.

    Yields
    ------
    tuple
        Stamp (simulated us) and decoded message, in file order.
    """
    path = Path(path)
    rep = report if report is not None else ReadReport(path)
    buf = path.read_bytes()
    parser = dialect.MAVLink(None)
    parser.robust_parsing = True
    offset = 0
    while offset < len(buf):
        if offset + _STAMP.size > len(buf):
            rep.truncated_at = offset
            break
        (stamp,) = _STAMP.unpack_from(buf, offset)
        length = _frame_length(buf, offset + _STAMP.size)
        end = offset + _STAMP.size + (length or 0)
        if length is None or end > len(buf):
            rep.truncated_at = offset
            rep.notes.append(f"incomplete record at byte {offset}")
            break
        try:
            msgs = parser.parse_buffer(buf[offset + _STAMP.size : end]) or []
        except Exception:  # noqa: BLE001 - an unreadable frame is counted, not fatal
            msgs = []
            parser = dialect.MAVLink(None)
            parser.robust_parsing = True
        good = [m for m in msgs if m.get_type() != "BAD_DATA"]
        if not good:
            rep.bad_frames += 1
        for msg in good:
            rep.records += 1
            yield stamp, msg
        offset = end
