"""Compiled MAVLink 2 pack and parse of the lockstep frame's messages, on byte arrays.

This module gives pymavlink's bytes from numba kernels, with no message objects at all, for
the two processes' compiled frame paths (``sitl_plant/mavlink/codec/frame_messages.py``,
``autopilot/mavlink/codec/frame_messages.py``) and the in-process loop's wire
(:func:`round_trip`). A message is a float64 vector of its payload's
values in wire order (arrays flattened); its :class:`MessageLayout` is generated from the
dialect class's own definition: the payload ``struct`` format (``unpacker.format``, the
MAVLink 2 size-sorted order and types), ``ordered_fieldnames`` and ``array_lengths`` for
the names, ``id`` and ``crc_extra``. Nothing about a message is typed here.

Packing (:func:`pack_message`) writes what pymavlink's ``msg.pack(mav)`` gives for an
unsigned link: the v2 header, the payload with its trailing zero bytes cut (one kept), the
X.25 checksum seeded with the ``crc_extra``. A value ``struct`` would refuse (a finite
float beyond float32's range, an integer field given a fraction or a value beyond its
type) makes it return -1 and write nothing the caller sends.

Parsing (:func:`scan_datagram`) walks a datagram of back-to-back frames and accepts it only
if every frame is a well-formed unsigned MAVLink 2 frame of a covered message with a good
checksum and a payload no longer than the message's; :func:`unpack_payload` then reads one
frame's values (the cut zeros restored). Whatever it does not accept the caller hands to
the endpoint's pymavlink path, so every refusal is counted where it always was.

``tests/simlink/test_frame_codec.py`` checks both against pymavlink byte for byte on random
values.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from types import ModuleType

import numba
import numpy as np

#: slot types of a layout (``MessageLayout.slots[:, 1]``)
T_F32, T_F64, T_U8, T_I8, T_U16, T_I16, T_U32, T_I32, T_U64, T_I64 = range(10)
_CODES = {
    "f": (T_F32, 4),
    "d": (T_F64, 8),
    "B": (T_U8, 1),
    "b": (T_I8, 1),
    "H": (T_U16, 2),
    "h": (T_I16, 2),
    "I": (T_U32, 4),
    "i": (T_I32, 4),
    "Q": (T_U64, 8),
    "q": (T_I64, 8),
}
_SIZE = np.array([4, 8, 1, 1, 2, 2, 4, 4, 8, 8], dtype=np.int64)
_SIGNED = np.array([0, 0, 0, 1, 0, 1, 0, 1, 0, 1], dtype=np.int64)
HEADER_LEN = 10  #: MAVLink 2 header bytes (magic .. 3-byte message id)
CRC_LEN = 2
MAGIC_V2 = 0xFD
SIGNATURE_LEN = 13  #: a signed frame's link id, timestamp and signature bytes
#: frame records of :func:`scan_datagram`: start, table row, payload length, seq, system
#: id, component id, end (after the checksum and any signature)
F_START, F_ROW, F_LEN, F_SEQ, F_SYS, F_COMP, F_END = range(7)
N_F = 7
_EXACT_U64 = float(2**53)  #: integers a float64 holds exactly (below this)


@dataclass(frozen=True)
class MessageLayout:
    """One message's wire layout, generated from its dialect class."""

    name: str  #: MAVLink message name
    msg_id: int  #: message id
    crc_extra: int  #: the checksum seed byte of its definition
    size: int  #: full payload length, bytes
    slots: np.ndarray  #: (n, 2) int64: byte offset and ``T_*`` type of each wire value
    index: dict[str, int]  #: field name -> its first slot (arrays: element 0)

    @property
    def n_values(self) -> int:
        """Values of the message (array elements counted one by one)."""
        return int(self.slots.shape[0])

    def indices(self, fields: tuple[str, ...]) -> np.ndarray:
        """The first slots of ``fields``, in their order (int64), for a kernel's lookups.

        Parameters
        ----------
        fields : tuple of str
            Field names of the message.

        Returns
        -------
        numpy.ndarray
            ``index[f]`` of each.
        """
        return np.array([self.index[f] for f in fields], dtype=np.int64)


