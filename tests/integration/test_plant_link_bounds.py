"""Forged plant frames mid-run change nothing: refused at the codec, counted, flown around.

A UDP relay sits between the real plant and the real flight computer and forwards
everything. In the attacked run, once the flight computer has sent its 50th answer, a
separate socket sends the flight computer's plant-side port two valid-CRC ``HIL_SENSOR``
frames as the plant's system id: one stamped ``time_usec`` = 2^62 (which used to make every
real frame "old" and wedge lockstep) and one with ``xacc`` = 1e20 m/s^2 (which used to
crash the controller-status record). The flight computer must refuse both, count them by
field in ``autopilot.json``, and answer every real frame exactly as in the clean run with
the same seed, bit for bit.
"""

from __future__ import annotations

import select
import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock
from sitl_helpers import ACTIVE, LOOPBACK, SitlPair, autopilot_args, plant_args
from sitl_runs import actuator_payloads

from autopilot.mavlink.dialect import load_dialect
from gcs_tools.processes import start_child, stop_children

pytestmark = pytest.mark.integration

ATTACK_AFTER = 50  #: answers before the forged frames go out (0.2 s into the flight)
DURATION_S = 0.8  #: the plant's simulated run, s (200 frames at 250 Hz)
FRAMES = round(DURATION_S * 250)
G = 9.80665


@dataclass
class Relay:
    """Forwards datagrams both ways between a flight computer and a plant, untouched.

    ``on_answer(n, time_us, fc_address)`` is called for the n-th ``HIL_ACTUATOR_CONTROLS``
    after it has been forwarded.
    """

    plant_address: tuple[str, int]
    on_answer: Callable[[int, int, tuple[str, int]], None]
    answers: int = 0
    _stop: threading.Event = field(default_factory=threading.Event)

    def __post_init__(self) -> None:
        self.fc_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.fc_side.bind((LOOPBACK, 0))
        self.plant_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.plant_side.bind((LOOPBACK, 0))
        self._rx = load_dialect().MAVLink(None, srcSystem=250, srcComponent=1)
        self._rx.robust_parsing = True
        self._fc_address: tuple[str, int] | None = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @property
    def address(self) -> tuple[str, int]:
        """Where the flight computer should send its plant traffic."""
        return self.fc_side.getsockname()[:2]

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fc_side, self.plant_side], [], [], 0.1)
            if self.fc_side in ready:
                data, self._fc_address = self.fc_side.recvfrom(65535)
                self.plant_side.sendto(data, self.plant_address)
                for msg in self._rx.parse_buffer(data) or []:
                    if msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                        self.answers += 1
                        self.on_answer(self.answers, int(msg.time_usec), self._fc_address)
            if self.plant_side in ready:
                data, _ = self.plant_side.recvfrom(65535)
                if self._fc_address is not None:
                    self.fc_side.sendto(data, self._fc_address)

    def close(self) -> None:
        """Stop forwarding and close both sockets."""
        self._stop.set()
        self._thread.join(5.0)
        self.fc_side.close()
        self.plant_side.close()


def forged_hil_sensor(time_us: int, xacc_m_s2: float) -> bytes:
    """A valid-CRC ``HIL_SENSOR`` of level flight as the plant's system id (1), IMU only."""
    msg = stock.MAVLink_hil_sensor_message(
        time_usec=time_us,
        xacc=xacc_m_s2,
        yacc=0.0,
        zacc=-G,
        xgyro=0.0,
        ygyro=0.0,
        zgyro=0.0,
        xmag=0.0,
        ymag=0.0,
        zmag=0.0,
        abs_pressure=0.0,
        diff_pressure=0.0,
        pressure_alt=0.0,
        temperature=0.0,
        fields_updated=0b111111,
        id=0,
    )
    return bytes(msg.pack(stock.MAVLink(None, srcSystem=1, srcComponent=51)))


class Attacker:
    """A separate socket that sends the forged frames once, after the n-th answer."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((LOOPBACK, 0))
        self.sent = threading.Event()

    def __call__(self, n: int, time_us: int, fc_address: tuple[str, int]) -> None:
        if n != ATTACK_AFTER:
            return
        self.sock.sendto(forged_hil_sensor(2**62, 0.4), fc_address)
        self.sock.sendto(forged_hil_sensor(time_us + 4000, 1e20), fc_address)
        self.sent.set()

    def close(self) -> None:
        self.sock.close()


def _run(run_dir: Path, on_answer: Callable[[int, int, tuple[str, int]], None]) -> SitlPair:
    """A lockstep plant (seed 1) and flight computer through a relay, flown to the end."""
    run_dir.mkdir(parents=True)
    plant = start_child(
        "plant", plant_args(run_dir, realtime=False, duration_s=DURATION_S, seed=1), run_dir
    )
    assert plant.address is not None
    relay = Relay(plant.address, on_answer)
    try:
        autopilot = start_child(
            "autopilot",
            autopilot_args(run_dir, relay.address, realtime=False, wait_arm=False),
            run_dir,
        )
    except BaseException:
        relay.close()
        stop_children([plant])
        raise
    pair = SitlPair(plant, autopilot, run_dir)
    ACTIVE.append(pair)
    try:
        assert pair.wait_plant_exit() == 0
    finally:
        pair.stop()
        relay.close()
    return pair


def test_forged_far_future_and_1e20_frames_leave_the_actuator_stream_identical(tmp_path):
    # GIVEN the lockstep pair flown cleanly through the relay
    clean = _run(tmp_path / "clean", lambda *_: None)
    # WHEN the same run (same seed) gets a 2^62 us frame and a 1e20 m/s^2 frame mid-flight
    attacker = Attacker()
    try:
        attacked = _run(tmp_path / "attacked", attacker)
    finally:
        attacker.close()
    assert attacker.sent.is_set()
    # THEN every real frame was flown once, and answered exactly as in the clean run
    report = attacked.autopilot_report()
    assert report["frames"] == clean.autopilot_report()["frames"] == FRAMES
    assert actuator_payloads(attacked.run_dir) == actuator_payloads(clean.run_dir)
    # AND the pinned plant link dropped both forged datagrams before decoding anything (the
    # field bounds behind it are fuzzed in tests/autopilot/mavlink/test_field_bounds.py)
    assert report["plant_link"]["wrong_address"] >= 2, report["plant_link"]
    assert report["refused_fields"] == {} == clean.autopilot_report()["refused_fields"]
