"""The compiled frame codec against pymavlink, byte for byte, on seeded random messages.

The reference is pymavlink: ``msg.pack(mav)`` for packing and the message's own field
values for parsing. Random values (:func:`random_message`) cover every field
type's extremes, NaN, the infinities, signed zeros and zero tails (the MAVLink 2
truncation); corrupted datagrams must be refused.
"""

from __future__ import annotations

import math
import random
import struct
from typing import Any

import numpy as np
import pytest

from autopilot.mavlink.dialect import load_dialect
from simlink import frame_codec as fc

VEHICLE = load_dialect()
#: the messages of the plant link's frame and of the flight computer's answer and record
FRAME_MESSAGES = (
    "HIL_SENSOR",
    "AOA_SSA",
    "HIL_GPS",
    "HIL_STATE_QUATERNION",
    "ACTUATOR_OUTPUT_STATUS",
    "HIL_ACTUATOR_CONTROLS",
)
COVERED = (*FRAME_MESSAGES, "ATTITUDE", "F16_CONTROLLER_STATUS")
INT_RANGES = {
    "uint8_t": (0, 2**8 - 1),
    "int8_t": (-(2**7), 2**7 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
}
FLOAT32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, FLOAT32_MAX, -FLOAT32_MAX, 1e-45)


def _class(dialect: Any, name: str) -> type:
    return next(c for c in dialect.mavlink_map.values() if c.msgname == name)


def _value(rng: random.Random, ftype: str, zero: bool) -> Any:
    if ftype in ("float", "double"):
        if zero:
            return 0.0
        roll = rng.random()
        if roll < 0.3:
            return rng.choice(SPECIAL_FLOATS)
        return rng.uniform(-1e6, 1e6) if roll < 0.9 else rng.uniform(-1e30, 1e30)
    low, high = INT_RANGES[ftype]
    if zero:
        return 0
    return rng.choice((low, high, 0, rng.randint(low, high), rng.randint(low, high)))


def random_message(cls: type, rng: random.Random, zero: bool = False) -> Any:
    """A message of ``cls`` with random (or all-zero) values; arrays sometimes zero-tailed."""
    wire_length = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    args = []
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        n = wire_length[name]
        if n:
            values = [_value(rng, ftype, zero) for _ in range(n)]
            cut = rng.randint(0, n)  # a zero tail: what the truncation cuts
            args.append(values[:cut] + [0 * values[0]] * (n - cut))
        else:
            args.append(_value(rng, ftype, zero or rng.random() < 0.15))
    return cls(*args)


