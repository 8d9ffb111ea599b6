"""Cost of MAVLink 2 signing per frame: a HIL_SENSOR signed and verified, beside unsigned.

One HIL_SENSOR with every field set (the frame the plant sends each step) is, per frame:

* packed unsigned (``msg.pack(mav)``) and parsed unsigned (``parse_buffer``), as the links
  do today;
* packed signed (``simlink.signing.enable_signing``; pymavlink adds the 13-byte trailer
  and one SHA-256) with ``advance_timestamp`` before each frame, as a sender would;
* verified (``SignatureVerifier.filter_datagram``: one SHA-256 and the timestamp rules),
  then parsed, as a receiver would.

Each operation is timed over ``--frames`` frames (``perf_counter_ns`` around the loop) and
reported as the median over ``--rounds`` rounds, in µs per frame. One run::

    python benchmarks/signing_cost.py
    python benchmarks/signing_cost.py --frames 20000 --rounds 7
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from simlink.signing import (  # noqa: E402
    SignatureVerifier,
    advance_timestamp,
    enable_signing,
    generate_key,
)


def _hil_sensor(i: int) -> mavlink.MAVLink_hil_sensor_message:
    return mavlink.MAVLink_hil_sensor_message(
        time_usec=4000 * i + 1,
        xacc=0.31,
        yacc=-0.02,
        zacc=-9.79,
        xgyro=0.012,
        ygyro=-0.004,
        zgyro=0.0007,
        xmag=0.21,
        ymag=0.01,
        zmag=0.42,
        abs_pressure=1013.25,
        diff_pressure=24.1,
        pressure_alt=152.3,
        temperature=14.2,
        fields_updated=0x1FFF,
        id=0,
    )


def _time_per_frame_us(run: Callable[[], None], frames: int, rounds: int) -> float:
    run()  # warm-up
    samples = []
    for _ in range(rounds):
        start = time.perf_counter_ns()
        run()
        samples.append((time.perf_counter_ns() - start) / frames / 1e3)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000, help="frames per round")
    parser.add_argument("--rounds", type=int, default=5, help="rounds (median reported)")
    args = parser.parse_args()
    n = args.frames
    key = generate_key()
    msgs = [_hil_sensor(i) for i in range(n)]

    plain_tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=51)
    plain_frames = [bytes(m.pack(plain_tx)) for m in msgs]
    signed_tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=51)
    enable_signing(signed_tx, key, link_id=1, unix_time_s=time.time())
    signed_frames = [bytes(m.pack(signed_tx)) for m in msgs]

    def pack_plain() -> None:
        for m in msgs:
            m.pack(plain_tx)

    def pack_signed() -> None:
        for m in msgs:
            advance_timestamp(signed_tx, time.time())
            m.pack(signed_tx)

    def parse_plain() -> None:
        rx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        for f in plain_frames:
            rx.parse_buffer(f)

    def verify_only() -> None:
        verifier = SignatureVerifier(key, time.time)
        for f in signed_frames:
            verifier.filter_datagram(f)

    def verify_and_parse() -> None:
        verifier = SignatureVerifier(key, time.time)
        rx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        for f in signed_frames:
            rx.parse_buffer(verifier.filter_datagram(f))

    check = SignatureVerifier(key, time.time)
    assert all(check.filter_datagram(f) == f for f in signed_frames), "a signed frame refused"

    rows = [
        ("pack, unsigned", pack_plain),
        ("pack, signed", pack_signed),
        ("parse, unsigned", parse_plain),
        ("verify, signed", verify_only),
        ("verify + parse, signed", verify_and_parse),
    ]
    print(
        f"HIL_SENSOR: {len(plain_frames[0])} bytes unsigned, {len(signed_frames[0])} signed; "
        f"{n} frames x {args.rounds} rounds, median; python {sys.version.split()[0]}"
    )
    cost = {}
    for name, run in rows:
        cost[name] = _time_per_frame_us(run, n, args.rounds)
        print(f"  {name:<24} {cost[name]:7.2f} us/frame")
    print(
        f"signing adds {cost['pack, signed'] - cost['pack, unsigned']:.2f} us per frame sent "
        f"and {cost['verify + parse, signed'] - cost['parse, unsigned']:.2f} us per frame "
        "received"
    )


if __name__ == "__main__":
    main()
