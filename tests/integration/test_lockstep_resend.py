"""A lost answer in lockstep: the plant resends, the flight computer answers from its cache.

A UDP relay sits between the real plant and the real flight computer and swallows exactly
one ``HIL_ACTUATOR_CONTROLS``. The plant, left waiting, resends that frame after its
resend timeout; the flight computer must recognise the repeated ``time_usec`` and send the
same answer again instead of flying the frame a second time. Nothing here waits for a
fixed time: the relay reacts to each datagram, the test waits for the plant to end its
run.
"""

from __future__ import annotations

import select
import socket
import threading
from dataclasses import dataclass, field

import pytest
from sitl_helpers import ACTIVE, LOOPBACK, SitlPair, autopilot_args, plant_args

from autopilot.mavlink.dialect import load_dialect
from gcs_tools.processes import start_child, stop_children

pytestmark = pytest.mark.integration

SWALLOW_NTH = 100  #: the answer the relay drops (the 100th, 0.4 s into the flight)
DURATION_S = 0.8  #: the plant's simulated run, s (200 frames at 250 Hz)


@dataclass
class _Answer:
    time_us: int
    controls: tuple[float, ...]


@dataclass
class Relay:
    """Forwards datagrams both ways between a flight computer and a plant, drops one answer.

    The flight computer is pointed at ``fc_side``; the plant sees ``plant_side`` as its
    peer. Every ``HIL_ACTUATOR_CONTROLS`` is parsed on the way through.
    """

    plant_address: tuple[str, int]
    answers: list[_Answer] = field(default_factory=list)  #: forwarded, in order
    swallowed: _Answer | None = None  #: the one dropped
    _stop: threading.Event = field(default_factory=threading.Event)

    def __post_init__(self) -> None:
        self.fc_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.fc_side.bind((LOOPBACK, 0))
        self.plant_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.plant_side.bind((LOOPBACK, 0))
        dialect = load_dialect()
        self._rx = dialect.MAVLink(None, srcSystem=250, srcComponent=1)
        self._rx.robust_parsing = True
        self._fc_address: tuple[str, int] | None = None
        self._seen = 0
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @property
    def address(self) -> tuple[str, int]:
        """Where the flight computer should send its plant traffic."""
        return self.fc_side.getsockname()[:2]

    def _from_fc(self, data: bytes) -> bool:
        """True to forward the datagram."""
        for msg in self._rx.parse_buffer(data) or []:
            if msg.get_type() != "HIL_ACTUATOR_CONTROLS":
                continue
            answer = _Answer(int(msg.time_usec), tuple(msg.controls))
            self._seen += 1
            if self._seen == SWALLOW_NTH:
                self.swallowed = answer
                return False
            self.answers.append(answer)
        return True

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fc_side, self.plant_side], [], [], 0.1)
            if self.fc_side in ready:
                data, self._fc_address = self.fc_side.recvfrom(65535)
                if self._from_fc(data):
                    self.plant_side.sendto(data, self.plant_address)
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


def test_a_lost_answer_is_resent_from_the_cache_not_flown_twice(tmp_path):
    # GIVEN a lockstep plant and flight computer talking through a relay that drops the
    # 100th answer
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    plant = start_child(
        "plant", plant_args(run_dir, realtime=False, duration_s=DURATION_S, seed=1), run_dir
    )
    assert plant.address is not None
    relay = Relay(plant.address)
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
        # WHEN the plant flies its run to the end
        assert pair.wait_plant_exit() == 0
    finally:
        pair.stop()
        relay.close()
    plant_report, fc_report = pair.plant_report(), pair.autopilot_report()
    # THEN the plant had to resend, and every resend was recognised as a repeated frame
    lost = relay.swallowed
    assert lost is not None
    assert plant_report["resends"] >= 1
    assert fc_report["repeated_frames"] == plant_report["resends"]
    # AND each frame was flown once: as many steps as the plant took
    assert fc_report["frames"] == plant_report["frames"] == round(DURATION_S * 250)
    # AND the answer that reached the plant for the lost frame is the cached one
    again = [a for a in relay.answers if a.time_us == lost.time_us]
    assert again and all(a.controls == lost.controls for a in again)