def layout(cls: type) -> MessageLayout:
    """The :class:`MessageLayout` of a generated pymavlink message class.

    Parameters
    ----------
    cls : type
        A ``MAVLink_*_message`` class of a generated dialect.

    Returns
    -------
    MessageLayout
        Its layout.

    Raises
    ------
    ValueError
        If the class has char fields, or its struct format and field lists disagree.
    """
    fmt: str = cls.unpacker.format  # type: ignore[attr-defined]
    name: str = cls.msgname  # type: ignore[attr-defined]
    if fmt[0] != "<":
        raise ValueError(f"{name}: payload format {fmt!r} is not little-endian")
    slots, offset, runs = [], 0, []
    for count_text, code in re.findall(r"(\d*)([a-zA-Z])", fmt[1:]):
        if code not in _CODES:
            raise ValueError(f"{name}: payload type {code!r} is not covered")
        kind, size = _CODES[code]
        count = int(count_text) if count_text else 1
        runs.append(count)
        for _ in range(count):
            slots.append((offset, kind))
            offset += size
    if offset != struct.calcsize(fmt):
        raise ValueError(f"{name}: payload layout does not match its struct")
    wire_names: list[str] = list(cls.ordered_fieldnames)  # type: ignore[attr-defined]
    lengths: list[int] = list(cls.array_lengths)  # type: ignore[attr-defined]
    if [max(n, 1) for n in lengths] != runs or len(wire_names) != len(runs):
        raise ValueError(f"{name}: field lists do not match the payload format {fmt!r}")
    index, first = {}, 0
    for field_name, run in zip(wire_names, runs, strict=True):
        index[field_name] = first
        first += run
    return MessageLayout(
        name=name,
        msg_id=int(cls.id),  # type: ignore[attr-defined]
        crc_extra=int(cls.crc_extra),  # type: ignore[attr-defined]
        size=offset,
        slots=np.array(slots, dtype=np.int64).reshape(-1, 2),
        index=index,
    )


def layouts(dialect: ModuleType, names: tuple[str, ...]) -> dict[str, MessageLayout]:
    """The layouts of ``names`` in ``dialect`` (a generated pymavlink module).

    Parameters
    ----------
    dialect : module
        The dialect.
    names : tuple of str
        Message names.

    Returns
    -------
    dict
        Name -> layout.

    Raises
    ------
    KeyError
        If the dialect has no such message.
    """
    classes = {cls.msgname: cls for cls in dialect.mavlink_map.values()}
    missing = [n for n in names if n not in classes]
    if missing:
        raise KeyError(f"the dialect has no {', '.join(missing)}")
    return {n: layout(classes[n]) for n in names}


#: values of a message a codec table holds at the most (arrays counted by element)
MAX_VALUES = 48
#: named fields of a message a codec table indexes at the most
MAX_FIELDS = 16


