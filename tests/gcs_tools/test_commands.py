"""Commands, parameters and schedules against a fake flight computer on loopback."""

from __future__ import annotations

import dataclasses
import math
import socket
import threading

import pytest

from gcs_tools import commands
from gcs_tools.link import GcsLink, LinkTimeout, float32
from gcs_tools.scenario import parse_scenario

WAIT_S = 2.0  # generous: only reached when something is broken


@pytest.fixture(scope="module")
def dialect():
    from autopilot.mavlink.dialect import load_dialect

    return load_dialect()


PARAMS = {
    "CTL_K1_AOA": 10.0,
    "CTL_K2_P": 5.0,
    "TSMC_K3_P": 2.0,
    "NTD_GAMMA": 10.0,
    "LIM_ELEV_DEG": 25.0,
}


class FakeVehicle:
    """A loopback stand-in for the flight computer's ground-station side.

    It acks targets inside a 25/10/80 deg envelope ACCEPTED and others DENIED with a
    STATUSTEXT, arming ACCEPTED, anything else UNSUPPORTED; serves PARAM_VALUEs from a dict
    and echoes PARAM_SET (values outside [0, 100] kept, with a STATUSTEXT). Options lose
    every other COMMAND_LONG, lose one PARAM_VALUE of the first list, and surround each
    answer with acks that are not the GCS's.
    """

    def __init__(
        self,
        dialect,
        *,
        drop_every_2nd_command=False,
        lose_param_index=None,
        foreign_acks=False,
        user_1=True,
    ):
        self.d = dialect
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.address = self.sock.getsockname()
        self.tx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.other = dialect.MAVLink(None, srcSystem=2, srcComponent=1)
        self.rx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.rx.robust_parsing = True
        self.params = dict(PARAMS)
        self.drop_every_2nd_command = drop_every_2nd_command
        self.lose_param_index = lose_param_index
        self.foreign_acks = foreign_acks
        self.user_1 = user_1
        self.received = []  # every message, dropped ones included
        self.handled_commands = []  # COMMAND_LONGs that were not dropped
        self._commands_seen = 0
        self._lists_served = 0
        self._peer = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def close(self):
        self._stop.set()
        self._thread.join(WAIT_S)
        self.sock.close()

    def _serve(self):
        while not self._stop.is_set():
            try:
                data, peer = self.sock.recvfrom(65535)
            except TimeoutError:
                continue
            except OSError:
                return
            self._peer = peer
            for msg in self.rx.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    self.received.append(msg)
                    self._handle(msg)

    def send(self, msg, mav=None):
        self.sock.sendto(msg.pack(mav or self.tx), self._peer)

    def _handle(self, msg):
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            self._commands_seen += 1
            if self.drop_every_2nd_command and self._commands_seen % 2 == 1:
                return
            self.handled_commands.append(msg)
            self._command(msg)
        elif kind == "PARAM_REQUEST_LIST":
            self._lists_served += 1
            for i in range(len(self.params)):
                if not (i == self.lose_param_index and self._lists_served == 1):
                    self._param(i)
        elif kind == "PARAM_REQUEST_READ":
            names = list(self.params)
            if msg.param_index >= 0:
                self._param(msg.param_index)
            elif msg.param_id in names:
                self._param(names.index(msg.param_id))
            else:
                self._text(4, f"no parameter {msg.param_id}")
        elif kind == "PARAM_SET" and msg.param_id in self.params:
            if 0.0 <= msg.param_value <= 100.0:
                self.params[msg.param_id] = msg.param_value
            else:
                self._text(4, f"{msg.param_id} out of range")
            self._param(list(self.params).index(msg.param_id))

    def _command(self, msg):
        d = self.d
        if self.foreign_acks:
            self.send(d.MAVLink_command_ack_message(msg.command, d.MAV_RESULT_DENIED), self.other)
            self.send(d.MAVLink_command_ack_message(d.MAV_CMD_DO_SET_MODE, d.MAV_RESULT_DENIED))
        targets = (d.MAV_CMD_F16_ATTITUDE_TARGET,) + ((d.MAV_CMD_USER_1,) if self.user_1 else ())
        if msg.command == d.MAV_CMD_COMPONENT_ARM_DISARM:
            result = d.MAV_RESULT_ACCEPTED
        elif msg.command in targets:
            inside = all(
                abs(v) <= lim
                for v, lim in zip((msg.param1, msg.param2, msg.param3), (25, 10, 80), strict=True)
            )
            result = d.MAV_RESULT_ACCEPTED if inside else d.MAV_RESULT_DENIED
        else:
            result = d.MAV_RESULT_UNSUPPORTED
        self.send(d.MAVLink_command_ack_message(msg.command, result))
        if result == d.MAV_RESULT_DENIED:
            self._text(4, "target refused: |alpha| exceeds the envelope")

    def _param(self, index):
        name = list(self.params)[index]
        self.send(
            self.d.MAVLink_param_value_message(
                name.encode(),
                self.params[name],
                self.d.MAV_PARAM_TYPE_REAL32,
                len(self.params),
                index,
            )
        )

    def _text(self, severity, text):
        self.send(self.d.MAVLink_statustext_message(severity, text.encode()))

    def of_type(self, kind):
        return [m for m in list(self.received) if m.get_type() == kind]


