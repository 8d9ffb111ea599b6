"""The EKF-feedback loop compiled: sensors, the wire and the flight step, no Python between frames.

:func:`gcs_tools.estimated_loop.fly_estimated` flies each frame through the plant's Python
sensor models, :class:`~gcs_tools.wire_equivalent.WireEquivalentLink` and the flight
computer's :func:`~autopilot.flight.step.fly_frame`. Once the filter is initialised, the
controller engaged and the GPS home known (from then on the frames differ only in their
numbers), :func:`fly_span` flies the rest of the run in compiled code. It calls the very
kernels the Python loop calls (the plant's RK4 advance and sensor truth, the EKF's
``frame_kernel``, the controllers' kernels through :mod:`gcs_tools.truth_loop`, the
onboard actuator model) and the plant's compiled sensor suite
(:mod:`sitl_plant.sensors.compiled`, which the plant process's frame lane flies too), and
writes out the wire's rounding with the same IEEE operations in the same order:

- the plant's noise: drawn beforehand from the run's generator in one call
  (:func:`~sitl_plant.sensors.compiled.draw_count` counts the draws; see that module for
  why one call of ``n + m`` values gives the values of ``n`` then ``m``);
- the wire: float32 rounding is the C cast ``struct`` packs with; scaled integers round
  half to even and saturate as the plant's codec does; the GPS geodesy uses the radii
  and cosines computed once in Python, as the codecs compute them for the fixed origin
  and home.

Whatever the compiled loop does not fly it names and stops at, and the run is flown in
Python from the start instead (:data:`STOP_UNSUPPORTED`): a field the flight computer
would refuse, a finite value beyond float32's range or an integer field's conversion,
more GPS fixes in flight than its buffer holds. ``tests/gcs_tools/test_ekf_loop.py``
holds the two paths (and the byte link) equal bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from autopilot.control import layout as ct
from autopilot.control.actuator_model import actuator_kernel
from autopilot.estimation import layout as el
from autopilot.estimation.ekf import frame_kernel
from autopilot.estimation.layout import FusionStatus
from autopilot.estimation.types import EkfParams, EkfState
from autopilot.flight.frame_step import controller_input
from autopilot.flight.step import FlightLaw, FlightState
from autopilot.flight.targets import TargetSchedule
from autopilot.mavlink.codec.field_bounds import FIELD_BOUNDS, MAX_SAMPLE_AGE_US
from autopilot.mavlink.codec.telemetry import FLOAT32_MAX
from autopilot.messages import SensorFrame
from gcs_tools.truth_loop import (
    KNOWN_LAW_FIELDS,
    KNOWN_STATE_FIELDS,
    controller_kind,
    controller_step,
    schedule_arrays,
)
from gcs_tools.wire_equivalent import WireEquivalentLink
from simlink.borrowed import borrowed
from simlink.wire import CELSIUS_ZERO_K, PA_PER_HPA, earth_radii_m
from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import advance_packed
from sitl_plant.dynamics.outputs import compute_sensor_truth
from sitl_plant.dynamics.quaternion import euler_from_quaternion
from sitl_plant.messages import ActuatorCommand
from sitl_plant.sensors.compiled import (
    GPS_CAPACITY,
    N_CURSOR,
    S_ACC,
    S_BARO_P,
    S_BARO_T,
    S_GPS_P,
    S_GPS_T,
    S_GPS_V,
    S_GYRO,
    S_HAS_BARO,
    S_HAS_GPS,
    S_HAS_MAG,
    S_HAS_PITOT,
    S_HAS_VANES,
    S_MAG,
    S_PITOT,
    S_VANES,
    draw_count,
    pack_sensors,
    raw_samples,
    sample_packed,
    sensor_constants,
)
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.simulation.compiled_frame import wire_int
from sitl_plant.simulation.frame import PlantFrame
from sitl_plant.simulation.model import PlantModel

#: Stop codes of :func:`fly_span`.
STOP_DONE, STOP_DIVERGED, STOP_UNSUPPORTED = 0, 1, 2

# Wire constants (vector ``wc``): limits, origin and home geodesy, unit constants.
WC_LIMITS, WC_ORIGIN_LAT, WC_ORIGIN_LON, WC_ORIGIN_M, WC_ORIGIN_NCOS = 0, 3, 4, 5, 6
WC_HOME_LAT, WC_HOME_LON, WC_HOME_M, WC_HOME_N, WC_HOME_COS = 7, 8, 9, 10, 11
WC_PA_PER_HPA, WC_CELSIUS_ZERO, WC_F32_MAX, WC_MAX_AGE_US = 12, 13, 14, 15
N_WC = 16

# Integer counters (vector ``counters``).
C_TIME_US, C_EKF_TIME_US, C_HELD, C_NEXT_TARGET, C_HAS_TARGET, C_ALIGNED = 0, 1, 2, 3, 4, 5
C_CURSOR = 6  #: counters[6:9] are the sensors' draws cursor (``sensors.compiled.CUR_*``)
N_COUNTERS = 9

_REJECTED = (
    int(FusionStatus.REJECTED_GATE),
    int(FusionStatus.REJECTED_NONFINITE),
    int(FusionStatus.REJECTED_STALE),
)
_CMD0, _CMD1 = ct.OUT_CMD.start, ct.OUT_CMD.stop
_VALID = ct.OUT_VALID.start
_SURF0, _SURF1 = sl.ELEVATOR, sl.RUDDER + 1
_MZ_GYRO, _MZ_ACCEL, _MZ_MAG = el.MZ_GYRO.start, el.MZ_ACCEL.start, el.MZ_MAG.start
_MZ_VANES, _MZ_GPS_P, _MZ_GPS_V = el.MZ_VANES.start, el.MZ_GPS_P.start, el.MZ_GPS_V.start
_EST_RATES = el.EST_RATES.start
_SRC_VANES, _SRC_GPS, _SRC_MAG = int(el.Source.VANES), int(el.Source.GPS), int(el.Source.MAG)
_SRC_BARO, _SRC_PITOT = int(el.Source.BARO), int(el.Source.PITOT)


@numba.njit(cache=True, error_model="numpy")
def _f32(v: float) -> tuple[float, bool]:
    """``v`` as a float32 field carries it; False where ``struct`` would refuse to pack it."""
    y = np.float64(np.float32(v))
    return y, math.isfinite(y) or not math.isfinite(v)


@numba.njit(cache=True, error_model="numpy")
def _in(v: float, bounds: np.ndarray, j: int) -> bool:
    return bounds[j, 0] <= v <= bounds[j, 1]


@numba.njit(cache=True, error_model="numpy")
def wire_frame(
    t: int, s: np.ndarray, wc: np.ndarray, bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The EKF's (meas, present) of what the flight computer assembles from samples ``s``.

    :class:`~gcs_tools.wire_equivalent.WireEquivalentLink` then ``pack_frame``; False where
    that link would refuse a field or ``struct`` / ``round`` would raise (not flown here).
    ``bounds`` rows: the six IMU fields, mag x3, temperature, abs_pressure, diff_pressure,
    AOA, SSA, GPS lat, lon, alt, vn, ve, vd.
    """
    meas = np.full(el.N_MEAS, np.nan)
    present = np.zeros(el.N_SOURCES)
    ok = True
    if s[S_HAS_VANES] > 0.0:
        aoa, ok1 = _f32(math.degrees(s[S_VANES]))
        ssa, ok2 = _f32(math.degrees(s[S_VANES + 1]))
        if not (ok1 and ok2 and _in(aoa, bounds, 12) and _in(ssa, bounds, 13)):
            return meas, present, False
        meas[_MZ_VANES] = math.radians(aoa)
        meas[_MZ_VANES + 1] = math.radians(ssa)
        present[_SRC_VANES] = 1.0
    if s[S_HAS_GPS] > 0.0:  # lat_lon_alt, int16, geo_position
        lat_deg = wc[WC_ORIGIN_LAT] + math.degrees(s[S_GPS_P] / wc[WC_ORIGIN_M])
        lon_deg = wc[WC_ORIGIN_LON] + math.degrees(s[S_GPS_P + 1] / wc[WC_ORIGIN_NCOS])
        lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
        lat, ok1 = wire_int(lat_deg * 1e7, -900_000_000.0, 900_000_000.0)
        lon, ok2 = wire_int(lon_deg * 1e7, -1_800_000_000.0, 1_800_000_000.0)
        alt, ok3 = wire_int(-1000.0 * s[S_GPS_P + 2], -2147483647.0, 2147483647.0)
        ok = ok1 and ok2 and ok3
        vel = np.empty(3)
        for a in range(3):
            vel[a], ok_v = wire_int(100.0 * s[S_GPS_V + a], -32767.0, 32767.0)
            ok = ok and ok_v
        if not ok:
            return meas, present, False
        for j, v in ((14, lat), (15, lon), (16, alt), (17, vel[0]), (18, vel[1]), (19, vel[2])):
            if not _in(v, bounds, j):
                return meas, present, False
        gps_time = s[S_GPS_T]
        if not (t - wc[WC_MAX_AGE_US] <= gps_time <= t):
            return meas, present, False
        lat_d, lon_d = lat * 1e-7, lon * 1e-7
        dlon = (lon_d - wc[WC_HOME_LON] + 180.0) % 360.0 - 180.0
        meas[_MZ_GPS_P] = math.radians(lat_d - wc[WC_HOME_LAT]) * wc[WC_HOME_M]
        meas[_MZ_GPS_P + 1] = math.radians(dlon) * wc[WC_HOME_N] * wc[WC_HOME_COS]
        meas[_MZ_GPS_P + 2] = -alt * 1e-3
        for a in range(3):
            meas[_MZ_GPS_V + a] = vel[a] * 0.01
        meas[el.MZ_GPS_AGE] = (t - int(gps_time)) * 1e-6
        present[_SRC_GPS] = 1.0
    # HIL_SENSOR: 13 float32 fields
    v = np.empty(13)
    for a in range(3):
        v[a], ok1 = _f32(s[S_ACC + a])
        v[3 + a], ok2 = _f32(s[S_GYRO + a])
        ok = ok and ok1 and ok2
    has_mag, has_baro, has_pitot = s[S_HAS_MAG] > 0.0, s[S_HAS_BARO] > 0.0, s[S_HAS_PITOT] > 0.0
    for a in range(3):
        v[6 + a], ok1 = _f32(s[S_MAG + a] if has_mag else 0.0)
        ok = ok and ok1
    abs_hpa = s[S_BARO_P] / wc[WC_PA_PER_HPA] if has_baro else 0.0
    temperature_c = s[S_BARO_T] - wc[WC_CELSIUS_ZERO] if has_baro else 0.0
    diff_hpa = s[S_PITOT] / wc[WC_PA_PER_HPA] if has_pitot else 0.0
    v[9], ok1 = _f32(abs_hpa)
    v[10], ok2 = _f32(diff_hpa)
    v[12], ok3 = _f32(temperature_c)
    if not (ok and ok1 and ok2 and ok3):
        return meas, present, False
    for j in range(6):
        if not _in(v[j], bounds, j):
            return meas, present, False
    meas[_MZ_GYRO : _MZ_GYRO + 3] = v[3:6]
    meas[_MZ_ACCEL : _MZ_ACCEL + 3] = v[0:3]
    if has_mag:
        for a in range(3):
            if not _in(v[6 + a], bounds, 6 + a):
                return meas, present, False
        meas[_MZ_MAG : _MZ_MAG + 3] = v[6:9]
        present[_SRC_MAG] = 1.0
    if has_baro:
        if not (_in(v[12], bounds, 9) and _in(v[9], bounds, 10)):
            return meas, present, False
        meas[el.MZ_BARO_P] = v[9] * wc[WC_PA_PER_HPA]
        meas[el.MZ_BARO_T] = v[12] + wc[WC_CELSIUS_ZERO]
        present[_SRC_BARO] = 1.0
    if has_pitot:
        if not _in(v[10], bounds, 11):
            return meas, present, False
        meas[el.MZ_PITOT] = v[10] * wc[WC_PA_PER_HPA]
        present[_SRC_PITOT] = 1.0
    return meas, present, True


