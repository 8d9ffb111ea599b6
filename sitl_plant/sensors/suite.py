"""The sensor suite: its state, its parameters, and one frame of samples per call.

Each call of :func:`sample_sensors` is one frame, at the IMU rate: the IMU is read every
frame, every other sensor when the frame time reaches its next-due time (which then moves
on by exactly one period, so the schedule never drifts). Random numbers are drawn in a
fixed order, one generator call per frame: IMU, then magnetometer, barometer, pitot,
vanes and GPS, each only if due. So the same seed gives the same samples bit for bit.

The arithmetic is the compiled kernel the plant flies
(:func:`sitl_plant.sensors.compiled.sample_packed`); :func:`sample_sensors` is its typed
face: the suite's dataclass state and a :class:`~sitl_plant.messages.SensorTruth` in,
packed for the kernel, and the samples back as a :class:`~sitl_plant.messages.SensorFrame`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.messages import (
    BaroSample,
    FloatArray,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    SensorTruth,
    VaneSample,
)
from sitl_plant.sensors import compiled as sc
from sitl_plant.sensors.air_data import (
    BARO_DRAWS,
    PITOT_DRAWS,
    VANE_DRAWS,
    BaroParams,
    PitotParams,
    VaneParams,
    vane_lag_gain,
)
from sitl_plant.sensors.gps import GPS_DRAWS, GpsParams
from sitl_plant.sensors.imu import IMU_DRAWS, ImuParams
from sitl_plant.sensors.magnetometer import MAG_DRAWS, MagParams

#: Normal draws of :func:`initial_sensor_state`, in order: gyro bias (3), accel bias (3),
#: magnetometer bias (3), barometer bias, pitot bias, vane biases (alpha, beta).
INITIAL_DRAWS = 13


@dataclass(frozen=True, slots=True)
class SensorParams:
    """Parameters of every sensor of the suite, one record per sensor."""

    imu: ImuParams  #: gyros and accelerometers; their period is the frame period
    mag: MagParams  #: magnetometer
    baro: BaroParams  #: static pressure and temperature
    pitot: PitotParams  #: impact pressure
    vanes: VaneParams  #: alpha and beta vanes
    gps: GpsParams  #: GPS receiver

    def __post_init__(self) -> None:
        frame_us = self.imu.period_us
        for name in ("mag", "baro", "pitot", "vanes", "gps"):
            period_us = getattr(self, name).period_us
            if period_us % frame_us:
                raise ValueError(
                    f"{name} period {period_us} us is not a multiple of the "
                    f"IMU period {frame_us} us"
                )


@dataclass(frozen=True, slots=True)
class SensorSuiteState:
    """What the suite remembers between frames: biases, vane lags, fixes in flight, schedule."""

    gyro_bias_b_rad_s: FloatArray  #: (3,) gyro bias, rad/s, body FRD
    accel_bias_b_m_s2: FloatArray  #: (3,) accelerometer bias, m/s^2, body FRD
    mag_bias_b_gauss: FloatArray  #: (3,) magnetometer bias, gauss, body FRD
    baro_bias_pa: float  #: static-pressure bias, Pa
    pitot_bias_pa: float  #: impact-pressure bias, Pa
    vane_bias_alpha_rad: float  #: alpha-vane bias, rad
    vane_bias_beta_rad: float  #: beta-vane bias, rad
    vane_lag_alpha_rad: float  #: alpha-vane angle (lag output) at the next frame, rad
    vane_lag_beta_rad: float  #: beta-vane angle (lag output) at the next frame, rad
    gps_pending: tuple[GpsSample, ...]  #: fixes taken, not yet delivered, oldest first
    next_mag_us: int  #: time the next magnetometer sample is due, us
    next_baro_us: int  #: time the next barometer sample is due, us
    next_pitot_us: int  #: time the next pitot sample is due, us
    next_vanes_us: int  #: time the next vane sample is due, us
    next_gps_us: int  #: time the next GPS fix is due to be taken, us


def initial_sensor_state(
    truth: SensorTruth, params: SensorParams, rng: np.random.Generator
) -> SensorSuiteState:
    """The suite at switch-on: biases drawn, vanes at the true angles, every sensor due.

    Parameters
    ----------
    truth : SensorTruth
        True quantities at switch-on; every sensor is first due at ``truth.time_us``.
    params : SensorParams
        Parameters of the suite.
    rng : numpy.random.Generator
        Source of the turn-on biases (:data:`INITIAL_DRAWS` normal draws).

    Returns
    -------
    SensorSuiteState
        The state to pass to the first :func:`sample_sensors` call.
    """
    z = rng.standard_normal(INITIAL_DRAWS)
    z_baro, z_pitot, z_alpha, z_beta = z[9:13].tolist()
    t = truth.time_us
    vane_sigma = params.vanes.bias_sigma_rad
    return SensorSuiteState(
        gyro_bias_b_rad_s=params.imu.gyro_bias_sigma_rad_s * z[0:3],
        accel_bias_b_m_s2=params.imu.accel_bias_sigma_m_s2 * z[3:6],
        mag_bias_b_gauss=params.mag.bias_sigma_gauss * z[6:9],
        baro_bias_pa=params.baro.pressure_bias_sigma_pa * z_baro,
        pitot_bias_pa=params.pitot.bias_sigma_pa * z_pitot,
        vane_bias_alpha_rad=vane_sigma * z_alpha,
        vane_bias_beta_rad=vane_sigma * z_beta,
        vane_lag_alpha_rad=truth.alpha_rad,
        vane_lag_beta_rad=truth.beta_rad,
        gps_pending=(),
        next_mag_us=t,
        next_baro_us=t,
        next_pitot_us=t,
        next_vanes_us=t,
        next_gps_us=t,
    )


def sample_sensors(
    state: SensorSuiteState, truth: SensorTruth, params: SensorParams, rng: np.random.Generator
) -> tuple[SensorSuiteState, SensorFrame]:
    """One sensor frame at ``truth.time_us``: the IMU, and every other sensor that is due.

    Parameters
    ----------
    state : SensorSuiteState
        The suite after the previous frame (or :func:`initial_sensor_state`).
    truth : SensorTruth
        True quantities now. Calls are one IMU period (``params.imu.period_us``) apart:
        the bias walks and vane lags step by that period.
    params : SensorParams
        Parameters of the suite.
    rng : numpy.random.Generator
        Source of the noise; advanced by one ``standard_normal`` call per frame.

    Returns
    -------
    SensorSuiteState
        The suite for the next frame.
    SensorFrame
        The samples of this frame; each carries the time it was taken (a GPS fix the
        time it is valid for, one latency before it arrives).

    Raises
    ------
    ValueError
        If more GPS fixes would be in flight than the kernel's ring holds.
    """
    t = truth.time_us
    due = [
        t >= state.next_mag_us,
        t >= state.next_baro_us,
        t >= state.next_pitot_us,
        t >= state.next_vanes_us,
        t >= state.next_gps_us,
    ]
    draws = (MAG_DRAWS, BARO_DRAWS, PITOT_DRAWS, VANE_DRAWS, GPS_DRAWS)
    z = rng.standard_normal(IMU_DRAWS + sum(n for n, d in zip(draws, due, strict=True) if d))
    packed = pack_sensors(state)
    x, tr = truth_vectors(truth)
    s, ok = sc.sample_packed(t, x, tr, packed, z, *sensor_constants(params))
    if not ok:
        raise ValueError(f"more than {sc.GPS_CAPACITY} GPS fixes in flight at t = {t} us")
    return unpack_sensors(packed), samples_of(t, s)


def sensor_constants(params: SensorParams) -> tuple[np.ndarray, np.ndarray]:
    """The suite's constants ``sc`` (``SC_*``) and periods ``sp`` (``SP_*``, int64).

    Parameters
    ----------
    params : SensorParams
        The suite.

    Returns
    -------
    tuple of numpy.ndarray
        ``(sc, sp)``.
    """
    ip, mp, bp = params.imu, params.mag, params.baro
    pp, vp, gp = params.pitot, params.vanes, params.gps
    c = np.zeros(sc.N_SC)
    c[sc.SC_GYRO_SIGMA], c[sc.SC_ACCEL_SIGMA] = ip.gyro_sigma_rad_s, ip.accel_sigma_m_s2
    c[sc.SC_GYRO_WALK] = ip.gyro_bias_walk_rad_s_sqrt_s * math.sqrt(ip.period_s)
    c[sc.SC_ACCEL_WALK] = ip.accel_bias_walk_m_s2_sqrt_s * math.sqrt(ip.period_s)
    c[sc.SC_GYRO_RES], c[sc.SC_ACCEL_RES] = ip.gyro_resolution_rad_s, ip.accel_resolution_m_s2
    c[sc.SC_LEVER : sc.SC_LEVER + 3] = ip.lever_arm_b_m
    c[sc.SC_EARTH : sc.SC_EARTH + 3] = mp.earth_field_ned_gauss
    c[sc.SC_MAG_SIGMA] = mp.noise_sigma_gauss
    c[sc.SC_BARO_P_SIGMA] = bp.pressure_noise_sigma_pa
    c[sc.SC_BARO_T_SIGMA] = bp.temperature_noise_sigma_k
    c[sc.SC_PITOT_SIGMA], c[sc.SC_VANE_SIGMA] = pp.noise_sigma_pa, vp.noise_sigma_rad
    c[sc.SC_VANE_GAIN] = vane_lag_gain(ip.period_s, vp.time_constant_s)
    h_p, v_p = gp.position_horizontal_sigma_m, gp.position_vertical_sigma_m
    h_v, v_v = gp.velocity_horizontal_sigma_m_s, gp.velocity_vertical_sigma_m_s
    c[sc.SC_GPS_SIGMA : sc.SC_GPS_SIGMA + 6] = (h_p, h_p, v_p, h_v, h_v, v_v)
    periods = np.array(
        (
            ip.period_us,
            mp.period_us,
            bp.period_us,
            pp.period_us,
            vp.period_us,
            gp.period_us,
            gp.latency_us,
        ),
        dtype=np.int64,
    )
    return c, periods


def pack_sensors(state: SensorSuiteState) -> sc.PackedSensors:
    """The suite's state as arrays (the draws cursor at 0).

    Parameters
    ----------
    state : SensorSuiteState
        The suite's state; at most
        :data:`~sitl_plant.sensors.compiled.GPS_CAPACITY` fixes in flight.

    Returns
    -------
    sitl_plant.sensors.compiled.PackedSensors
        Fresh arrays.

    Raises
    ------
    ValueError
        If more fixes are in flight than the ring holds.
    """
    if len(state.gps_pending) > sc.GPS_CAPACITY:
        raise ValueError(
            f"{len(state.gps_pending)} GPS fixes in flight; the ring holds {sc.GPS_CAPACITY}"
        )
    ss = np.empty(sc.N_SS)
    ss[sc.SS_GYRO_BIAS : sc.SS_GYRO_BIAS + 3] = state.gyro_bias_b_rad_s
    ss[sc.SS_ACCEL_BIAS : sc.SS_ACCEL_BIAS + 3] = state.accel_bias_b_m_s2
    ss[sc.SS_MAG_BIAS : sc.SS_MAG_BIAS + 3] = state.mag_bias_b_gauss
    ss[sc.SS_BARO_BIAS], ss[sc.SS_PITOT_BIAS] = state.baro_bias_pa, state.pitot_bias_pa
    vane_bias = (state.vane_bias_alpha_rad, state.vane_bias_beta_rad)
    ss[sc.SS_VANE_BIAS], ss[sc.SS_VANE_BIAS + 1] = vane_bias
    ss[sc.SS_VANE_LAG], ss[sc.SS_VANE_LAG + 1] = state.vane_lag_alpha_rad, state.vane_lag_beta_rad
    sn = np.array(
        (
            state.next_mag_us,
            state.next_baro_us,
            state.next_pitot_us,
            state.next_vanes_us,
            state.next_gps_us,
        ),
        dtype=np.int64,
    )
    gps_t = np.zeros(sc.GPS_CAPACITY, dtype=np.int64)
    gps_pv = np.zeros((sc.GPS_CAPACITY, 6))
    for i, fix in enumerate(state.gps_pending):
        gps_t[i] = fix.time_us
        gps_pv[i, 0:3], gps_pv[i, 3:6] = fix.position_ned_m, fix.velocity_ned_m_s
    cursor = np.zeros(sc.N_CURSOR, dtype=np.int64)
    cursor[sc.CUR_GPS_COUNT] = len(state.gps_pending)
    return sc.PackedSensors(ss, sn, gps_t, gps_pv, cursor)


def unpack_sensors(packed: sc.PackedSensors) -> SensorSuiteState:
    """The suite's state from its arrays (:func:`pack_sensors` reversed).

    Parameters
    ----------
    packed : sitl_plant.sensors.compiled.PackedSensors
        The arrays.

    Returns
    -------
    SensorSuiteState
        The same numbers.
    """
    ss, sn, cur = packed.ss, packed.sn, packed.cursor
    head, count = int(cur[sc.CUR_GPS_HEAD]), int(cur[sc.CUR_GPS_COUNT])
    pending = []
    for j in range(count):
        slot = (head + j) % sc.GPS_CAPACITY
        pv = packed.gps_pv[slot]
        pending.append(GpsSample(int(packed.gps_t[slot]), pv[0:3].copy(), pv[3:6].copy()))
    vane_bias, vane_lag = ss[sc.SS_VANE_BIAS : sc.SS_VANE_BIAS + 2], ss[sc.SS_VANE_LAG :]
    return SensorSuiteState(
        ss[sc.SS_GYRO_BIAS : sc.SS_GYRO_BIAS + 3].copy(),
        ss[sc.SS_ACCEL_BIAS : sc.SS_ACCEL_BIAS + 3].copy(),
        ss[sc.SS_MAG_BIAS : sc.SS_MAG_BIAS + 3].copy(),
        float(ss[sc.SS_BARO_BIAS]),
        float(ss[sc.SS_PITOT_BIAS]),
        float(vane_bias[0]),
        float(vane_bias[1]),
        float(vane_lag[0]),
        float(vane_lag[1]),
        tuple(pending),
        *(int(v) for v in sn),
    )


def truth_of(time_us: int, x: np.ndarray, y: np.ndarray) -> SensorTruth:
    """The :class:`SensorTruth` of a packed state and its ``compute_sensor_truth`` vector.

    Parameters
    ----------
    time_us : int
        The state's time, us.
    x : numpy.ndarray
        The packed state (``dynamics.state_layout``).
    y : numpy.ndarray
        ``dynamics.outputs.compute_sensor_truth`` of it (its views are kept).

    Returns
    -------
    SensorTruth
        Attitude, rates and their derivative, specific force, position, velocity, air data.
    """
    return SensorTruth(
        time_us=time_us,
        quaternion_bn=x[sl.QW : sl.QZ + 1].copy(),
        omega_b_rad_s=x[sl.P : sl.R + 1].copy(),
        omega_dot_b_rad_s2=y[po.TRUTH_OMEGA_DOT],
        specific_force_b_m_s2=y[po.OUT_FX : po.OUT_FZ + 1],
        position_ned_m=x[sl.NORTH : sl.DOWN + 1].copy(),
        velocity_ned_m_s=y[po.TRUTH_V_NED],
        static_pressure_pa=float(y[po.OUT_P_STATIC]),
        temperature_k=float(y[po.TRUTH_TEMPERATURE]),
        mach=float(y[po.OUT_MACH]),
        airspeed_m_s=float(y[po.OUT_AIRSPEED]),
        alpha_rad=float(y[po.OUT_ALPHA]),
        beta_rad=float(y[po.OUT_BETA]),
    )


def truth_vectors(truth: SensorTruth) -> tuple[np.ndarray, np.ndarray]:
    """The packed state and truth vector the kernel reads (:func:`truth_of` reversed).

    Parameters
    ----------
    truth : SensorTruth
        True quantities.

    Returns
    -------
    tuple of numpy.ndarray
        ``(x, y)``: the state (only what the sensors read is set; the rest zero) and the
        ``compute_sensor_truth`` vector (NaN where no sensor reads).
    """
    x = np.zeros(sl.N_STATES)
    x[sl.QW : sl.QZ + 1] = truth.quaternion_bn
    x[sl.P : sl.R + 1] = truth.omega_b_rad_s
    x[sl.NORTH : sl.DOWN + 1] = truth.position_ned_m
    y = np.full(po.N_TRUTH, np.nan)
    y[po.TRUTH_OMEGA_DOT] = truth.omega_dot_b_rad_s2
    y[po.OUT_FX : po.OUT_FZ + 1] = truth.specific_force_b_m_s2
    y[po.TRUTH_V_NED] = truth.velocity_ned_m_s
    y[po.OUT_P_STATIC], y[po.TRUTH_TEMPERATURE] = truth.static_pressure_pa, truth.temperature_k
    y[po.OUT_MACH], y[po.OUT_AIRSPEED] = truth.mach, truth.airspeed_m_s
    y[po.OUT_ALPHA], y[po.OUT_BETA] = truth.alpha_rad, truth.beta_rad
    return x, y


def samples_of(time_us: int, s: np.ndarray) -> SensorFrame:
    """The :class:`SensorFrame` of the kernel's raw-sample vector (layout ``S_*``).

    Parameters
    ----------
    time_us : int
        The frame's time, us (every sample but a GPS fix is stamped with it).
    s : numpy.ndarray
        (N_S,) raw samples.

    Returns
    -------
    SensorFrame
        The same numbers; None for each sensor that did not sample.
    """
    t = int(time_us)

    def has(flag: int) -> bool:
        return bool(s[flag] > 0.0)

    def vec(start: int, n: int = 3) -> np.ndarray:
        return s[start : start + n].copy()

    imu = ImuSample(t, vec(sc.S_ACC), vec(sc.S_GYRO))
    mag = MagSample(t, vec(sc.S_MAG)) if has(sc.S_HAS_MAG) else None
    baro = None
    if has(sc.S_HAS_BARO):
        baro = BaroSample(t, float(s[sc.S_BARO_P]), float(s[sc.S_BARO_T]))
    pitot = PitotSample(t, float(s[sc.S_PITOT])) if has(sc.S_HAS_PITOT) else None
    vanes = None
    if has(sc.S_HAS_VANES):
        vanes = VaneSample(t, float(s[sc.S_VANES]), float(s[sc.S_VANES + 1]))
    gps = None
    if has(sc.S_HAS_GPS):
        gps = GpsSample(int(s[sc.S_GPS_T]), vec(sc.S_GPS_P), vec(sc.S_GPS_V))
    return SensorFrame(t, imu, mag, baro, pitot, vanes, gps)
