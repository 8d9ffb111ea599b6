"""The stock SDK, MAVSDK-Python, against the real pair: what a stock client expects works.

MAVSDK (``mavsdk`` on PyPI, its C++ core in the wheel) connects to the flight computer's
ground-station port on loopback (``udpout``; the link ``--insecure``, as the README says
for a client without signing), finds the autopilot, and reads from the standard messages:
position and home (``GLOBAL_POSITION_INT``, ``HOME_POSITION``: about 4000 m MSL, where the
flight starts), in air (``EXTENDED_SYS_STATE``), armed, attitude, the version
(``AUTOPILOT_VERSION``, asked with ``MAV_CMD_REQUEST_MESSAGE``); gets and sets a parameter;
disarms and arms; and flies a target sent as a documented ``MAV_CMD_USER_1`` through its
``MavlinkDirect`` plugin, seen back as the roll it reaches. Every wait is on a callback's
event, with a deadline that is only hit on failure.
"""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path

import pytest
from sitl_helpers import LINK_TIMEOUT_S, launch_pair

from autopilot.config import load_autopilot_config

pytestmark = pytest.mark.integration

mavsdk = pytest.importorskip("mavsdk", reason="MAVSDK is not installed (pip install -e '.[test]')")
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.info import Info  # noqa: E402
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage  # noqa: E402
from mavsdk.plugins.param import Param  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402

START_ALTITUDE_M = 4000.0  #: the pair's trim altitude (sitl_helpers: the paper's trim)
MAV_CMD_USER_1 = 31010  #: common.xml; the vehicle's alpha/beta/phi target (README)
TARGET_PHI_DEG = 20.0


class Latest:
    """The newest value of each telemetry stream, and an event per stream for the first."""

    def __init__(self) -> None:
        self.values: dict[str, object] = {}
        self.events: dict[str, threading.Event] = {}

    def watch(self, telemetry: Telemetry, name: str) -> None:
        self.events[name] = threading.Event()

        def on_value(value: object, *_: object) -> None:
            self.values[name] = value
            self.events[name].set()

        getattr(telemetry, f"subscribe_{name}")(on_value)

    def first(self, name: str) -> object:
        assert self.events[name].wait(LINK_TIMEOUT_S), f"no {name} from the vehicle"
        return self.values[name]

    def until(self, name: str, ok, what: str) -> object:
        deadline = time.monotonic() + LINK_TIMEOUT_S
        while not ok(value := self.first(name)):
            self.events[name].clear()
            assert time.monotonic() < deadline, f"{what}: last {name} {value}"
            self.events[name].wait(max(deadline - time.monotonic(), 0.0))
        return value


def test_mavsdk_connects_reads_telemetry_sets_a_parameter_arms_and_flies_a_target(
    tmp_path: Path,
):
    pair = launch_pair(tmp_path / "run", link=False, signed=False)
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(
        mavsdk.ComponentType.GROUND_STATION
    ))  # fmt: skip
    try:
        host, port = pair.gcs_address
        sdk.add_any_connection(f"udpout://{host}:{port}")
        system = sdk.first_autopilot(LINK_TIMEOUT_S)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry, latest = Telemetry(system), Latest()
        for name in ("position", "home", "in_air", "armed", "attitude_euler"):
            latest.watch(telemetry, name)
        # position and home from the standard messages, where the flight is
        position = latest.first("position")
        assert abs(position.absolute_altitude_m - START_ALTITUDE_M) < 100.0, position
        assert abs(position.latitude_deg) < 0.1 and abs(position.longitude_deg) < 0.1
        home = latest.first("home")
        assert abs(home.absolute_altitude_m - START_ALTITUDE_M) < 100.0, home
        assert latest.first("in_air") is True
        assert latest.first("armed") is True
        # the version it asked for (AUTOPILOT_VERSION): the project's 0.1.0
        version = Info(system).get_version()
        assert (version.flight_sw_major, version.flight_sw_minor) == (0, 1), version
        # a parameter read and written (float32 on the wire)
        param = Param(system)
        k1 = load_autopilot_config().tsmc.k1[0]
        assert param.get_param_float("CTL_K1_AOA") == pytest.approx(k1, rel=1e-6)
        param.set_param_float("CTL_K1_AOA", 1.25 * k1)
        assert param.get_param_float("CTL_K1_AOA") == pytest.approx(1.25 * k1, rel=1e-6)
        param.set_param_float("CTL_K1_AOA", k1)
        # disarmed and armed again, as MAVLink defines it (MAV_CMD_COMPONENT_ARM_DISARM)
        action = Action(system)
        action.disarm()
        latest.until("armed", lambda armed: armed is False, "disarm")
        action.arm()
        latest.until("armed", lambda armed: armed is True, "arm")
        # a target flown: MAV_CMD_USER_1 alpha 6 deg, beta 0, phi 20 deg
        fields = {"target_system": 1, "target_component": 1, "command": MAV_CMD_USER_1,
                  "confirmation": 0, "param1": 6.0, "param2": 0.0, "param3": TARGET_PHI_DEG,
                  "param4": 0.0, "param5": 0.0, "param6": 0.0, "param7": 0.0}  # fmt: skip
        ack = MavlinkDirect(system).send_command(
            MavlinkMessage("COMMAND_LONG", 0, 0, 1, 1, json.dumps(fields))
        )
        assert json.loads(ack.fields_json)["result"] == 0, ack  # MAV_RESULT_ACCEPTED
        latest.until(
            "attitude_euler",
            lambda a: math.isclose(a.roll_deg, TARGET_PHI_DEG, abs_tol=2.0),
            "the target's roll",
        )
    finally:
        sdk.destroy()
        pair.stop()