@numba.njit(cache=True, error_model="numpy")
def wire_command(cmd: np.ndarray, throttle: float, wc: np.ndarray) -> np.ndarray:
    """``WireEquivalentLink.command``: the (4,) command the plant decodes."""
    out = np.empty(4)
    f32_max = wc[WC_F32_MAX]
    for a in range(4):
        v = cmd[a] / wc[WC_LIMITS + a] if a < 3 else throttle
        if math.isfinite(v) and abs(v) > f32_max:  # wire_float
            v = math.copysign(f32_max, v)
        y = np.float64(np.float32(v))
        out[a] = y * wc[WC_LIMITS + a] if a < 3 else y
    return out


@numba.njit(cache=True, error_model="numpy")
def fly_span(  # noqa: PLR0913, PLR0915 - the loop's memory, records and fixed inputs
    k0: int,
    k1: int,
    kind: int,
    memory: tuple,
    records: tuple,
    fixed: tuple,
) -> tuple[int, int, np.ndarray]:
    """Fly frames ``k0 .. k1 - 1`` on sensors and the EKF (or stop early: ``STOP_*``).

    Parameters
    ----------
    k0, k1 : int
        The span of frames.
    kind : int
        The controller: 0 TSMC, 1 baseline.
    memory : tuple
        Updated in place: plant x, its truth vector, this frame's raw samples ``S_*``,
        sensor state ``ss``, schedule ``sn``, GPS buffer (times, values), counters, EKF
        (nominal, covariance, last IMU, history, air), rejection counts, onboard
        (surfaces (3), throttle), target (3), controller state.
    records : tuple
        (n, 10) truth, (n, 3) target, (n, 3) command, (n, 3) surfaces, (n, N_OUTPUT)
        diagnostics, (n, 8) estimate.
    fixed : tuple
        (params, tables, engine), (gains, model, morelli, actuator, dt_s), (pending us,
        pending targets), (plant step s, steps per frame, frame us), (z, sc, sp), (wc,
        bounds), (ekf params, gyro noise density squared).

    Returns
    -------
    tuple
        (last frame flown, stop code ``STOP_*``, controller state); on
        ``STOP_UNSUPPORTED`` the frame returned is the one not flown.
    """
    # The arrays the caller holds for the whole call and this loop never rebinds are read
    # through borrowed views (simlink.borrowed): no atomic reference counts on the views and
    # arguments of every frame. The EKF's and the controller's state are rebound each
    # frame to the arrays the kernels return, and stay owned.
    x, tr, s, ss, sn, gps_t, gps_pv, counters, ekf, rej, onboard, target, ctrl = memory
    x, tr, s, ss, sn = borrowed(x), borrowed(tr), borrowed(s), borrowed(ss), borrowed(sn)
    gps_t, gps_pv, counters = borrowed(gps_t), borrowed(gps_pv), borrowed(counters)
    rej, onboard, target = borrowed(rej), borrowed(onboard), borrowed(target)
    nominal, cov, last_imu, history, air = ekf
    rec_truth, rec_target, rec_command = (
        borrowed(records[0]),
        borrowed(records[1]),
        borrowed(records[2]),
    )
    rec_surface, rec_diag, rec_est = (
        borrowed(records[3]),
        borrowed(records[4]),
        borrowed(records[5]),
    )
    plant, law, pending, timing, noise, wire, ekf_fixed = fixed
    params, tables, engine = borrowed(plant[0]), borrowed(plant[1]), borrowed(plant[2])
    actuator, dt_s = law[3], law[4]
    pending_us, pending_targets = pending
    step_s, n_sub, frame_us = timing
    z, sc, sp = borrowed(noise[0]), borrowed(noise[1]), borrowed(noise[2])
    wc, bounds = borrowed(wire[0]), borrowed(wire[1])
    ekf_params, gyro_density2 = borrowed(ekf_fixed[0]), ekf_fixed[1]
    command = np.empty(4)
    k = k0
    for k in range(k0, k1):
        t = counters[C_TIME_US]
        meas, present, ok = wire_frame(t, s, wc, bounds)
        if not ok:
            return k, STOP_UNSUPPORTED, ctrl
        dt_ekf = max(t - counters[C_EKF_TIME_US], 0) * 1e-6
        gyro_var = gyro_density2 / dt_ekf if dt_ekf > 0 else 0.0
        res = frame_kernel(
            nominal,
            cov,
            last_imu,
            history,
            air,
            counters[C_ALIGNED] != 0,
            meas,
            present,
            float(t),
            dt_ekf,
            ekf_params,
            gyro_var,
        )
        nominal, cov, last_imu, history, air = res[0], res[1], res[2], res[3], res[4]
        counters[C_ALIGNED] = 1 if res[5] else 0
        status, est, rejected, healthy = res[8], res[9], res[11], res[12]
        counters[C_EKF_TIME_US] = t
        if rejected:
            for src in range(el.N_SOURCES):
                code = status[src]
                if code == _REJECTED[0] or code == _REJECTED[1] or code == _REJECTED[2]:
                    rej[src] += 1
        j = counters[C_NEXT_TARGET]  # target_at
        while j < pending_us.shape[0] and pending_us[j] <= t:
            target[:] = pending_targets[j]
            counters[C_HAS_TARGET] = 1
            j += 1
        counters[C_NEXT_TARGET] = j
        if counters[C_HAS_TARGET] == 0:
            target[0] = est[el.EST_ALPHA] if healthy else 0.0
            target[1] = 0.0
            target[2] = 0.0
        throttle = onboard[3]
        held_surfaces = onboard[0:3].copy()
        if not healthy:
            out = np.full(ct.N_OUTPUT, np.nan)
            out[_CMD0:_CMD1] = held_surfaces
            out[_VALID] = 0.0
        else:
            inp = controller_input(est, throttle, target, held_surfaces)
            ctrl, out = controller_step(kind, ctrl, inp, counters[C_HELD] > 1, law)
            if counters[C_HAS_TARGET] == 0:
                counters[C_HAS_TARGET] = 1  # the hold target is adopted
        counters[C_HELD] = 0 if out[_VALID] > 0.5 else counters[C_HELD] + 1
        cmd_rad = out[_CMD0:_CMD1]
        if not (np.isfinite(cmd_rad).all() and math.isfinite(throttle)):
            cmd_rad = held_surfaces
        onboard[0:3] = actuator_kernel(held_surfaces, cmd_rad, dt_s, actuator)
        flown = wire_command(cmd_rad, throttle, wc)
        phi, theta, psi = euler_from_quaternion(x[sl.QW], x[sl.QW + 1], x[sl.QW + 2], x[sl.QW + 3])
        rec_truth[k, 0] = tr[po.OUT_ALPHA]
        rec_truth[k, 1] = tr[po.OUT_BETA]
        rec_truth[k, 2] = phi
        rec_truth[k, 3] = theta
        rec_truth[k, 4] = psi
        rec_truth[k, 5:8] = x[sl.P : sl.R + 1]
        rec_truth[k, 8] = tr[po.OUT_AIRSPEED]
        rec_truth[k, 9] = -x[sl.DOWN]
        rec_target[k] = target
        rec_command[k] = flown[0:3]
        rec_surface[k] = x[_SURF0:_SURF1]
        rec_diag[k] = out
        if healthy:
            rec_est[k, 0:5] = est[0:5]
            rec_est[k, 5:8] = est[_EST_RATES : _EST_RATES + 3]
        command[:] = flown
        y, inside = advance_packed(x, command, t * 1e-6, step_s, n_sub, params, tables, engine)
        x[:] = y
        counters[C_TIME_US] = t + frame_us
        finite = np.isfinite(x).all()
        if not inside or not finite:
            return k, STOP_DIVERGED, ctrl
        tr[:] = po.compute_sensor_truth(
            x, command, counters[C_TIME_US] * 1e-6, params, tables, engine
        )
        s_next, ok = sample_packed(
            counters[C_TIME_US], x, tr, ss, sn, gps_t, gps_pv, counters[C_CURSOR:], z, sc, sp
        )
        if not ok:
            return k + 1, STOP_UNSUPPORTED, ctrl
        s[:] = s_next
    ekf[0][:] = nominal
    ekf[1][:] = cov
    ekf[2][:] = last_imu
    ekf[3][:] = history
    ekf[4][:] = air
    return k, STOP_DONE, ctrl


