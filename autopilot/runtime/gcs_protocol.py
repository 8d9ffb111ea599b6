"""What the flight computer sends a ground station about a step: telemetry and status.

Functions of what they are given (no state, no sockets): the shell passes the step's
output and the few facts of its own they report (controller, failsafe mode, rejected
samples) and sends or logs the messages they return. The answers to the ground station's
requests are :func:`autopilot.flight.gcs_commands.handle_gcs_request`'s.
"""

from __future__ import annotations

from typing import Any

from autopilot.control.layout import output_view
from autopilot.flight import streams as st
from autopilot.flight.failsafe import FlightMode
from autopilot.flight.step import FlightOutput
from autopilot.mavlink import codec
from autopilot.mavlink.codec import vehicle_info as vi

CONTROLLER_IDS = {"tsmc": 0, "baseline": 1}  #: F16_CONTROLLER enum of the dialect


def telemetry_messages(
    out: FlightOutput, controller: str, mode: FlightMode, rejected_samples: int
) -> list[Any]:
    """ATTITUDE, VFR_HUD, AOA_SSA and the controller status for the newest step.

    Parameters
    ----------
    out : FlightOutput
        The step.
    controller : str
        The law's controller ("tsmc" or "baseline").
    mode : FlightMode
        The failsafes' mode.
    rejected_samples : int
        Samples the estimator has rejected so far, all sources.

    Returns
    -------
    list
        The four messages, in the order they are sent.
    """
    est = out.estimate
    return [
        codec.encode_attitude(est.time_us // 1000, est),
        codec.encode_vfr_hud(est, out.command.throttle_frac),
        codec.encode_aoa_ssa(est.time_us, est),
        status_message(out, controller, mode, rejected_samples),
    ]


def status_message(
    out: FlightOutput, controller: str, mode: FlightMode, rejected_samples: int
) -> Any:
    """The dialect's controller-status message for one step.

    Parameters
    ----------
    out : FlightOutput
        The step.
    controller : str
        The law's controller ("tsmc" or "baseline").
    mode : FlightMode
        The failsafes' mode.
    rejected_samples : int
        Samples the estimator has rejected so far, all sources.

    Returns
    -------
    MAVLink_f16_controller_status_message
        The rejected-sample count saturated at 65535.
    """
    d = output_view(out.diagnostics)
    target = out.target
    tgt = (target.alpha_rad, target.beta_rad, target.phi_rad)
    return codec.encode_controller_status(
        time_us=out.command.time_us,
        controller=CONTROLLER_IDS[controller],
        mode=int(mode),
        target_rad=tgt,
        y_c_rad=d.y_c,
        e1_rad=d.e1,
        s=d.s,
        m1_hat=d.m1_hat,
        m2_hat=d.m2_hat,
        u1_rad=d.u1,
        u2_rad=d.u2,
        surface_cmd_rad=d.command,
        rejected_samples=min(rejected_samples, 65535),
    )


def stream_message(
    message_id: int,
    out: FlightOutput | None,
    status: tuple[str, FlightMode, int],
    fix: vi.GpsFix | None,
    home: tuple[float, float, int] | None,
    system_id: int,
) -> Any | None:
    """One stream's message now (:mod:`autopilot.flight.streams`), or None if it has nothing.

    Parameters
    ----------
    message_id : int
        The stream's message id.
    out : FlightOutput or None
        The newest step (None before the first: only ``AUTOPILOT_VERSION`` and
        ``EXTENDED_SYS_STATE`` can be sent).
    status : tuple
        (controller, the step's mode, rejected samples), as :func:`telemetry_messages`.
    fix : GpsFix or None
        The newest GPS fix the flight computer accepted.
    home : tuple or None
        (latitude deg, longitude deg, altitude mm MSL) of the home.
    system_id : int
        Our system id (``AUTOPILOT_VERSION.uid``).

    Returns
    -------
    MAVLink message or None
    """
    if message_id == st.AUTOPILOT_VERSION:
        return vi.encode_autopilot_version(system_id)
    if message_id == st.EXTENDED_SYS_STATE:
        return vi.encode_extended_sys_state()
    if message_id == st.HOME_POSITION:
        return None if home is None else vi.encode_home_position(*home)
    if out is None:
        return None
    est = out.estimate
    boot_ms = est.time_us // 1000
    if message_id in st.FAST:
        return telemetry_messages(out, *status)[st.FAST.index(message_id)]
    if message_id == st.ATTITUDE_QUATERNION:
        return vi.encode_attitude_quaternion(boot_ms, est)
    if message_id == st.GLOBAL_POSITION_INT and fix is not None and home is not None:
        return vi.encode_global_position_int(boot_ms, fix, home[2], est)
    return None