def codec_table(dialect: ModuleType, spec: tuple[tuple[str, tuple[str, ...]], ...]) -> np.recarray:
    """The compiled codec's table of some messages: their ids, layouts and named fields.

    Row ``r`` describes the ``r``-th message of ``spec``: ``ids[r]`` its message id,
    ``crc_extra`` and payload size, ``slots[r, :n_values[r]]`` its :class:`MessageLayout`
    slots, and ``field[r, k]`` the first slot of the ``k``-th field ``spec`` names for it
    (the kernels read a message's values by these, never by a literal index).

    Parameters
    ----------
    dialect : module
        The generated pymavlink dialect the layouts come from.
    spec : tuple
        ``(message name, (field name, ...))`` per row.

    Returns
    -------
    numpy.recarray
        (1,) record with fields ``ids`` (m, 3), ``slots`` (m, MAX_VALUES, 2),
        ``n_values`` (m,) and ``field`` (m, MAX_FIELDS), all int64.

    Raises
    ------
    KeyError
        If the dialect lacks a message or a message lacks a field.
    ValueError
        If a message has more values or named fields than the table holds.
    """
    lays = layouts(dialect, tuple(name for name, _ in spec))
    m = len(spec)
    dtype = np.dtype(
        [
            ("ids", np.int64, (m, 3)),
            ("slots", np.int64, (m, MAX_VALUES, 2)),
            ("n_values", np.int64, (m,)),
            ("field", np.int64, (m, MAX_FIELDS)),
        ]
    )
    table = np.zeros(1, dtype=dtype).view(np.recarray)
    t = table[0]
    for r, (name, fields) in enumerate(spec):
        lay = lays[name]
        if lay.n_values > MAX_VALUES or len(fields) > MAX_FIELDS:
            raise ValueError(f"{name}: more values or named fields than a codec table holds")
        t.ids[r] = (lay.msg_id, lay.crc_extra, lay.size)
        t.slots[r, : lay.n_values] = lay.slots
        t.n_values[r] = lay.n_values
        t.field[r] = -1
        t.field[r, : len(fields)] = lay.indices(fields)
    table.flags.writeable = False
    return table


