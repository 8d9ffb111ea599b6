"""The f16-gcs command line against a fake flight computer on loopback: output and exit codes."""

from __future__ import annotations

import math
import socket
import threading

import pytest

from gcs_tools.gcs import main

WAIT_S = 2.0  # generous: only reached when something is broken
SIM_STEP_US = 200_000  # simulated time the fake advances per tick while armed


@pytest.fixture(scope="module")
def dialect():
    from autopilot.mavlink.dialect import load_dialect

    return load_dialect()


class FakeVehicle:
    """A loopback stand-in for the flight computer's ground-station side.

    Acks targets inside a 25/10/80 deg envelope ACCEPTED, others DENIED with a STATUSTEXT,
    arming ACCEPTED (with a STATUSTEXT "armed"); serves PARAM_VALUEs from a dict and echoes
    PARAM_SET (values outside [0, 100] kept, with a STATUSTEXT). Once it knows its ground
    station it sends a HEARTBEAT on every tick, and while armed it also advances its
    simulated time by SIM_STEP_US per tick and sends AOA_SSA, ATTITUDE and the controller
    status (after a STATUSTEXT "controller engaged" on the first), as the flight computer
    does in a lockstep run.
    """

    def __init__(self, dialect, *, armed=False, start_us=0, alpha_deg=3.0):
        self.d = dialect
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.02)
        self.port = self.sock.getsockname()[1]
        self.tx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.rx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.rx.robust_parsing = True
        self.params = {"CTL_K1_AOA": 10.0, "NTD_GAMMA": 10.0, "LIM_ELEV_DEG": 25.0}
        self.armed, self.time_us, self.alpha_deg = armed, start_us, alpha_deg
        self.commands = []  # (command id, param1..4) in arrival order
        self._peer = None
        self._engaged = False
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
                data, self._peer = self.sock.recvfrom(65535)
            except TimeoutError:
                self._tick()
                continue
            except OSError:
                return
            for msg in self.rx.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    self._handle(msg)

    def send(self, msg):
        self.sock.sendto(msg.pack(self.tx), self._peer)

    def _tick(self):
        if self._peer is None:
            return
        d = self.d
        self.send(
            d.MAVLink_heartbeat_message(
                d.MAV_TYPE_FIXED_WING,
                d.MAV_AUTOPILOT_GENERIC,
                d.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0,
                0,
                d.MAV_STATE_ACTIVE,
                3,
            )
        )
        if not self.armed:
            return
        if not self._engaged:
            self._engaged = True
            self._text(6, "controller engaged")
        self.time_us += SIM_STEP_US
        a = math.radians(self.alpha_deg)
        self.send(
            d.MAVLink_attitude_message(
                self.time_us // 1000, math.radians(20.0), 0.05, 0.0, 0.0, 0.0, 0.0
            )
        )
        self.send(d.MAVLink_aoa_ssa_message(self.time_us, self.alpha_deg, 0.0))
        self.send(
            d.MAVLink_f16_controller_status_message(
                self.time_us,
                0,
                0,
                [a, 0.0, 0.0],
                [a, 0.0, 0.0],
                [0.0] * 3,
                [0.0] * 3,
                [0.0] * 3,
                [0.0] * 3,
                [0.0] * 3,
                [0.0] * 3,
                [math.radians(-3.0), 0.0, 0.0],
                0,
            )
        )

    def _handle(self, msg):
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            self.commands.append((msg.command, msg.param1, msg.param2, msg.param3, msg.param4))
            self._command(msg)
        elif kind == "PARAM_REQUEST_LIST":
            for i in range(len(self.params)):
                self._param(i)
        elif kind == "PARAM_REQUEST_READ":
            if msg.param_id in self.params:
                self._param(list(self.params).index(msg.param_id))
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
        if msg.command == d.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = msg.param1 == 1.0
            self.send(d.MAVLink_command_ack_message(msg.command, d.MAV_RESULT_ACCEPTED))
            self._text(6, "armed" if self.armed else "disarmed")
        elif msg.command in (d.MAV_CMD_F16_ATTITUDE_TARGET, d.MAV_CMD_USER_1):
            inside = all(
                abs(v) <= lim
                for v, lim in zip((msg.param1, msg.param2, msg.param3), (25, 10, 80), strict=True)
            )
            result = d.MAV_RESULT_ACCEPTED if inside else d.MAV_RESULT_DENIED
            self.send(d.MAVLink_command_ack_message(msg.command, result))
            if not inside:
                self._text(4, "target refused: |alpha| 40.0 deg exceeds the envelope")
        else:
            self.send(d.MAVLink_command_ack_message(msg.command, d.MAV_RESULT_UNSUPPORTED))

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

    def targets(self):
        d = self.d
        return [
            c[1:]
            for c in self.commands
            if c[0] in (d.MAV_CMD_F16_ATTITUDE_TARGET, d.MAV_CMD_USER_1)
        ]