@pytest.fixture
def vehicle_factory(dialect):
    made = []

    def make(**options):
        made.append(FakeVehicle(dialect, **options))
        return made[-1]

    yield make
    for v in made:
        v.close()


def _link(vehicle, dialect):
    return GcsLink(vehicle.address, dialect)


# ----------------------------------------------------------------------------- targets
def test_target_in_envelope_is_accepted_and_carries_degrees_and_time(vehicle_factory, dialect):
    # GIVEN a vehicle
    vehicle = vehicle_factory()
    with _link(vehicle, dialect) as link:
        # WHEN a target is sent for t = 4.5 s
        ack = commands.send_target(link, 5.0, 1.0, 30.0, effective_s=4.5, timeout_s=WAIT_S)
    # THEN it is accepted and the command carried the angles in degrees and the time
    assert ack.accepted and ack.command_name == "MAV_CMD_F16_ATTITUDE_TARGET"
    cmd = vehicle.handled_commands[0]
    assert (cmd.target_system, cmd.target_component) == (1, 1)
    assert (cmd.param1, cmd.param2, cmd.param3, cmd.param4) == (5.0, 1.0, 30.0, 4.5)


def test_target_outside_envelope_is_denied_with_the_reason(vehicle_factory, dialect):
    vehicle = vehicle_factory()
    with _link(vehicle, dialect) as link:
        ack = commands.send_target(link, 40.0, 0.0, 0.0, timeout_s=WAIT_S)
        texts = commands.status_texts(link, WAIT_S)
    assert ack.result_name == "DENIED" and not ack.accepted
    assert "envelope" in texts[0].text and texts[0].severity_name == "WARNING"


def test_user_1_target_and_unsupported_command(vehicle_factory, dialect):
    # GIVEN a vehicle that takes MAV_CMD_USER_1, and one that does not
    with _link(vehicle_factory(), dialect) as link:
        ok = commands.send_target(link, 2.0, 0.0, 0.0, timeout_s=WAIT_S, use_user_1=True)
    with _link(vehicle_factory(user_1=False), dialect) as link:
        no = commands.send_target(link, 2.0, 0.0, 0.0, timeout_s=WAIT_S, use_user_1=True)
    assert ok.accepted and ok.command_name == "MAV_CMD_USER_1"
    assert no.result_name == "UNSUPPORTED"


def test_ack_for_another_command_or_system_is_not_taken_for_ours(vehicle_factory, dialect):
    # GIVEN a vehicle that sends a DENIED ack for another command and one from system 2
    # before each real answer
    vehicle = vehicle_factory(foreign_acks=True)
    with _link(vehicle, dialect) as link:
        # WHEN a target and then arming are sent
        target = commands.send_target(link, 3.0, 0.0, 0.0, timeout_s=WAIT_S)
        armed = commands.arm(link, WAIT_S)
    # THEN each call got its own answer
    assert target.accepted and target.command_name == "MAV_CMD_F16_ATTITUDE_TARGET"
    assert armed.accepted and armed.command_name == "MAV_CMD_COMPONENT_ARM_DISARM"
    assert vehicle.handled_commands[1].param1 == 1.0