@numba.njit(cache=True)
def crc_x25(buf: np.ndarray, start: int, end: int, crc_extra: int) -> int:
    """MAVLink's X.25 checksum (CRC-16/MCRF4XX) of ``buf[start:end]`` then ``crc_extra``.

    Parameters
    ----------
    buf : numpy.ndarray
        Bytes (uint8).
    start, end : int
        The span checked (a frame's header after the magic byte, and its payload).
    crc_extra : int
        The message definition's seed byte, checked after the span.

    Returns
    -------
    int
        The 16-bit checksum.
    """
    crc = 0xFFFF
    for i in range(start, end + 1):
        b = crc_extra if i == end else int(buf[i])
        tmp = (b ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


@numba.njit(cache=True)
def _read_uint(buf: np.ndarray, at: int, size: int) -> int:
    v = 0
    for k in range(size - 1, -1, -1):
        v = (v << 8) | int(buf[at + k])
    return v


@numba.njit(cache=True)
def unpack_payload(
    buf: np.ndarray, start: int, length: int, table: np.ndarray, row: int, out: np.ndarray
) -> bool:
    """The values of a payload of ``length`` bytes at ``buf[start]`` into ``out``.

    Parameters
    ----------
    buf : numpy.ndarray
        Bytes (uint8).
    start : int
        Where the payload begins.
    length : int
        Its length as sent (bytes past it, cut by the sender, read as zero).
    table : numpy.ndarray
        (1,) :func:`codec_table` record.
    row : int
        The message's row.
    out : numpy.ndarray
        (>= n_values,) float64, written in wire order.

    Returns
    -------
    bool
        False if a 64-bit integer is too large for a float64 to hold exactly (2**53 or
        more): it is then the nearest float64 (``out`` is complete either way).
    """
    t = table[0]
    slots = t.slots[row]
    scratch = np.zeros(8, dtype=np.uint8)
    f32 = scratch[0:4].view(np.float32)
    f64 = scratch.view(np.float64)
    exact = True
    for j in range(t.n_values[row]):
        at, kind = slots[j, 0], slots[j, 1]
        size = _SIZE[kind]
        for k in range(8):
            scratch[k] = buf[start + at + k] if k < size and at + k < length else 0
        if kind == T_F32:
            out[j] = np.float64(f32[0])
        elif kind == T_F64:
            out[j] = f64[0]
        elif kind == T_U64 or kind == T_I64:
            # two 32-bit halves: a uint64 past 2**63 must not wrap to a negative int64
            low, high = _read_uint(scratch, 0, 4), _read_uint(scratch, 4, 4)
            if kind == T_I64 and high >= 1 << 31:
                out[j] = float(high - (1 << 32)) * 4294967296.0 + float(low)
            else:
                out[j] = float(high) * 4294967296.0 + float(low)
            exact = exact and abs(out[j]) < _EXACT_U64
        else:
            v = _read_uint(scratch, 0, size)
            if _SIGNED[kind] and v >= 1 << (8 * size - 1):
                out[j] = float(v - (1 << (8 * size)))
            else:
                out[j] = float(v)
    return exact


@numba.njit(cache=True)
def _write_value(dst: np.ndarray, at: int, kind: int, v: float, scratch: np.ndarray) -> bool:
    """One value at ``dst[at]`` as ``struct`` packs it; False where ``struct`` raises."""
    size = _SIZE[kind]
    if kind == T_F32:
        y = np.float32(v)
        if np.isinf(y) and np.isfinite(v):
            return False
        scratch[0:4].view(np.float32)[0] = y
    elif kind == T_F64:
        scratch.view(np.float64)[0] = v
    else:
        if not np.isfinite(v) or v != np.floor(v):
            return False
        bits = 8 * size
        if _SIGNED[kind]:
            if not (-(2.0 ** (bits - 1)) <= v < 2.0 ** (bits - 1)):
                return False
        elif not (0.0 <= v < 2.0**bits) or v >= _EXACT_U64:
            return False
        n = np.int64(v)
        for k in range(size):
            scratch[k] = (n >> (8 * k)) & 0xFF
    for k in range(size):
        dst[at + k] = scratch[k]
    return True


@numba.njit(cache=True)
def pack_message(
    out: np.ndarray,
    pos: int,
    values: np.ndarray,
    table: np.ndarray,
    row: int,
    seq: int,
    sender: np.ndarray,
) -> int:
    """Write the MAVLink 2 frame of ``values`` at ``out[pos]``.

    Parameters
    ----------
    out : numpy.ndarray
        Bytes (uint8) written.
    pos : int
        Where the frame begins.
    values : numpy.ndarray
        The payload's values in wire order (float64).
    table : numpy.ndarray
        (1,) :func:`codec_table` record.
    row : int
        The message's row.
    seq : int
        The frame's sequence number (the sender's ``mav.seq``).
    sender : numpy.ndarray
        (3,) int64: the sender's system id, component id, and the frame's incompatibility
        flags (1: signed; the 13 signature bytes are the signer's to append).

    Returns
    -------
    int
        The end of the frame: the bytes pymavlink's ``msg.pack(mav)`` gives before a
        signature (the payload's trailing zeros cut, one byte kept); -1 if ``struct``
        would refuse a value or ``out`` is too short.
    """
    t = table[0]
    size = t.ids[row, 2]
    if pos + HEADER_LEN + size + CRC_LEN > out.shape[0]:
        return -1
    slots = t.slots[row]
    scratch = np.zeros(8, dtype=np.uint8)
    body = pos + HEADER_LEN
    for j in range(t.n_values[row]):
        if not _write_value(out, body + slots[j, 0], slots[j, 1], values[j], scratch):
            return -1
    length = size
    while length > 1 and out[body + length - 1] == 0:
        length -= 1
    msg_id = t.ids[row, 0]
    out[pos] = MAGIC_V2
    out[pos + 1] = length
    out[pos + 2] = sender[2]
    out[pos + 3] = 0
    out[pos + 4] = seq & 0xFF
    out[pos + 5] = sender[0]
    out[pos + 6] = sender[1]
    out[pos + 7] = msg_id & 0xFF
    out[pos + 8] = (msg_id >> 8) & 0xFF
    out[pos + 9] = (msg_id >> 16) & 0xFF
    end = body + length
    crc = crc_x25(out, pos + 1, end, t.ids[row, 1])
    out[end] = crc & 0xFF
    out[end + 1] = crc >> 8
    return int(end + CRC_LEN)


@numba.njit(cache=True)
def round_trip(values: np.ndarray, table: np.ndarray, row: int) -> bool:
    """What :func:`pack_message` then :func:`unpack_payload` make of values, without bytes.

    The values are rounded in place. A float32 field is rounded to float32 (its sign, NaN
    and infinities kept); a float64 field and an integer field in its type's range are
    unchanged. The in-process loops
    carry the frame's values through this instead of packing and parsing them:
    ``tests/simlink/test_frame_codec.py`` holds it to the pack and parse of random values.

    Parameters
    ----------
    values : numpy.ndarray
        The message's values in wire order (float64), rounded in place.
    table : numpy.ndarray
        (1,) :func:`codec_table` record.
    row : int
        The message's row.

    Returns
    -------
    bool
        False where :func:`pack_message` would refuse a value (``values`` then partly
        rounded): a finite float beyond float32's range, an integer field given a fraction,
        a non-number or a value beyond its type, or an unsigned one of 2**53 or more.
    """
    t = table[0]
    slots = t.slots[row]
    for j in range(t.n_values[row]):
        kind, v = slots[j, 1], values[j]
        if kind == T_F32:
            y = np.float32(v)
            if np.isinf(y) and np.isfinite(v):
                return False
            values[j] = np.float64(y)
        elif kind != T_F64:
            if not np.isfinite(v) or v != np.floor(v):
                return False
            bits = 8 * _SIZE[kind]
            if _SIGNED[kind]:
                if not (-(2.0 ** (bits - 1)) <= v < 2.0 ** (bits - 1)):
                    return False
            elif not (0.0 <= v < 2.0**bits) or v >= _EXACT_U64:
                return False
    return True


@numba.njit(cache=True)
def scan_datagram(data: np.ndarray, n: int, table: np.ndarray, frames: np.ndarray) -> int:
    """The frames of a datagram, if it is nothing but clean frames of covered messages.

    Parameters
    ----------
    data : numpy.ndarray
        The datagram's bytes (uint8).
    n : int
        Its length.
    table : numpy.ndarray
        (1,) :func:`codec_table` record of the covered messages.
    frames : numpy.ndarray
        (m, N_F) int64, one row ``F_*`` per frame written (``F_ROW``: its table row).

    Returns
    -------
    int
        The number of frames; -1 unless the datagram is back-to-back well-formed MAVLink 2
        frames of covered messages, each with a good checksum and a payload no longer than
        its message's, and no more of them than ``frames`` has rows. A signed frame's 13
        signature bytes are skipped, not checked: the link's verifier checked them first.
    """
    ids = table[0].ids
    count = 0
    i = 0
    while i < n:
        if n - i < HEADER_LEN + CRC_LEN or data[i] != MAGIC_V2 or data[i + 2] > 1:
            return -1
        length = int(data[i + 1])
        msg_id = int(data[i + 7]) | (int(data[i + 8]) << 8) | (int(data[i + 9]) << 16)
        row = -1
        for r in range(ids.shape[0]):
            if ids[r, 0] == msg_id:
                row = r
        end = i + HEADER_LEN + length
        tail = CRC_LEN + (SIGNATURE_LEN if data[i + 2] == 1 else 0)
        if row < 0 or length > ids[row, 2] or end + tail > n or count >= frames.shape[0]:
            return -1
        crc = int(data[end]) | (int(data[end + 1]) << 8)
        if crc != crc_x25(data, i + 1, end, ids[row, 1]):
            return -1
        frames[count, F_START] = i
        frames[count, F_ROW] = row
        frames[count, F_LEN] = length
        frames[count, F_SEQ] = data[i + 4]
        frames[count, F_SYS] = data[i + 5]
        frames[count, F_COMP] = data[i + 6]
        frames[count, F_END] = end + tail
        count += 1
        i = end + tail
    return count if count > 0 else -1