def ineligibility(law: FlightLaw, sensor_params: SensorParams, period_us: int) -> str | None:
    """Why :func:`fly_span` cannot fly the rest of this run (None: it can).

    Parameters
    ----------
    law : FlightLaw
        The run's flight law.
    sensor_params : SensorParams
        The plant's sensor models.
    period_us : int
        The control (frame) period, us.

    Returns
    -------
    str or None
        The reason the Python loop flies the whole run instead, or None.
    """
    law_fields = tuple(f.name for f in dataclasses.fields(law))
    if law_fields != KNOWN_LAW_FIELDS:
        return f"the flight law has fields {law_fields}, not {KNOWN_LAW_FIELDS}"
    if not isinstance(law.estimator, EkfParams):
        return f"the estimator is {type(law.estimator).__name__}, not the EKF"
    if law.controller not in ("tsmc", "baseline"):
        return f"controller {law.controller!r} has no compiled step"
    if law.autothrottle is not None:
        return "the autothrottle is on (it has no compiled step)"
    if sensor_params.imu.period_us != period_us:
        return "the IMU period is not the frame period"
    return None


def ready(state: FlightState, link: WireEquivalentLink, frame: PlantFrame) -> bool:
    """True once the Python loop may hand over: filter up, controller engaged, home known."""
    est = state.estimator
    return (
        isinstance(est, EkfState)
        and est.initialised
        and state.controller is not None
        and state.autothrottle is None
        and link.home is not None
        and not link.refused
        and len(frame.sensors.gps_pending) <= GPS_CAPACITY
        and len(dataclasses.fields(state)) == len(KNOWN_STATE_FIELDS)
    )


