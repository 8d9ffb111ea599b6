"""Nobody but the pair and its ground station flies the aircraft: attacks from a local process.

Each attack runs from its own socket on loopback against a lockstep pair started as
``f16-sitl run`` starts it (the plant pinned to the flight computer's plant-link address,
the ground-station link signed with a key made for the run), flying a short schedule
uploaded before arming. The attacked run must give the same actuator stream, bit for bit,
as the clean run with the same seed, and the counters must show what was refused.

Nothing here waits for a fixed time: the attacker sends between polls of the ground-station
link, and the test waits for the plant to end its run.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import pytest
from sitl_helpers import (
    ACTIVE,
    LINK_TIMEOUT_S,
    LOOPBACK,
    RawPeer,
    SitlPair,
    autopilot_args,
    from_vehicle,
    plant_args,
)
from sitl_runs import SHORT_SCENARIO, actuator_payloads

from gcs_tools import commands
from gcs_tools.link import GcsLink, decode_statustext
from gcs_tools.processes import start_child, stop_children
from gcs_tools.scenario import load_scenario
from gcs_tools.sitl_run import _free_udp_port
from simlink.signing import MAX_TIMESTAMP, generate_key, write_key

pytestmark = pytest.mark.integration

SEED = 1
TRIM_ALPHA_RAD = math.radians(2.6)  #: the "trim" targets of the schedule (same in every run)
FRAME_US = 4000
HOSTILE_CONTROLS = [-1.0, 1.0, 0.0, 0.0]  #: full down elevator, full aileron, idle
Attack = Callable[[SitlPair, int], None]  #: one round of an attack: (pair, round number)


def _launch(
    run_dir: Path,
    *,
    sign_plant: bool = False,
    before_fc: Attack | None = None,
    sign_gcs: bool = True,
):
    """A lockstep pair as the launcher starts it: explicit plant pin, GCS link signed (or not)."""
    run_dir.mkdir(parents=True)
    gcs_key = run_dir / "gcs.key" if sign_gcs else None
    if gcs_key is not None:
        write_key(gcs_key, generate_key())
    plant_key = run_dir / "plant.key" if sign_plant else None
    if plant_key is not None:
        write_key(plant_key, generate_key())
    fc_port = _free_udp_port()
    p_args = plant_args(run_dir, realtime=False, duration_s=3.0, seed=SEED)
    p_args += ["--autopilot", f"{LOOPBACK}:{fc_port}"]
    if plant_key is not None:
        p_args += ["--signing-key", str(plant_key)]
    plant = start_child("plant", p_args, run_dir)
    pair = SitlPair(plant, plant, run_dir, key_file=gcs_key)
    try:
        if before_fc is not None:
            before_fc(pair, -1)  # the handshake race: the attacker speaks first
        assert plant.address is not None
        a_args = autopilot_args(
            run_dir, plant.address, realtime=False, wait_arm=True, key_file=gcs_key
        )
        a_args += ["--plant-local-port", str(fc_port)]
        if plant_key is not None:
            a_args += ["--plant-signing-key", str(plant_key)]
        pair.autopilot = start_child("autopilot", a_args, run_dir)
    except BaseException:
        stop_children([plant])
        raise
    ACTIVE.append(pair)
    return pair


def _fly(
    run_dir: Path,
    *,
    attack: Attack | None = None,
    before_schedule: Attack | None = None,
    sign_plant: bool = False,
    before_fc: Attack | None = None,
    sign_gcs: bool = True,
) -> SitlPair:
    """Fly the short schedule to the end, attacking between polls; return the stopped pair."""
    pair = _launch(run_dir, sign_plant=sign_plant, before_fc=before_fc, sign_gcs=sign_gcs)
    try:
        pair.link = GcsLink(
            pair.gcs_address, log_path=run_dir / "gcs.tlog", signing_key=pair.signing_key
        )
        pair.link.wait_for("HEARTBEAT", LINK_TIMEOUT_S, from_vehicle)
        if before_schedule is not None:
            before_schedule(pair, 0)
        scenario_file = run_dir / "short.toml"
        scenario_file.write_text(SHORT_SCENARIO)
        commands.upload_schedule(pair.link, load_scenario(scenario_file), TRIM_ALPHA_RAD)
        ack = commands.arm(pair.link)
        assert ack.accepted, ack
        rounds = 0
        while pair.plant.alive():
            if attack is not None:
                attack(pair, rounds)
            rounds += 1
            pair.link.poll(0.02)
        assert pair.plant.process.returncode == 0, pair.plant.stderr_tail()
        assert rounds > 0
    finally:
        pair.stop()
    return pair


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> dict[int, bytes]:
    """The actuator stream of the clean run (seed 1)."""
    run_dir = tmp_path_factory.mktemp("clean") / "run"
    pair = _fly(run_dir)
    stream = actuator_payloads(run_dir)
    assert len(stream) == 750
    report = pair.plant_report()
    assert report["link"]["wrong_address"] == 0 and report["invalid_commands"] == 0
    return stream


# ---------------------------------------------------------------- (a) the plant link
class _PlantAttacker:
    """Claims to be the flight computer (system 1, component 1) to the plant, and the plant
    (system 1, component 51) to the flight computer; answers every frame of the run with
    hostile controls, and sends a far-future HIL_SENSOR."""

    def __init__(self) -> None:
        self.peer = RawPeer((LOOPBACK, 0), system_id=1, component_id=1)
        self.as_plant = RawPeer((LOOPBACK, 0), system_id=1, component_id=51)
        d = self.peer.dialect
        self.heartbeat = d.MAVLink_heartbeat_message(
            d.MAV_TYPE_FIXED_WING, d.MAV_AUTOPILOT_GENERIC, 0, 0, d.MAV_STATE_ACTIVE, 3
        )
        self.wedge = d.MAVLink_hil_sensor_message(2**62, *([0.0] * 13), 0x1FFF)
        self.sent = 0  #: frames sent to the plant
        self.datagrams = 0  #: datagrams sent to the plant

    def controls(self, time_us: int):
        d = self.peer.dialect
        values = HOSTILE_CONTROLS + [0.0] * 12
        return d.MAVLink_hil_actuator_controls_message(time_us, values, 0, 0)

    def handshake(self, pair: SitlPair, _round: int) -> None:
        self.peer.sock.sendto(self.peer.pack(self.heartbeat), pair.plant_address)
        self.sent += 1
        self.datagrams += 1

    def __call__(self, pair: SitlPair, round_: int) -> None:
        plant = pair.plant_address
        if round_ == 0:
            self.handshake(pair, round_)
            fc = (LOOPBACK, pair.autopilot_plant_port)
            self.as_plant.sock.sendto(self.as_plant.pack(self.wedge), fc)
        # Every frame of the 3 s run, 75 answers per round, over and over.
        first = (round_ * 75) % 750
        datagram = b"".join(
            self.peer.pack(self.controls((first + k) * FRAME_US)) for k in range(75)
        )
        self.peer.sock.sendto(datagram, plant)
        self.sent += 75
        self.datagrams += 1

    def close(self) -> None:
        self.peer.close()
        self.as_plant.close()


@pytest.mark.parametrize("sign_plant", [False, True], ids=["pinned", "pinned-and-signed"])
def test_a_foreign_process_cannot_fly_the_plant(clean, tmp_path, sign_plant):
    # GIVEN an attacker that says HEARTBEAT as system 1 before the flight computer starts,
    # then answers every frame with full elevator and aileron, and sends the flight
    # computer a HIL_SENSOR from 2^62 us
    attacker = _PlantAttacker()
    try:
        # WHEN the pair flies through it
        pair = _fly(
            tmp_path / "run", attack=attacker, before_fc=attacker.handshake, sign_plant=sign_plant
        )
    finally:
        attacker.close()
    # THEN the flight computer's answers are the clean run's, bit for bit
    assert actuator_payloads(pair.run_dir) == clean
    # AND the plant refused every hostile datagram it read by its address, unparsed (those
    # sent after its last read were never counted), the flight computer the wedge
    plant_link = pair.plant_report()["link"]
    fc_link = pair.autopilot_report()["plant_link"]
    refused = plant_link["wrong_address"]
    assert 10 < refused <= attacker.datagrams, (plant_link, attacker.datagrams)
    # the forged HIL_SENSOR, and the plant's liveness probes if the machine stalled the
    # flight computer for more than a second (they come from another port)
    assert fc_link["wrong_address"] >= 1, fc_link
    if sign_plant:
        assert plant_link["signing"]["bad_signature"] == plant_link["signing"]["unsigned"] == 0
    assert pair.plant_report()["invalid_commands"] == 0
    assert pair.autopilot_report()["frames"] == 750


# ---------------------------------------------------------------- (b) the ground-station link
class _GcsAttacker:
    """Unsigned target, gain and disarm; a MAVLink 1 command; a randomly signed command."""

    def __init__(self, gcs_address: tuple[str, int]) -> None:
        self.peer = RawPeer(gcs_address)
        self.stranger = RawPeer(gcs_address, key=generate_key())
        d = self.peer.dialect
        self.target = d.MAVLink_command_long_message(
            1, 1, d.MAV_CMD_USER_1, 0, 12.0, 5.0, 60.0, 0.0, 0.0, 0.0, 0.0
        )
        self.gain = d.MAVLink_param_set_message(1, 1, b"CTL_K1_AOA", 1.5, d.MAV_PARAM_TYPE_REAL32)
        self.disarm = d.MAVLink_command_long_message(
            1, 1, d.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        )
        self.rounds = 0

    def __call__(self, pair: SitlPair, round_: int) -> None:
        if round_ % 5:
            return
        self.rounds += 1
        for msg in (self.target, self.gain, self.disarm):
            self.peer.send(msg)
        self.peer.sock.sendto(
            bytes(self.target.pack(self.peer.tx, force_mavlink1=True)), self.peer.address
        )
        self.stranger.send(self.disarm)

    def close(self) -> None:
        self.peer.close()
        self.stranger.close()


def test_unsigned_mavlink1_and_badly_signed_commands_are_refused(clean, tmp_path):
    # GIVEN a local process sending, unsigned, a target, CTL_K1_AOA = 1.5 and a disarm,
    # a MAVLink 1 target and a disarm signed with a random key, all through the flight
    attacker: _GcsAttacker | None = None

    def attack(pair: SitlPair, round_: int) -> None:
        nonlocal attacker
        if attacker is None:
            attacker = _GcsAttacker(pair.gcs_address)
        attacker(pair, round_)

    try:
        # WHEN the pair flies
        pair = _fly(tmp_path / "run", attack=attack)
        assert attacker is not None
        # THEN the attacker got no answer but the notice that the link is signed
        replies = attacker.peer.receive(0.0) + attacker.stranger.receive(0.0)
    finally:
        if attacker is not None:
            attacker.close()
    assert not [m for m in replies if m.get_type() in ("COMMAND_ACK", "PARAM_VALUE")]
    notices = [decode_statustext(m).text for m in replies if m.get_type() == "STATUSTEXT"]
    assert notices and set(notices) == {"signed link: unsigned frames refused"}
    # AND the run is the clean one, bit for bit
    assert actuator_payloads(pair.run_dir) == clean
    # AND every refused frame is counted by reason
    signing = pair.autopilot_report()["gcs_link"]["signing"]
    n = attacker.rounds
    assert signing["unsigned"] == 3 * n, signing
    assert signing["mavlink1"] == n, signing
    assert signing["bad_signature"] == n, signing
    assert signing["accepted"] > 0 and signing["future"] == signing["replayed"] == 0


# ---------------------------------------------------------------- (c) the far-future lockout
def test_a_forged_far_future_frame_does_not_lock_out_the_ground_station(clean, tmp_path):
    # GIVEN a frame forged as the launcher's ground station (system 255, component 190,
    # link 0) with the largest timestamp and a made-up signature, sent before the schedule
    forged_count = 0

    def forge(pair: SitlPair, _round: int) -> None:
        nonlocal forged_count
        forger = RawPeer(pair.gcs_address, key=generate_key())  # not the link's key
        try:
            forger.tx.signing.timestamp = MAX_TIMESTAMP - 100
            d = forger.dialect
            hb = d.MAVLink_heartbeat_message(d.MAV_TYPE_GCS, d.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3)
            frame = forger.pack(hb)
            assert int.from_bytes(frame[-12:-6], "little") == MAX_TIMESTAMP - 100
            assert (frame[5], frame[6], frame[-13]) == (255, 190, 0)  # the launcher's stream
            forger.sock.sendto(frame, pair.gcs_address)
            forged_count += 1
        finally:
            forger.close()

    # WHEN the launcher's ground station then uploads the schedule and arms (signed)
    pair = _fly(tmp_path / "run", before_schedule=forge)
    # THEN every command was still accepted (the run flew) and it is the clean run
    assert forged_count == 1
    assert actuator_payloads(pair.run_dir) == clean
    signing = pair.autopilot_report()["gcs_link"]["signing"]
    assert signing["bad_signature"] == 1 and signing["replayed"] == 0, signing


# ---------------------------------------------------------------- (d) out-of-range commands
def test_the_plant_refuses_an_out_of_range_command_and_waits_for_a_good_one(tmp_path):
    # GIVEN a lockstep plant of 5 frames pinned to a socket of ours, which plays the
    # flight computer
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    fc = RawPeer((LOOPBACK, 0), system_id=1, component_id=1)
    args = plant_args(run_dir, realtime=False, duration_s=0.02, seed=SEED)
    args += ["--autopilot", f"{LOOPBACK}:{fc.sock.getsockname()[1]}"]
    plant = start_child("plant", args, run_dir)
    try:
        assert plant.address is not None
        fc.address = plant.address
        d = fc.dialect

        def answer(time_us: int, controls: list[float]) -> None:
            fc.send(d.MAVLink_hil_actuator_controls_message(time_us, controls + [0.0] * 12, 0, 0))

        def next_frame(msg) -> bool:
            return msg.get_type() == "HIL_SENSOR"

        fc.send(d.MAVLink_heartbeat_message(1, 8, 0, 0, 4, 3))
        assert fc.wait(next_frame).time_usec == 0
        # WHEN it is answered with elevator 1e30, then throttle -3.4e38
        answer(0, [1e30, 0.0, 0.0, 0.5])
        again = fc.wait(next_frame)
        answer(0, [0.0, 0.0, 0.0, -3.4e38])
        third = fc.wait(next_frame)
        # THEN it did not advance: it resent the same frame, as for a lost answer
        assert again.time_usec == third.time_usec == 0
        # AND a good answer moves it on, to the end of its run
        answer(0, [0.0, 0.0, 0.0, 0.5])
        for k in range(1, 5):
            assert fc.wait(lambda m, t=k * FRAME_US: next_frame(m) and m.time_usec == t)
            answer(k * FRAME_US, [0.0, 0.0, 0.0, 0.5])
        assert plant.process.wait(LINK_TIMEOUT_S) == 0
    finally:
        fc.close()
        stop_children([plant])
    # AND plant.json names what it refused
    report = json.loads((run_dir / "plant.json").read_text())
    assert report["invalid_commands"] == 2
    assert report["refused_controls"] == {"elevator": 1, "aileron": 0, "rudder": 0, "throttle": 1}
    assert report["frames"] == 5 and report["end_time_us"] == 5 * FRAME_US
    assert report["resends"] >= 2