@pytest.fixture
def vehicle_factory(dialect):
    made = []

    def make(**options):
        made.append(FakeVehicle(dialect, **options))
        return made[-1]

    yield make
    for v in made:
        v.close()


@pytest.fixture
def silent_port():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    yield sock.getsockname()[1]
    sock.close()


def _at(vehicle, timeout_s=WAIT_S):
    return ["--port", str(vehicle.port), "--timeout-s", str(timeout_s)]


# ----------------------------------------------------------------------------- command
def test_command_accepted_exits_0(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    code = main(
        [
            "command",
            "--alpha-deg",
            "5",
            "--beta-deg",
            "0",
            "--phi-deg",
            "30",
            "--at-s",
            "2.5",
            *_at(vehicle),
        ]
    )
    assert code == 0
    assert "MAV_CMD_F16_ATTITUDE_TARGET: ACCEPTED" in capsys.readouterr().out
    assert vehicle.commands == [(vehicle.d.MAV_CMD_F16_ATTITUDE_TARGET, 5.0, 0.0, 30.0, 2.5)]


def test_command_as_user_1(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    code = main(
        [
            "command",
            "--alpha-deg",
            "5",
            "--beta-deg",
            "0",
            "--phi-deg",
            "0",
            "--user-1",
            *_at(vehicle),
        ]
    )
    assert code == 0 and "MAV_CMD_USER_1: ACCEPTED" in capsys.readouterr().out


def test_command_denied_exits_1_and_prints_the_reason(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    code = main(
        ["command", "--alpha-deg", "40", "--beta-deg", "0", "--phi-deg", "0", *_at(vehicle)]
    )
    out = capsys.readouterr().out
    assert code == 1
    assert "DENIED" in out and "vehicle WARNING: target refused" in out


def test_command_without_answer_exits_2_naming_the_address(silent_port, capsys):
    code = main(
        [
            "command",
            "--alpha-deg",
            "5",
            "--beta-deg",
            "0",
            "--phi-deg",
            "0",
            "--port",
            str(silent_port),
            "--timeout-s",
            "0.05",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert f"127.0.0.1:{silent_port}" in err and "COMMAND_ACK" in err
    assert "Traceback" not in err


# ----------------------------------------------------------------------------- param
def test_param_list_get_set(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    assert main(["param", "list", *_at(vehicle)]) == 0
    out = capsys.readouterr().out
    assert "CTL_K1_AOA" in out and "LIM_ELEV_DEG" in out and "3 parameters" in out
    assert main(["param", "set", "NTD_GAMMA", "12.5", *_at(vehicle)]) == 0
    assert "NTD_GAMMA = 12.5" in capsys.readouterr().out
    assert main(["param", "get", "NTD_GAMMA", *_at(vehicle)]) == 0
    assert "NTD_GAMMA = 12.5" in capsys.readouterr().out


def test_param_set_refused_exits_1(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    assert main(["param", "set", "NTD_GAMMA", "500", *_at(vehicle)]) == 1
    out = capsys.readouterr().out
    assert "refused: NTD_GAMMA stays 10" in out and "out of range" in out


def test_param_get_unknown_exits_1_refused_with_the_name(vehicle_factory, capsys):
    vehicle = vehicle_factory()
    assert main(["param", "get", "NOPE", *_at(vehicle, 1.0)]) == 1
    err = capsys.readouterr().err
    assert "refused" in err and "no parameter NOPE" in err


# ----------------------------------------------------------------------------- scenario
SCENARIO = """
name = "short"
duration_s = 2.0
[trim]
airspeed_m_s = 200.0
altitude_m = 4000.0
plant_loading = "paper"
autopilot_loading = "paper"
[uncertainty]
coefficient_scaling = false
moment_disturbance = false
[[segment]]
start_s = 0.0
alpha_deg = "trim"
beta_deg = 0.0
phi_deg = 0.0
[[segment]]
start_s = 0.5
alpha_deg = 5.0
beta_deg = 0.0
phi_deg = 20.0
[[segment]]
start_s = 1.0
alpha_deg = -2.0
beta_deg = 0.0
phi_deg = 0.0
"""


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(SCENARIO)
    return str(path)


def test_scenario_uploads_then_arms_and_flies_to_the_end(vehicle_factory, scenario_file, capsys):
    # GIVEN a vehicle waiting to be armed (lockstep) and a trim alpha on the command line
    vehicle = vehicle_factory(armed=False)
    # WHEN the scenario is flown
    code = main(["scenario", scenario_file, "--trim-alpha-deg", "2.65", *_at(vehicle)])
    out = capsys.readouterr().out
    # THEN the targets went up time-tagged from t = 0, then the arm command, and the run
    # ended once the simulated time passed the duration
    assert code == 0, out
    got = vehicle.targets()
    want = [(2.65, 0.0, 0.0, 0.0), (5.0, 0.0, 20.0, 0.5), (-2.0, 0.0, 0.0, 1.0)]
    for g, w in zip(got, want, strict=True):
        assert g == pytest.approx(w, abs=1e-5)
    assert vehicle.commands[-1][0] == vehicle.d.MAV_CMD_COMPONENT_ARM_DISARM
    assert vehicle.time_us >= 2_000_000
    assert "3 targets accepted" in out and "vehicle INFO: armed" in out
    assert "scenario done" in out


def test_scenario_on_a_flying_vehicle_takes_its_alpha_and_time(
    vehicle_factory, scenario_file, capsys
):
    # GIVEN a vehicle already flying at t = 10 s and alpha 3 deg
    vehicle = vehicle_factory(armed=True, start_us=10_000_000, alpha_deg=3.0)
    # WHEN the scenario is flown without a trim alpha
    code = main(["scenario", scenario_file, *_at(vehicle)])
    out = capsys.readouterr().out
    # THEN "trim" is the vehicle's alpha and the schedule starts at its current time
    assert code == 0, out
    got = vehicle.targets()
    assert got[0][0] == pytest.approx(3.0, abs=1e-5)
    base = got[0][3]
    assert base >= 10.0
    assert [t[3] - base for t in got] == pytest.approx([0.0, 0.5, 1.0], abs=1e-4)
    assert "trim alpha 3.000 deg" in out
    assert not [c for c in vehicle.commands if c[0] == vehicle.d.MAV_CMD_COMPONENT_ARM_DISARM]


def test_scenario_bad_file_exits_1(tmp_path, capsys):
    missing = tmp_path / "missing.toml"
    assert main(["scenario", str(missing)]) == 1
    assert capsys.readouterr().err == f"f16-gcs: {missing}: no such config file\n"


def test_scenario_without_vehicle_exits_2(silent_port, scenario_file, capsys):
    assert main(["scenario", scenario_file, "--port", str(silent_port), "--timeout-s", "0.1"]) == 2
    assert f"HEARTBEAT from 127.0.0.1:{silent_port}" in capsys.readouterr().err


# ----------------------------------------------------------------------------- monitor
def test_monitor_once_prints_one_telemetry_line(vehicle_factory, capsys):
    vehicle = vehicle_factory(armed=True, alpha_deg=4.0)
    assert main(["monitor", "--once", *_at(vehicle)]) == 0
    out = capsys.readouterr().out
    assert "aoa   4.00" in out and "phi  20.00" in out and "NORMAL" in out
    assert "elev/ail/rud -3.0/0.0/0.0 deg" in out


def test_monitor_prints_statustexts_as_they_come(vehicle_factory, tmp_path, capsys):
    # GIVEN a flying vehicle, and a tlog to record to
    vehicle = vehicle_factory(armed=True)
    log = tmp_path / "monitor.tlog"
    # WHEN the monitor runs for a moment (the vehicle says "controller engaged" once)
    code = main(["monitor", "--duration-s", "0.3", "--tlog", str(log), *_at(vehicle)])
    out = capsys.readouterr().out
    # THEN telemetry lines and the vehicle's text were shown and the link was recorded
    assert code == 0
    assert "vehicle INFO: controller engaged" in out
    assert "aoa" in out and "NORMAL" in out
    assert log.stat().st_size > 0


def test_monitor_without_vehicle_exits_2(silent_port, capsys):
    assert main(["monitor", "--once", "--port", str(silent_port), "--timeout-s", "0.05"]) == 2
    assert f"127.0.0.1:{silent_port}" in capsys.readouterr().err
