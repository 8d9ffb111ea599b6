"""Read ``.tlog`` files: 8-byte big-endian time stamp (simulated us) + one MAVLink frame.

Nothing in a log is lost to one bad record. A record whose frame fails its checksum, or
whose length byte is damaged so that the next record does not start where it says, is
skipped (the frame checksum covers the length byte, so a damaged length fails it too): the
reader resynchronises on the next offset at which a whole record parses with a valid
checksum and a plausible stamp, and counts what it skipped (:attr:`ReadReport.damaged`).
A log cut short (a crash mid-write) is read up to the last whole record and says where it
stopped. Callers decide what damage means: replay and report refuse a damaged log unless
asked to go on.
"""

from __future__ import annotations

import contextlib
import mmap
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

_STAMP = struct.Struct(">Q")
_V2_MAGIC, _V1_MAGIC = 0xFD, 0xFE
#: A resynchronised record's stamp must lie this close to the last good one, us: a random
#: byte pattern that happens to pass the frame checksum is refused by its stamp.
_RESYNC_BACK_US, _RESYNC_AHEAD_US = 10_000_000, 3_600_000_000
#: Pages read are handed back to the system every this many bytes (a long log is mapped,
#: never held in memory whole).
_RELEASE_BYTES = 8 << 20


@dataclass(slots=True)
class ReadReport:
    """How a log read went."""

    path: Path  #: the file
    records: int = 0  #: whole records read
    bad_frames: int = 0  #: records skipped: checksum failed, unknown id or damaged length
    skipped_bytes: int = 0  #: bytes passed over while resynchronising
    resyncs: int = 0  #: times the reader lost and found the record boundaries again
    truncated_at: int | None = None  #: byte offset of an incomplete last record, if any
    notes: list[str] = field(default_factory=list)  #: human-readable remarks

    @property
    def damaged(self) -> bool:
        """True if any record was skipped (a cut-short tail alone is not damage)."""
        return self.bad_frames > 0 or self.resyncs > 0

    def summary(self) -> str:
        """One line for the terminal."""
        text = f"{self.path.name}: {self.records} records"
        if self.bad_frames:
            text += f", {self.bad_frames} damaged records skipped"
        if self.resyncs:
            text += f" ({self.resyncs} resyncs over {self.skipped_bytes} bytes)"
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


def _new_parser(dialect: ModuleType) -> Any:
    parser = dialect.MAVLink(None)
    parser.robust_parsing = True
    return parser


def _parse(dialect: ModuleType, parser: Any, frame: bytes) -> tuple[list[Any], Any]:
    """The good messages of one frame (a checksum failure gives none) and the parser."""
    try:
        msgs = parser.parse_buffer(frame) or []
    except Exception:  # noqa: BLE001 - an unreadable frame is counted, not fatal
        return [], _new_parser(dialect)
    return [m for m in msgs if m.get_type() != "BAD_DATA"], parser


def _record_at(buf: bytes, offset: int, dialect: ModuleType) -> tuple[int, int, list[Any]] | None:
    """``(stamp, end, messages)`` of a whole, valid record starting at ``offset``, else None."""
    length = _frame_length(buf, offset + _STAMP.size)
    end = offset + _STAMP.size + (length or 0)
    if length is None or end > len(buf):
        return None
    good, _ = _parse(dialect, _new_parser(dialect), buf[offset + _STAMP.size : end])
    if len(good) != 1:
        return None
    return _STAMP.unpack_from(buf, offset)[0], end, good


def _resync(buf: bytes, start: int, last_stamp: int | None, dialect: ModuleType) -> int | None:
    """The next offset after ``start`` where a valid record with a plausible stamp begins."""
    offset = start + 1
    while True:
        v2 = buf.find(bytes([_V2_MAGIC]), offset + _STAMP.size)
        v1 = buf.find(bytes([_V1_MAGIC]), offset + _STAMP.size)
        hits = [h for h in (v1, v2) if h >= 0]
        if not hits:
            return None
        offset = min(hits) - _STAMP.size
        found = _record_at(buf, offset, dialect)
        if found is not None:
            stamp = found[0]
            if last_stamp is None or (
                last_stamp - _RESYNC_BACK_US <= stamp <= last_stamp + _RESYNC_AHEAD_US
            ):
                return offset
        offset += 1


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
        Filled with counts, the damaged records skipped and where a truncated log stopped.

    Yields
    ------
    tuple
        Stamp (simulated us) and decoded message, in file order.
    """
    path = Path(path)
    rep = report if report is not None else ReadReport(path)
    with _mapped(path) as buf:
        yield from _records(buf, dialect, rep)


@contextlib.contextmanager
def _mapped(path: Path) -> Iterator[bytes | mmap.mmap]:
    """The file's bytes, memory-mapped (read-only) when it can be: not copied into memory."""
    with path.open("rb") as fh:
        try:
            buf: mmap.mmap | None = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        except (OSError, ValueError):  # empty, or not a regular file
            buf = None
        if buf is None:
            yield fh.read()
            return
        try:
            yield buf
        finally:
            buf.close()


def _release(buf: bytes | mmap.mmap, done: int, released: int) -> int:
    """Drop the mapped pages before ``done`` from our memory (they stay in the page cache)."""
    if not isinstance(buf, mmap.mmap) or not hasattr(mmap, "MADV_DONTNEED"):
        return released
    upto = done - done % mmap.PAGESIZE
    if upto - released >= _RELEASE_BYTES:
        buf.madvise(mmap.MADV_DONTNEED, released, upto - released)
        return upto
    return released


def _records(
    buf: bytes | mmap.mmap, dialect: ModuleType, rep: ReadReport
) -> Iterator[tuple[int, Any]]:
    released = 0
    parser = _new_parser(dialect)
    offset = 0
    last_stamp: int | None = None
    while offset < len(buf):
        if offset + _STAMP.size > len(buf):
            rep.truncated_at = offset
            break
        (stamp,) = _STAMP.unpack_from(buf, offset)
        length = _frame_length(buf, offset + _STAMP.size)
        end = offset + _STAMP.size + (length or 0)
        good: list[Any] = []
        if length is not None and end <= len(buf):
            good, parser = _parse(dialect, parser, buf[offset + _STAMP.size : end])
        if good:
            for msg in good:
                rep.records += 1
                yield stamp, msg
            last_stamp = stamp
            offset = end
            released = _release(buf, offset, released)
            continue
        nxt = _resync(buf, offset, last_stamp, dialect)
        if nxt is None:
            if length is None or end > len(buf):
                rep.truncated_at = offset
                rep.notes.append(f"incomplete record at byte {offset}")
            else:
                rep.bad_frames += 1
                rep.notes.append(f"damaged record at byte {offset} (the last one)")
            break
        if nxt == end:
            rep.bad_frames += 1
            rep.notes.append(f"damaged record at byte {offset}: frame checksum failed")
        else:
            rep.bad_frames += 1
            rep.resyncs += 1
            rep.skipped_bytes += nxt - offset
            rep.notes.append(
                f"damaged record at byte {offset}: resynchronised at byte {nxt} "
                f"({nxt - offset} bytes skipped)"
            )
        parser = _new_parser(dialect)
        offset = nxt
