"""The compiled frame codec against pymavlink, byte for byte, on seeded random messages.

The reference is pymavlink: ``msg.pack(mav)`` for packing and the message's own field
values for parsing. Random values (``test_hot_codec.random_message``) cover every field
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
from simlink.hot_codec import HOT_MESSAGES
from tests.simlink.test_hot_codec import _class, random_message

VEHICLE = load_dialect()
COVERED = (*HOT_MESSAGES, "ATTITUDE", "F16_CONTROLLER_STATUS")


def _values(cls: type, msg: Any) -> np.ndarray:
    """The message's payload values in wire order, flattened, as float64."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    out: list[float] = []
    for name in cls.ordered_fieldnames:
        v = getattr(msg, name)
        out.extend(float(x) for x in (v[: lengths[name]] if lengths[name] else [v]))
    return np.array(out)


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
    lay = fc.layout(cls)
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
        end = fc.pack_message(
            out, 3, values, lay.slots, lay.size, lay.msg_id, lay.crc_extra, k % 256, 1, 51
        )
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
    lay = fc.layout(cls)
    msg = random_message(cls, random.Random(1))
    setattr(msg, field, value)
    with pytest.raises((struct.error, OverflowError)):
        msg.pack(VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51))
    out = np.zeros(128, dtype=np.uint8)
    end = fc.pack_message(
        out, 0, _values(cls, msg), lay.slots, lay.size, lay.msg_id, lay.crc_extra, 0, 1, 51
    )
    assert end == -1


@pytest.mark.parametrize("name", COVERED)
def test_parse_gives_the_values_pymavlink_reads(name: str) -> None:
    cls = _class(VEHICLE, name)
    lay = fc.layout(cls)
    ids = fc.id_table([lay])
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
        assert fc.scan_datagram(buf, len(data), ids, frames) == 1
        assert tuple(frames[0, [fc.F_ID, fc.F_SEQ, fc.F_SYS, fc.F_COMP]]) == (
            lay.msg_id,
            k % 256,
            7,
            9,
        )
        assert frames[0, fc.F_LEN] == len(data) - fc.HEADER_LEN - fc.CRC_LEN
        ok = fc.unpack_payload(buf, fc.HEADER_LEN, int(frames[0, fc.F_LEN]), lay.slots, got)
        want = _values(cls, ref)
        if not _exact(cls, ref):
            continue
        assert ok
        same = (got == want) | (np.isnan(got) & np.isnan(want))
        assert same.all(), f"{name}: values differ at {np.flatnonzero(~same)}"
        # signed zeros keep their sign
        assert (np.signbit(got) == np.signbit(want)).all()


def test_scan_refuses_what_is_not_clean_covered_frames() -> None:
    lays = fc.layouts(VEHICLE, HOT_MESSAGES)
    ids = fc.id_table(list(lays.values()))
    mav = VEHICLE.MAVLink(None, srcSystem=1, srcComponent=51)
    rng = random.Random(3)
    group = b"".join(
        bytes(random_message(_class(VEHICLE, n), rng, zero=True).pack(mav))
        for n in ("AOA_SSA", "HIL_STATE_QUATERNION", "HIL_SENSOR")
    )
    frames = np.zeros((8, fc.N_F), dtype=np.int64)

    def scan(data: bytes) -> int:
        return int(fc.scan_datagram(np.frombuffer(data, np.uint8), len(data), ids, frames))

    assert scan(group) == 3
    assert scan(group[:-1]) == -1  # a cut frame
    flipped = bytearray(group)
    flipped[12] ^= 0x40  # a payload bit: the checksum fails
    assert scan(bytes(flipped)) == -1
    signed = bytearray(group)
    signed[2] = 1  # the signed flag
    assert scan(bytes(signed)) == -1
    other = bytes(VEHICLE.MAVLink_heartbeat_message(1, 0, 0, 0, 0, 3).pack(mav))
    assert scan(group + other) == -1  # a message not covered
    assert scan(b"") == -1
    assert scan(b"\xfe" + group[1:]) == -1  # MAVLink 1 magic
    small = np.zeros((2, fc.N_F), dtype=np.int64)
    assert fc.scan_datagram(np.frombuffer(group, np.uint8), len(group), ids, small) == -1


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