def _bounds() -> np.ndarray:
    names = [f"HIL_SENSOR.{n}" for n in ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro")]
    names += ["HIL_SENSOR.xmag", "HIL_SENSOR.ymag", "HIL_SENSOR.zmag"]
    names += ["HIL_SENSOR.temperature", "HIL_SENSOR.abs_pressure", "HIL_SENSOR.diff_pressure"]
    names += ["AOA_SSA.AOA", "AOA_SSA.SSA"]
    names += [f"HIL_GPS.{n}" for n in ("lat", "lon", "alt", "vn", "ve", "vd")]
    return np.array([(FIELD_BOUNDS[n].low, FIELD_BOUNDS[n].high) for n in names])


@dataclasses.dataclass
class CompiledEkfRun:
    """The compiled loop's inputs from the Python loop's state at hand-over, span by span."""

    kind: int  #: 0 TSMC, 1 baseline
    memory: tuple  #: :func:`fly_span`'s memory, updated in place
    records: tuple  #: (n, ...) records, rows before the hand-over filled by the caller
    fixed: tuple  #: fixed inputs

    def fly_span(self, k0: int, k1: int) -> tuple[int, int]:
        """Fly frames ``k0 .. k1 - 1``: (last frame flown or not flown, stop code)."""
        k, code, ctrl = fly_span(k0, k1, self.kind, self.memory, self.records, self.fixed)
        self.memory = (*self.memory[:-1], ctrl)
        return k, code

    @property
    def rejections(self) -> np.ndarray:
        """Samples rejected so far, per source (``Source`` order)."""
        return self.memory[9]  # type: ignore[no-any-return]


def handover(  # noqa: PLR0913 - the Python loop's whole state at hand-over
    k: int,
    n: int,
    setup_plant: PlantModel,
    law: FlightLaw,
    sensor_params: SensorParams,
    frame: PlantFrame,
    samples: SensorFrame,
    state: FlightState,
    schedule: TargetSchedule,
    link: WireEquivalentLink,
    command: ActuatorCommand,
    rng: np.random.Generator,
    records: tuple,
) -> CompiledEkfRun:
    """The compiled run that flies frames ``k .. n - 1`` on from the Python loop's state.

    Draws the noise of those frames from ``rng`` now (the samples of frame ``k`` were
    drawn by the Python loop).
    """
    plant = setup_plant
    period_us = int(round(law.dt_s * 1e6))
    ekf_state = state.estimator
    assert isinstance(ekf_state, EkfState)
    assert isinstance(law.estimator, EkfParams)
    sens = frame.sensors
    aircraft = frame.aircraft
    sc, sp = sensor_constants(sensor_params)
    packed = pack_sensors(sens)
    ss, sn, gps_t, gps_pv = packed.ss, packed.sn, packed.gps_t, packed.gps_pv
    time_us = aircraft.time_us
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    counters[C_TIME_US], counters[C_EKF_TIME_US] = time_us, ekf_state.time_us
    counters[C_HELD] = state.held_steps
    counters[C_ALIGNED] = int(ekf_state.gps_aligned)
    counters[C_CURSOR : C_CURSOR + N_CURSOR] = packed.cursor
    now, times, targets, has = schedule_arrays(schedule)
    counters[C_HAS_TARGET] = int(has)
    # draws: the samples of frames k + 1 .. n - 1 and the one after the last
    z = rng.standard_normal(draw_count(time_us + period_us, sn, sp, n - k))
    limits = link._limits  # noqa: SLF001 - the link's own normalisation
    o_m, o_n = earth_radii_m(link.origin.lat_deg)
    home = link.home
    assert home is not None
    h_m, h_n = earth_radii_m(home.lat_deg)
    wc = np.zeros(N_WC)
    wc[WC_LIMITS : WC_LIMITS + 3] = limits
    wc[WC_ORIGIN_LAT], wc[WC_ORIGIN_LON] = link.origin.lat_deg, link.origin.lon_deg
    wc[WC_ORIGIN_M] = o_m
    wc[WC_ORIGIN_NCOS] = o_n * math.cos(math.radians(link.origin.lat_deg))
    wc[WC_HOME_LAT], wc[WC_HOME_LON], wc[WC_HOME_M], wc[WC_HOME_N] = (
        home.lat_deg,
        home.lon_deg,
        h_m,
        h_n,
    )
    wc[WC_HOME_COS] = math.cos(math.radians(home.lat_deg))
    wc[WC_PA_PER_HPA], wc[WC_CELSIUS_ZERO] = PA_PER_HPA, CELSIUS_ZERO_K
    wc[WC_F32_MAX], wc[WC_MAX_AGE_US] = FLOAT32_MAX, MAX_SAMPLE_AGE_US
    truth_vec = compute_sensor_truth(
        aircraft.x, command.validated_array(), aircraft.time_s, *plant.packed
    )
    onboard = np.empty(4)
    onboard[0:3], onboard[3] = state.surfaces_rad, state.throttle_frac
    ekf_mem = (
        ekf_state.nominal.copy(),
        ekf_state.covariance.copy(),
        ekf_state.last_imu.copy(),
        ekf_state.history.copy(),
        ekf_state.air.copy(),
    )
    memory = (
        aircraft.x.copy(),
        truth_vec,
        raw_samples(samples),
        ss,
        sn,
        gps_t,
        gps_pv,
        counters,
        ekf_mem,
        np.array(ekf_state.rejections.as_tuple(), dtype=np.int64),
        onboard,
        now,
        np.array(state.controller, dtype=np.float64),
    )
    params, tables, engine = plant.packed
    fixed = (
        (params, tables, engine),
        (law.gains, law.model, law.morelli, law.actuator, law.dt_s),
        (times, targets),
        (plant.step_us * 1e-6, period_us // plant.step_us, period_us),
        (z, sc, sp),
        (wc, _bounds()),
        (law.estimator.packed, law.estimator.gyro_noise_density_rad_s_rt_hz**2),
    )
    return CompiledEkfRun(controller_kind(law), memory, records, fixed)
