"""The flight computer's compiled frame lane: a lockstep sensor frame flown without Python.

Once the flight is in its steady state (lockstep, armed, the controller engaged on a
healthy EKF with no autothrottle, the failsafes quiet, the GPS home known, the gains the
controller was stepped with), each plant datagram is offered to
:func:`autopilot.flight.compiled_frame.fly_datagram` before the parser sees it
(:attr:`simlink.endpoint.MavlinkEndpoint.lane`). What it flies, it answers at once
(:meth:`~simlink.endpoint.MavlinkEndpoint.send_packed`); then the shell's state is rebuilt
from its results exactly as the Python path leaves it (the flight state, the step's
output, the assembler's reported actuators and accepted time, the frame times, the step
timing, both logs), so that every reader of that state (telemetry, failsafes, the ground
station, the report, the next Python frame) cannot tell which path flew the frame. What
it declines goes to the parser and the Python path, unchanged.

``tests/autopilot/runtime/test_frame_lane.py`` holds the two paths equal: the same frames
flown through a flight computer with the lane and one without give the same answers, byte
for byte, the same logs and the same state; ``tests/integration`` flies the SITL pair
with it.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from autopilot.estimation.ekf import after_frame
from autopilot.estimation.types import EkfParams, EkfState
from autopilot.flight import compiled_frame as cf
from autopilot.flight.failsafe import FlightMode
from autopilot.flight.lockstep import MAX_FRAME_STEP_US
from autopilot.flight.step import FlightLaw, FlightOutput, FlightState
from autopilot.mavlink.codec.field_bounds import FIELD_BOUNDS, MAX_SAMPLE_AGE_US
from autopilot.mavlink.codec.telemetry import FLOAT32_MAX
from autopilot.messages import AttitudeTarget, SurfaceCommand
from autopilot.runtime import gcs_protocol
from simlink import frame_codec as fcodec
from simlink.wire import (
    CELSIUS_ZERO_K,
    GPS_FIX_3D,
    PA_PER_HPA,
    THROTTLE_CHANNEL,
    GeoOrigin,
    earth_radii_m,
)

_NO_TARGET_DUE = 2**62  #: ``due_us`` when no target waits
_MAX_FRAMES = 8  #: frames a plant datagram may hold (it sends five at most)


class FrameLane:
    """The compiled lane of one :class:`~autopilot.runtime.flight_computer.FlightComputer`.

    Parameters
    ----------
    fc : FlightComputer
        The shell whose state the lane reads and rebuilds (typed loosely: the shell
        imports this module).
    dialect : module
        The plant link's dialect (the layouts are generated from it).
    """

    def __init__(self, fc: Any, dialect: Any) -> None:
        self.fc = fc
        lays = fcodec.layouts(dialect, (*cf.INBOUND, cf.ANSWER, *cf.RECORD))
        inbound = [lays[n] for n in cf.INBOUND]
        for lay in inbound:
            if lay.index.get("time_usec") != 0:
                raise ValueError(f"{lay.name}: time_usec is not its first wire value")
        answer = lays[cf.ANSWER]

        bounds = np.array([(FIELD_BOUNDS[f].low, FIELD_BOUNDS[f].high) for f in cf.BOUND_FIELDS])
        self.wire = (
            fcodec.id_table(inbound),
            tuple(lay.slots for lay in inbound),
            lays["HIL_SENSOR"].indices(cf.SENSOR_FIELDS),
            lays["AOA_SSA"].indices(cf.AOA_FIELDS),
            lays["HIL_GPS"].indices(cf.GPS_FIELDS),
            lays["ACTUATOR_OUTPUT_STATUS"].indices(cf.ACT_FIELDS),
            bounds,
        )
        s = fc.settings
        k = np.zeros(cf.N_K)
        k[cf.K_LIMITS : cf.K_LIMITS + 3] = fc.limits_rad
        k[cf.K_PA_PER_HPA], k[cf.K_CELSIUS_ZERO] = PA_PER_HPA, CELSIUS_ZERO_K
        k[cf.K_MAX_AGE_US], k[cf.K_MAX_STEP_US] = MAX_SAMPLE_AGE_US, MAX_FRAME_STEP_US
        k[cf.K_F32_MAX] = FLOAT32_MAX
        k[cf.K_MODE] = dialect.MAV_MODE_FLAG_HIL_ENABLED | dialect.MAV_MODE_FLAG_SAFETY_ARMED
        k[cf.K_PLANT_SYS], k[cf.K_PLANT_COMP] = s.plant_system_id, s.plant_component_id
        k[cf.K_OWN_SYS], k[cf.K_OWN_COMP] = s.system_id, s.component_id
        k[cf.K_MAG_BITS] = (
            dialect.HIL_SENSOR_UPDATED_XMAG
            | dialect.HIL_SENSOR_UPDATED_YMAG
            | dialect.HIL_SENSOR_UPDATED_ZMAG
        )
        k[cf.K_ABS_BIT] = dialect.HIL_SENSOR_UPDATED_ABS_PRESSURE
        k[cf.K_DIFF_BIT] = dialect.HIL_SENSOR_UPDATED_DIFF_PRESSURE
        k[cf.K_TEMP_BIT] = dialect.HIL_SENSOR_UPDATED_TEMPERATURE
        k[cf.K_FIX_3D], k[cf.K_THROTTLE_CH] = GPS_FIX_3D, THROTTLE_CHANNEL
        k[cf.K_FLIGHT_MODE] = int(FlightMode.NORMAL)
        self.k = k
        record = [lays[n] for n in cf.RECORD]
        self.record_layout = (
            tuple(lay.slots for lay in record),
            (
                lays["ATTITUDE"].indices(cf.ATTITUDE_FIELDS),
                lays["AOA_SSA"].indices(cf.AOA_FIELDS),
                lays["F16_CONTROLLER_STATUS"].indices(cf.STATUS_FIELDS),
            ),
            fcodec.id_table(record),
        )
        self._home: GeoOrigin | None = None
        self.answer_layout = (
            answer.slots,
            lays[cf.ANSWER].indices(cf.ANSWER_FIELDS),
            fcodec.id_table([answer])[0],
        )
        most = max(lay.size for lay in inbound) + fcodec.HEADER_LEN + fcodec.CRC_LEN + 8
        self.buffers = (
            np.zeros((_MAX_FRAMES, fcodec.N_F), dtype=np.int64),
            tuple(np.zeros(lay.n_values) for lay in inbound),
            np.zeros(answer.n_values),
            np.zeros(answer.size + fcodec.HEADER_LEN + fcodec.CRC_LEN, dtype=np.uint8),
            np.zeros(_MAX_FRAMES * most + 2 * answer.size + 64, dtype=np.uint8),
            tuple(np.zeros(lay.n_values) for lay in record),
            np.zeros(
                sum(m.size + fcodec.HEADER_LEN + fcodec.CRC_LEN + 8 for m in record),
                dtype=np.uint8,
            ),
        )
        self._law: FlightLaw | None = None
        self._fixed: tuple[Any, ...] | None = None
        self._target: AttitudeTarget | None = None
        self._target_rad = np.zeros(3)
        self.flown = 0  #: frames the lane flew
        self.declined = 0  #: datagrams offered and declined

    def _law_fixed(self, law: FlightLaw) -> tuple[Any, ...] | None:
        """The kernel's fixed inputs for ``law``, or None if the lane cannot fly it."""
        if law is self._law:
            return self._fixed
        self._law = law
        self._fixed = None
        if (
            isinstance(law.estimator, EkfParams)
            and law.controller in ("tsmc", "baseline")
            and law.autothrottle is None
        ):
            self._fixed = (
                self.wire,
                self.k,
                law.estimator.packed,
                law.estimator.gyro_noise_density_rad_s_rt_hz**2,
                0 if law.controller == "tsmc" else 1,
                (law.gains, law.model, law.morelli, law.actuator, law.dt_s),
                *self.answer_layout,
                self.record_layout,
            )
            self.k[cf.K_CONTROLLER_ID] = gcs_protocol.CONTROLLER_IDS[law.controller]
        return self._fixed

    def _steady(self) -> tuple[FlightState, EkfState, tuple[Any, ...], AttitudeTarget] | None:
        """What the kernel needs, if the flight is in the state the lane flies; else None."""
        fc = self.fc
        state, commanded, assembler = fc.state, fc.commanded, fc.assembler
        est = state.estimator
        law = commanded.law
        target = commanded.schedule.current
        if (  # (the lane exists in lockstep only)
            not commanded.armed
            or fc.failsafe.mode != FlightMode.NORMAL
            or fc.failsafe.sensor_mode != FlightMode.NORMAL
            or fc.trim_alpha_rad is None
            or fc.stepped_us is None
            or assembler.accepted_us != fc.stepped_us
            or not assembler.pending_empty
            or assembler.home is None
            or target is None
            or state.controller is None
            or state.controller_gains is not law.gains
            or state.autothrottle is not None
            or not isinstance(est, EkfState)
            or not est.initialised
            or est.pending is not None
        ):
            return None
        fixed = self._law_fixed(law)
        if fixed is None:
            return None
        if assembler.home is not self._home:
            home = self._home = assembler.home
            meridian_m, prime_m = earth_radii_m(home.lat_deg)
            k = self.k
            k[cf.K_HOME_LAT], k[cf.K_HOME_LON] = home.lat_deg, home.lon_deg
            k[cf.K_HOME_M], k[cf.K_HOME_N] = meridian_m, prime_m
            k[cf.K_HOME_COS] = math.cos(math.radians(home.lat_deg))
        if target is not self._target:
            self._target = target
            self._target_rad = np.array([target.alpha_rad, target.beta_rad, target.phi_rad])
        return state, est, fixed, target

    def warm_up(self, engaged: FlightState) -> None:
        """Load (or compile) the lane's kernel before the flight, from an engaged state.

        An empty datagram is declined at once, but the call compiles the whole kernel for
        the argument types of a real frame (taken from ``engaged``).
        """
        est, law = engaged.estimator, self.fc.commanded.law
        fixed = self._law_fixed(law)
        if fixed is None or not isinstance(est, EkfState) or engaged.controller is None:
            return
        cf.fly_datagram(
            np.frombuffer(bytes(16), dtype=np.uint8),
            0,
            self._state_tuple(engaged, est, 0, 0, _NO_TARGET_DUE),
            fixed,
            self.buffers,
        )

    def _state_tuple(
        self, state: FlightState, est: EkfState, answered_us: int, seq: int, due_us: int
    ) -> tuple[Any, ...]:
        return (
            est.nominal,
            est.covariance,
            est.last_imu,
            est.history,
            est.air,
            bool(est.gps_aligned),
            int(est.time_us),
            state.controller,
            state.surfaces_rad,
            float(state.throttle_frac),
            int(state.held_steps),
            self._target_rad,
            int(answered_us),
            int(seq),
            int(due_us),
            sum(est.rejections.as_tuple()),
        )

    def __call__(self, data: bytes, address: tuple[str, int], read_s: float) -> int | None:
        """Fly a plant datagram if the lane can (the messages taken), else None."""
        steady = self._steady()
        if steady is None:
            return None
        fc = self.fc
        state, est, fixed, target = steady
        pending = fc.commanded.schedule.pending
        wall0 = time.perf_counter()
        r = cf.fly_datagram(
            np.frombuffer(data, dtype=np.uint8),
            len(data),
            self._state_tuple(
                state,
                est,
                fc.stepped_us,
                fc.plant.next_seq,
                pending[0][0] if pending else _NO_TARGET_DUE,
            ),
            fixed,
            self.buffers,
        )
        if r[0] != cf.FLOWN:
            self.declined += 1
            return None
        step_us = (time.perf_counter() - wall0) * 1e6
        count, t, answer_len, log_len, reported = int(r[1]), int(r[2]), r[3], r[4], r[5]
        fc.plant.send_packed(self.buffers[3][:answer_len].tobytes(), 1)
        self.flown += 1
        # What the Python path leaves: ekf.step, flight_step, the assembler, the shell.
        est_state, estimate, est_diag = after_frame(est.rejections, t, r[6:19])
        ctrl, out, surfaces, cmd, held = r[19], r[20], r[21], r[22], int(r[23])
        throttle = state.throttle_frac
        fc.state = FlightState(est_state, ctrl, surfaces, throttle, fixed[5][0], held, None)
        c = cmd.tolist()
        command = SurfaceCommand(t, c[0], c[1], c[2], throttle)
        flown = FlightOutput(command, target, estimate, out, est_diag)
        assembler = fc.assembler
        if not math.isnan(reported[0]):
            assembler.positions_rad = reported[0:3].copy()
            assembler.throttle_frac = float(reported[3])
        assembler.accepted_us = t
        fc.last_frame_wall, fc.sim_time_us = read_s, t
        fc.stats.record_step(step_us)
        fc.answer, fc.last_out, fc.stepped_us = None, flown, t
        if fc.plant_log is not None:
            fc.plant_log.write_encoded(self.buffers[4][:log_len].tobytes(), count + 1)
        if fc.flight_log is not None:
            fc.flight_log.write_encoded(self.buffers[6][: r[24]].tobytes(), len(cf.RECORD))
        return count
