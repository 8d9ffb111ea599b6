"""The ground-station side of the flight computer: commands, parameters, telemetry.

Every ``COMMAND_LONG`` gets a ``COMMAND_ACK``: the attitude target (the dialect's command
or ``MAV_CMD_USER_1``, params 1-3 = alpha, beta, phi in degrees, param 4 = the simulated
time in seconds it takes effect, 0 = now), arming, and ``UNSUPPORTED`` for anything else.
A target outside the envelope or not finite is ``DENIED`` with a STATUSTEXT saying why.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from autopilot.control.layout import output_view
from autopilot.flight.parameters import PARAMS, ParamError, param_index, param_value, set_param
from autopilot.flight.targets import refusal, schedule_target
from autopilot.mavlink import codec
from autopilot.runtime.failsafe import FlightMode

if TYPE_CHECKING:
    from autopilot.flight.step import FlightOutput
    from autopilot.runtime.flight_computer import FlightComputer

CONTROLLER_IDS = {"tsmc": 0, "baseline": 1}  #: F16_CONTROLLER enum of the dialect
SEVERITY_CRITICAL, SEVERITY_WARNING, SEVERITY_NOTICE, SEVERITY_INFO = 2, 4, 5, 6


class GcsProtocol:
    """Answers a ground station on behalf of a :class:`FlightComputer`."""

    def __init__(self, fc: FlightComputer) -> None:
        self.fc = fc
        self.refused_targets = 0

    # ------------------------------------------------------------------ inbound
    def handle(self, msg: Any) -> None:
        """Act on one message from a ground station."""
        kind = msg.get_type()
        if kind == "COMMAND_LONG" and codec.addressed_to(msg, self.fc.settings.system_id):
            self._command(msg)
        elif kind == "PARAM_REQUEST_LIST" and codec.addressed_to(msg, self.fc.settings.system_id):
            for i in range(len(PARAMS)):
                self._send_param(i)
        elif kind == "PARAM_REQUEST_READ" and codec.addressed_to(msg, self.fc.settings.system_id):
            name, index = codec.decode_param_request_read(msg)
            try:
                self._send_param(param_index(name) if index < 0 else index)
            except (ParamError, IndexError):
                self.statustext(SEVERITY_WARNING, f"no parameter {name or index}")
        elif kind == "PARAM_SET" and codec.addressed_to(msg, self.fc.settings.system_id):
            self._param_set(*codec.decode_param_set(msg))

    def _command(self, msg: Any) -> None:
        command = codec.command_id(msg)
        if command == codec.MAV_CMD_COMPONENT_ARM_DISARM:
            self.fc.armed = codec.arm_requested(msg)
            self._ack(command, codec.MAV_RESULT_ACCEPTED)
            self.statustext(SEVERITY_INFO, "armed" if self.fc.armed else "disarmed")
            return
        decoded = codec.decode_target_command(msg)
        if decoded is None:
            self._ack(command, codec.MAV_RESULT_UNSUPPORTED)
            return
        target, effective_us = decoded
        why = refusal(target, self.fc.settings.envelope_rad)
        if why is not None:
            self.refused_targets += 1
            self._ack(command, codec.MAV_RESULT_DENIED)
            self.statustext(SEVERITY_WARNING, f"target refused: {why}")  # <= 50 chars
            return
        self.fc.schedule = schedule_target(
            self.fc.schedule, target, effective_us, self.fc.command_stamp_us
        )
        self._ack(command, codec.MAV_RESULT_ACCEPTED)

    def _param_set(self, name: str, value: float) -> None:
        try:
            self.fc.law = set_param(self.fc.law, name, value)
        except ParamError as exc:
            self.statustext(SEVERITY_WARNING, str(exc)[:50])
            try:
                param_index(name)
            except ParamError:
                return
        self._send_param(param_index(name))

    # ------------------------------------------------------------------ outbound
    def _ack(self, command: int, result: int) -> None:
        self.fc.send_gcs(codec.encode_command_ack(command, result))

    def _send_param(self, index: int) -> None:
        p = PARAMS[index]
        self.fc.send_gcs(
            codec.encode_param_value(p.name, param_value(self.fc.law, index), index, len(PARAMS))
        )

    def statustext(self, severity: int, text: str) -> None:
        """Send a STATUSTEXT (at most 50 characters are kept)."""
        self.fc.send_gcs(codec.encode_statustext(severity, text))

    def heartbeat(self) -> None:
        """HEARTBEAT (fixed wing, generic) and SYS_STATUS with the sensor health bits."""
        fc = self.fc
        mode = fc.failsafe.mode
        fc.send_gcs(
            codec.encode_heartbeat(
                armed=fc.armed, mode=int(mode), critical=mode != FlightMode.NORMAL
            )
        )
        fresh = fc.failsafe.sensor_mode == FlightMode.NORMAL and fc.last is not None
        est = fc.last[2].estimate if fc.last is not None and fc.last[2] is not None else None
        engaged = fc.state.controller is not None
        fc.send_gcs(
            codec.encode_sys_status(
                sensors_fresh=fresh,
                estimate_healthy=bool(est is not None and est.healthy),
                controller_engaged=engaged,
                rejections=sum(rejection_counts(fc)),
                malformed=fc.plant.counters.malformed + fc.gcs.counters.malformed,
                load_frac=fc.load_frac(),
                overruns=fc.timing.overruns,
            )
        )

    def telemetry(self, out: FlightOutput) -> None:
        """ATTITUDE, VFR_HUD, AOA_SSA and the controller status for the newest step."""
        fc = self.fc
        est = out.estimate
        fc.send_gcs(codec.encode_attitude(est.time_us // 1000, est))
        fc.send_gcs(codec.encode_vfr_hud(est, out.command.throttle_frac))
        fc.send_gcs(codec.encode_aoa_ssa(est.time_us, est))
        fc.send_gcs(self.status_message(out))

    def status_message(self, out: FlightOutput) -> Any:
        """The dialect's controller-status message for one step."""
        fc = self.fc
        d = output_view(out.diagnostics)
        target = out.target
        tgt = (target.alpha_rad, target.beta_rad, target.phi_rad)
        return codec.encode_controller_status(
            time_us=out.command.time_us,
            controller=CONTROLLER_IDS[fc.law.controller],
            mode=int(fc.failsafe.mode),
            target_rad=tgt,
            y_c_rad=d.y_c,
            e1_rad=d.e1,
            s=d.s,
            m1_hat=d.m1_hat,
            m2_hat=d.m2_hat,
            u1_rad=d.u1,
            u2_rad=d.u2,
            surface_cmd_rad=d.command,
            rejected_samples=min(sum(rejection_counts(fc)), 65535),
        )

    def flight_record(self, out: FlightOutput) -> list[bytes]:
        """One step for the onboard log (not sent): estimate and controller status."""
        est = out.estimate
        return [
            codec.pack_for_log(codec.encode_attitude(est.time_us // 1000, est)),
            codec.pack_for_log(codec.encode_aoa_ssa(est.time_us, est)),
            codec.pack_for_log(self.status_message(out)),
        ]


def rejection_counts(fc: FlightComputer) -> tuple[int, ...]:
    """Samples the estimator has rejected, per source."""
    return fc.state.estimator.rejections.as_tuple()