def test_lost_commands_are_resent_with_the_next_confirmation(vehicle_factory, dialect):
    # GIVEN a link that loses every other command on the way up
    vehicle = vehicle_factory(drop_every_2nd_command=True)
    with _link(vehicle, dialect) as link:
        # WHEN three targets are sent
        acks = [commands.send_target(link, a, 0.0, 0.0, timeout_s=0.2) for a in (1.0, 2.0, 3.0)]
    # THEN each was resent once and acknowledged
    assert all(a.accepted for a in acks)
    sent = vehicle.of_type("COMMAND_LONG")
    assert [m.confirmation for m in sent] == [0, 1, 0, 1, 0, 1]
    assert [m.param1 for m in vehicle.handled_commands] == [1.0, 2.0, 3.0]


def test_no_answer_raises_link_timeout_after_the_resends(dialect):
    # GIVEN a port where nobody answers
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))
    silent.settimeout(WAIT_S)
    try:
        with GcsLink(silent.getsockname(), dialect) as link:
            # WHEN a target is sent THEN the timeout names the address
            with pytest.raises(LinkTimeout, match=f"127.0.0.1:{silent.getsockname()[1]}"):
                commands.send_target(link, 1.0, 0.0, 0.0, timeout_s=0.05)
            rx = dialect.MAVLink(None)
            got = []
            while len([m for m in got if m.get_type() == "COMMAND_LONG"]) < 4:
                got.extend(rx.parse_buffer(silent.recv(65535)) or [])
    finally:
        silent.close()
    # AND the command went out 1 + RESENDS times
    assert [m.confirmation for m in got if m.get_type() == "COMMAND_LONG"] == [0, 1, 2, 3]
    assert commands.RESENDS == 3


# ----------------------------------------------------------------------------- parameters
def test_fetch_params_recovers_a_lost_value_by_index(vehicle_factory, dialect):
    # GIVEN a vehicle whose first list loses index 2
    vehicle = vehicle_factory(lose_param_index=2)
    with _link(vehicle, dialect) as link:
        # WHEN the table is fetched
        table = commands.fetch_params(link, timeout_s=WAIT_S, idle_s=0.1)
    # THEN it is complete, in index order, and index 2 was asked for by PARAM_REQUEST_READ
    assert list(table) == list(PARAMS)
    assert {n: p.value for n, p in table.items()} == PARAMS
    assert table["TSMC_K3_P"].index == 2 and table["TSMC_K3_P"].count == len(PARAMS)
    reads = vehicle.of_type("PARAM_REQUEST_READ")
    assert [(r.param_index, r.param_id) for r in reads] == [(2, "")]
    assert len(vehicle.of_type("PARAM_REQUEST_LIST")) == 1


def test_get_and_set_param(vehicle_factory, dialect):
    vehicle = vehicle_factory()
    with _link(vehicle, dialect) as link:
        before = commands.get_param(link, "NTD_GAMMA", WAIT_S)
        after = commands.set_param(link, "NTD_GAMMA", 12.3, WAIT_S)
        kept = commands.set_param(link, "NTD_GAMMA", 500.0, WAIT_S)
        texts = commands.status_texts(link)
    assert before.value == 10.0
    assert after.name == "NTD_GAMMA" and after.value == float32(12.3)
    # the vehicle refused 500 and echoed the value it kept, saying why
    assert kept.value == float32(12.3) and "out of range" in texts[0].text
    assert vehicle.of_type("PARAM_SET")[0].param_type == dialect.MAV_PARAM_TYPE_REAL32