def _values(cls: type, msg: Any) -> np.ndarray:
    """The message's payload values in wire order, flattened, as float64."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    out: list[float] = []
    for name in cls.ordered_fieldnames:
        v = getattr(msg, name)
        out.extend(float(x) for x in (v[: lengths[name]] if lengths[name] else [v]))
    return np.array(out)


SENDER = np.array([1, 51, 0], dtype=np.int64)


def _table(name: str) -> Any:
    """A codec table of the one message ``name`` (no fields named)."""
    return fc.codec_table(VEHICLE, ((name, ()),))


def _exact(cls: type, msg: Any) -> bool:
    """Whether every value survives float64 (uint64/int64 beyond 2**53 do not)."""
    for name in cls.ordered_fieldnames:
        v = getattr(msg, name)
        for x in v if isinstance(v, list) else [v]:
            if isinstance(x, int) and abs(x) >= 2**53:
                return False
    return True


@pytest.mark.parametrize("name", COVERED)
def test_pack_gives_pymavlink_bytes(name: str) -> None:
    cls = _class(VEHICLE, name)
    table = _table(name)
    rng = random.Random(7)
    mav = VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51)
    out = np.zeros(512, dtype=np.uint8)
    checked = 0
    for k in range(400):
        msg = random_message(cls, rng, zero=k % 50 == 0)
        mav.seq = k % 256
        try:
            want = bytes(msg.pack(mav))
        except (struct.error, OverflowError):
            want = None
        values = _values(cls, msg)
        end = fc.pack_message(out, 3, values, table, 0, k % 256, SENDER)
        if want is None:
            assert end == -1, "struct refuses this message; the compiled pack must too"
            continue
        if not _exact(cls, msg):
            continue
        assert end == 3 + len(want)
        assert bytes(out[3:end]) == want
        checked += 1
    assert checked > 100


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("xacc", 1e39),
        ("xacc", -1e39),
        ("fields_updated", 2**32),
        ("fields_updated", -1),
        ("id", 0.5),
    ],
)
def test_pack_refuses_what_struct_refuses(field: str, value: float) -> None:
    cls = _class(VEHICLE, "HIL_SENSOR")
    msg = random_message(cls, random.Random(1))
    setattr(msg, field, value)
    with pytest.raises((struct.error, OverflowError)):
        msg.pack(VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51))
    out = np.zeros(128, dtype=np.uint8)
    end = fc.pack_message(out, 0, _values(cls, msg), _table("HIL_SENSOR"), 0, 0, SENDER)
    assert end == -1


@pytest.mark.parametrize("name", COVERED)
def test_parse_gives_the_values_pymavlink_reads(name: str) -> None:
    cls = _class(VEHICLE, name)
    lay = fc.layout(cls)
    table = _table(name)
    rng = random.Random(11)
    mav = VEHICLE.MAVLink(None, srcSystem=7, srcComponent=9)
    parser = VEHICLE.MAVLink(None)
    frames = np.zeros((8, fc.N_F), dtype=np.int64)
    got = np.zeros(lay.n_values)
    for k in range(300):
        msg = random_message(cls, rng, zero=k % 40 == 0)
        mav.seq = k % 256
        try:
            data = bytes(msg.pack(mav))
        except (struct.error, OverflowError):
            continue
        ref = parser.parse_char(data)
        buf = np.frombuffer(data, dtype=np.uint8)
        assert fc.scan_datagram(buf, len(data), table, frames) == 1
        assert tuple(frames[0, [fc.F_ROW, fc.F_SEQ, fc.F_SYS, fc.F_COMP]]) == (0, k % 256, 7, 9)
        assert frames[0, fc.F_LEN] == len(data) - fc.HEADER_LEN - fc.CRC_LEN
        assert frames[0, fc.F_END] == len(data)
        ok = fc.unpack_payload(buf, fc.HEADER_LEN, int(frames[0, fc.F_LEN]), table, 0, got)
        want = _values(cls, ref)
        if not _exact(cls, ref):
            continue
        assert ok
        same = (got == want) | (np.isnan(got) & np.isnan(want))
        assert same.all(), f"{name}: values differ at {np.flatnonzero(~same)}"
        # signed zeros keep their sign
        assert (np.signbit(got) == np.signbit(want)).all()


def test_scan_refuses_what_is_not_clean_covered_frames() -> None:
    table = fc.codec_table(VEHICLE, tuple((n, ()) for n in FRAME_MESSAGES))
    mav = VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51)
    rng = random.Random(3)
    group = b"".join(
        bytes(random_message(_class(VEHICLE, n), rng, zero=True).pack(mav))
        for n in ("AOA_SSA", "HIL_STATE_QUATERNION", "HIL_SENSOR")
    )
    frames = np.zeros((8, fc.N_F), dtype=np.int64)

    def scan(data: bytes) -> int:
        return int(fc.scan_datagram(np.frombuffer(data, np.uint8), len(data), table, frames))

    assert scan(group) == 3
    assert scan(group[:-1]) == -1  # a cut frame
    flipped = bytearray(group)
    flipped[12] ^= 0x40  # a payload bit: the checksum fails
    assert scan(bytes(flipped)) == -1
    signed = bytearray(group)
    signed[2] = 1  # the signed flag: 13 signature bytes follow the first frame's checksum
    assert scan(bytes(signed)) == -1  # (they are not there: the checksum was over flag 0)
    flags = bytearray(group)
    flags[2] = 2  # an incompatibility flag MAVLink 2 does not define
    assert scan(bytes(flags)) == -1
    other = bytes(VEHICLE.MAVLink_heartbeat_message(1, 0, 0, 0, 0, 3).pack(mav))
    assert scan(group + other) == -1  # a message not covered
    assert scan(b"") == -1
    assert scan(b"\xfe" + group[1:]) == -1  # MAVLink 1 magic
    small = np.zeros((2, fc.N_F), dtype=np.int64)
    assert fc.scan_datagram(np.frombuffer(group, np.uint8), len(group), table, small) == -1


def test_layout_is_the_class_struct() -> None:
    for name in COVERED:
        cls = _class(VEHICLE, name)
        lay = fc.layout(cls)
        assert lay.size == cls.unpacker.size
        assert lay.n_values == len(cls.unpacker.unpack(bytes(cls.unpacker.size)))
        assert lay.index[cls.ordered_fieldnames[0]] == 0
    with pytest.raises(KeyError, match="NO_SUCH"):
        fc.layouts(VEHICLE, ("HIL_SENSOR", "NO_SUCH"))
    assert math.isfinite(float(fc.layout(_class(VEHICLE, "HIL_SENSOR")).size))


def test_a_uint64_past_2_63_is_read_as_the_positive_value_it_is() -> None:
    # GIVEN HIL_SENSOR frames whose uint64 time_usec is 2**64 - 1, 2**63 and 2**53 + 1
    cls = _class(VEHICLE, "HIL_SENSOR")
    table, lay = _table("HIL_SENSOR"), fc.layout(cls)
    mav = VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51)
    frames = np.zeros((2, fc.N_F), dtype=np.int64)
    got = np.zeros(lay.n_values)
    for t, exact in ((2**64 - 1, False), (2**63, False), (2**53 + 1, False), (2**53 - 1, True)):
        msg = random_message(cls, random.Random(5))
        msg.time_usec = t
        data = bytes(msg.pack(mav))
        buf = np.frombuffer(data, dtype=np.uint8)
        assert fc.scan_datagram(buf, len(data), table, frames) == 1
        # WHEN it is read THEN the value is the nearest float64, never negative, and the
        # read says whether it is exact
        ok = fc.unpack_payload(buf, fc.HEADER_LEN, int(frames[0, fc.F_LEN]), table, 0, got)
        assert ok == exact
        assert got[lay.index["time_usec"]] == float(t)


def test_a_signed_frame_is_scanned_to_the_end_of_its_signature() -> None:
    # GIVEN a frame signed by pymavlink (its checksum covers the signed flag)
    from simlink.signing import enable_signing

    mav = VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51)
    enable_signing(mav, bytes(range(32)), 3, 1.8e9)
    cls = _class(VEHICLE, "HIL_SENSOR")
    data = bytes(random_message(cls, random.Random(2)).pack(mav)) * 2
    frames = np.zeros((4, fc.N_F), dtype=np.int64)
    # WHEN scanned THEN both frames are found, each ending after its 13 signature bytes
    n = fc.scan_datagram(np.frombuffer(data, np.uint8), len(data), _table("HIL_SENSOR"), frames)
    assert n == 2
    assert frames[0, fc.F_END] == len(data) // 2 == frames[1, fc.F_START]
    span = frames[1, fc.F_END] - frames[1, fc.F_START]
    assert span - frames[1, fc.F_LEN] - fc.HEADER_LEN == fc.CRC_LEN + 13


@pytest.mark.parametrize("name", COVERED)
def test_the_values_round_trip_is_the_pack_and_parse(name: str) -> None:
    # GIVEN random messages of every covered type (extremes, NaN, infinities, zero tails)
    cls = _class(VEHICLE, name)
    table = _table(name)
    rng = random.Random(13)
    out = np.zeros(512, dtype=np.uint8)
    frames = np.zeros((2, fc.N_F), dtype=np.int64)
    n = fc.layout(cls).n_values
    compared = 0
    for k in range(300):
        msg = random_message(cls, rng, zero=k % 40 == 0)
        values = _values(cls, msg)
        # WHEN their values make the round trip and, beside it, are packed and parsed
        carried = values.copy()
        ok = fc.round_trip(carried, table, 0)
        end = fc.pack_message(out, 0, values, table, 0, 0, SENDER)
        # THEN the round trip refuses exactly what the pack refuses
        assert ok == (end >= 0)
        if end < 0:
            continue
        assert fc.scan_datagram(out, end, table, frames) == 1
        parsed = np.zeros(n)
        fc.unpack_payload(out, fc.HEADER_LEN, int(frames[0, fc.F_LEN]), table, 0, parsed)
        # AND carries the same values, bit for bit (NaN, signed zeros, float32 rounding)
        same = (carried[:n] == parsed) | (np.isnan(carried[:n]) & np.isnan(parsed))
        assert same.all() and (np.signbit(carried[:n]) == np.signbit(parsed)).all()
        compared += 1
    assert compared > 50  # (a uint64 of 2**53 or more, as random flags often are, refuses)
