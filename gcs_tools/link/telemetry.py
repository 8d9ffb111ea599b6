"""The telemetry reducer: the newest vehicle state from a stream of messages (pure)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

from gcs_tools.link.messages import VEHICLE_COMPONENT_ID, Message, enum_name, message_type


@dataclass(frozen=True, slots=True)
class Telemetry:
    """The newest telemetry of the vehicle, in degrees for display; ``None`` until heard."""

    sim_time_s: float | None = None  #: simulated time of the newest controller status, s
    alpha_deg: float | None = None  #: angle of attack (AOA_SSA), deg
    beta_deg: float | None = None  #: sideslip (AOA_SSA), deg
    phi_deg: float | None = None  #: roll angle (ATTITUDE), deg
    theta_deg: float | None = None  #: pitch angle (ATTITUDE), deg
    psi_deg: float | None = None  #: heading angle (ATTITUDE), deg
    airspeed_m_s: float | None = None  #: airspeed (VFR_HUD), m/s
    altitude_m: float | None = None  #: altitude (VFR_HUD), m
    climb_m_s: float | None = None  #: climb rate (VFR_HUD), m/s
    throttle_pct: float | None = None  #: throttle (VFR_HUD), %
    tracked_deg: tuple[float, float, float] | None = None  #: controller's (alpha, beta, phi), deg
    target_deg: tuple[float, float, float] | None = None  #: target (alpha, beta, phi), deg
    y_c_deg: tuple[float, float, float] | None = None  #: command-filter output, deg
    e1_deg: tuple[float, float, float] | None = None  #: outer tracking error, deg
    surface_deg: tuple[float, float, float] | None = None  #: elevator, aileron, rudder cmd, deg
    controller: str | None = None  #: control law, e.g. "TSMC"
    mode: str | None = None  #: flight mode, e.g. "NORMAL", "HOLD", "WINGS_LEVEL"
    armed: bool | None = None  #: HEARTBEAT armed flag
    sensors_healthy: bool | None = None  #: SYS_STATUS: every enabled sensor healthy
    rejected_samples: int | None = None  #: sensor samples the estimator refused

    @property
    def alpha_now_deg(self) -> float | None:
        """The current angle of attack: the vane's, else the controller's, deg."""
        if self.alpha_deg is not None:
            return self.alpha_deg
        return self.tracked_deg[0] if self.tracked_deg is not None else None


def _degrees3(values: Iterable[float]) -> tuple[float, float, float]:
    a, b, c = (math.degrees(float(v)) for v in values)
    return a, b, c


def update_telemetry(snapshot: Telemetry, msg: Message) -> Telemetry:
    """The snapshot with what ``msg`` says folded in (other message types change nothing).

    Parameters
    ----------
    snapshot : Telemetry
        The telemetry so far.
    msg : Message
        Any received message; ATTITUDE, AOA_SSA, VFR_HUD, F16_CONTROLLER_STATUS, SYS_STATUS
        and HEARTBEAT are used.

    Returns
    -------
    Telemetry
        The updated snapshot (a new object).
    """
    kind = message_type(msg)
    if kind == "ATTITUDE":
        return replace(
            snapshot,
            phi_deg=math.degrees(msg.roll),
            theta_deg=math.degrees(msg.pitch),
            psi_deg=math.degrees(msg.yaw),
        )
    if kind == "AOA_SSA":  # the stock message carries degrees
        return replace(snapshot, alpha_deg=float(msg.AOA), beta_deg=float(msg.SSA))
    if kind == "VFR_HUD":
        return replace(
            snapshot,
            airspeed_m_s=float(msg.airspeed),
            altitude_m=float(msg.alt),
            climb_m_s=float(msg.climb),
            throttle_pct=float(msg.throttle),
        )
    if kind == "F16_CONTROLLER_STATUS":
        y_c, e1 = _degrees3(msg.y_c), _degrees3(msg.e1)
        return replace(
            snapshot,
            sim_time_s=msg.time_usec * 1e-6,
            target_deg=_degrees3(msg.target),
            y_c_deg=y_c,
            e1_deg=e1,
            tracked_deg=(y_c[0] + e1[0], y_c[1] + e1[1], y_c[2] + e1[2]),
            surface_deg=_degrees3(msg.surface_cmd),
            controller=enum_name(msg, "F16_CONTROLLER", msg.controller, "F16_CONTROLLER_"),
            mode=enum_name(msg, "F16_FLIGHT_MODE", msg.mode, "F16_FLIGHT_MODE_"),
            rejected_samples=int(msg.rejected_samples),
        )
    if kind == "SYS_STATUS":
        enabled = int(msg.onboard_control_sensors_enabled)
        healthy = (enabled & int(msg.onboard_control_sensors_health)) == enabled
        return replace(snapshot, sensors_healthy=healthy)
    if kind == "HEARTBEAT" and msg.get_srcComponent() == VEHICLE_COMPONENT_ID:
        armed = bool(int(msg.base_mode) & 128)  # MAV_MODE_FLAG_SAFETY_ARMED
        mode = enum_name(msg, "F16_FLIGHT_MODE", msg.custom_mode, "F16_FLIGHT_MODE_")
        return replace(snapshot, armed=armed, mode=mode)
    return snapshot