def test_get_unknown_param_ends_on_the_vehicles_statustext(vehicle_factory, dialect):
    # GIVEN a vehicle that answers a read of an unknown name with "no parameter NAME"
    with _link(vehicle_factory(), dialect) as link:
        # THEN the read ends as a refusal naming it, and the text is not left in the backlog
        with pytest.raises(commands.UnknownParameterError, match="NOPE"):
            commands.get_param(link, "NOPE", WAIT_S)
        assert not any("NOPE" in t.text for t in commands.status_texts(link))


# ----------------------------------------------------------------------------- schedules
def _scenario(alpha_1=10.0):
    return parse_scenario(
        {
            "name": "t",
            "duration_s": 20.0,
            "trim": {
                "airspeed_m_s": 200.0,
                "altitude_m": 4000.0,
                "plant_loading": "paper",
                "autopilot_loading": "paper",
            },
            "uncertainty": {"coefficient_scaling": False, "moment_disturbance": False},
            "segment": [
                {"start_s": 0.0, "alpha_deg": "trim", "beta_deg": 0.0, "phi_deg": 0.0},
                {"start_s": 1.0, "alpha_deg": alpha_1, "beta_deg": 0.0, "phi_deg": 50.0},
                {"start_s": 10.0, "alpha_deg": -2.0, "beta_deg": "trim", "phi_deg": 0.0},
            ],
        },
        "test",
    )


def test_upload_schedule_sends_time_tagged_targets(vehicle_factory, dialect):
    # GIVEN the paper's schedule and a trim alpha of 2.65 deg
    vehicle = vehicle_factory()
    with _link(vehicle, dialect) as link:
        # WHEN it is uploaded
        acks = commands.upload_schedule(link, _scenario(), math.radians(2.65), timeout_s=WAIT_S)
    # THEN each segment went as a target effective at its start time, trim resolved
    assert len(acks) == 3 and all(a.accepted for a in acks)
    got = [(m.param4, m.param1, m.param2, m.param3) for m in vehicle.handled_commands]
    want = [(0.0, 2.65, 0.0, 0.0), (1.0, 10.0, 0.0, 50.0), (10.0, -2.0, 0.0, 0.0)]
    for g, w in zip(got, want, strict=True):
        assert g == pytest.approx(w, abs=1e-5)


def test_schedule_time_base_shifts_every_target():
    targets = commands.schedule_targets_deg(_scenario(), math.radians(2.0), time_base_s=30.0)
    assert [t[0] for t in targets] == [30.0, 31.0, 40.0]
    assert math.isclose(targets[0][1], 2.0)


def test_upload_stops_at_a_refused_target(vehicle_factory, dialect):
    # GIVEN a schedule whose second target (alpha 40 deg) the vehicle refuses; the scenario
    # loader would refuse it too, so it is built past the loader
    segments = list(_scenario().segments)
    segments[1] = dataclasses.replace(segments[1], alpha_rad=math.radians(40.0))
    scenario = dataclasses.replace(_scenario(), segments=tuple(segments))
    vehicle = vehicle_factory()
    with _link(vehicle, dialect) as link:
        with pytest.raises(commands.CommandRefusedError, match="DENIED"):
            commands.upload_schedule(link, scenario, 0.05, timeout_s=WAIT_S)
    assert len(vehicle.handled_commands) == 2


def test_watch_helpers_pick_time_and_text_from_vehicle_messages(dialect):
    d = dialect
    vehicle_tx = d.MAVLink(None, srcSystem=1, srcComponent=1)
    other_tx = d.MAVLink(None, srcSystem=2, srcComponent=1)
    rx = d.MAVLink(None)

    def received(msg, mav=vehicle_tx):
        return rx.parse_buffer(msg.pack(mav))[0]

    status = d.MAVLink_f16_controller_status_message(1_250_000, 0, 0, *([[0.0] * 3] * 9), 0)
    text = d.MAVLink_statustext_message(2, b"sensor frames stale")
    assert commands.sim_time_s(received(status)) == 1.25
    assert commands.status_text(received(text)) == "CRITICAL: sensor frames stale"
    assert commands.sim_time_s(received(text)) is None
    assert commands.status_text(received(status)) is None
    assert commands.status_text(received(text, other_tx)) is None
