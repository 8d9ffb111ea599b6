"""Typed state, parameters and diagnostics of the EKF (named views of ``layout.py``).

``EkfParams.packed`` is the flat copy of its :class:`~autopilot.estimation.packing.KernelParams`
that the compiled entry takes.

``step(state, frame, params) -> (state, estimate, diagnostics)`` takes and returns these
frozen dataclasses. The arrays in a state are new in every step and the filter never
writes to the ones it is given; callers must not write to them either.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.special import gammaincinv

from autopilot.errors import FieldError, Interval, check_range
from autopilot.estimation.layout import INNOV_SLICE, N_INNOV, N_SOURCES, FusionStatus, Source
from autopilot.estimation.packing import KernelParams, pack_params
from autopilot.messages import FloatArray, SensorFrame

IntArray = npt.NDArray[np.int64]

_POSITIVE = (
    "gyro_noise_density_rad_s_rt_hz",
    "accel_noise_density_m_s2_rt_hz",
    "gps_position_horizontal_sigma_m",
    "gps_position_vertical_sigma_m",
    "gps_velocity_horizontal_sigma_m_s",
    "gps_velocity_vertical_sigma_m_s",
    "baro_pressure_sigma_pa",
    "mag_sigma_gauss",
    "pitot_sigma_pa",
    "vane_sigma_rad",
    "initial_tilt_sigma_rad",
    "initial_heading_sigma_rad",
    "initial_velocity_sigma_m_s",
    "initial_position_sigma_m",
    "initial_gyro_bias_sigma_rad_s",
    "initial_accel_bias_sigma_m_s2",
    "initial_wind_sigma_m_s",
    "initial_baro_bias_sigma_m",
    "initial_mag_bias_sigma_gauss",
    "steady_specific_force_error_m_s2",
    "steady_rate_rad_s",
)
_NON_NEGATIVE = (
    "gyro_bias_walk_rad_s_rt_s",
    "accel_bias_walk_m_s2_rt_s",
    "wind_walk_horizontal_m_s_rt_s",
    "wind_walk_vertical_m_s_rt_s",
    "baro_bias_walk_m_rt_s",
    "mag_bias_walk_gauss_rt_s",
    "baro_temperature_sigma_k",
)


def _readonly(values: object, shape: tuple[int, ...], name: str) -> FloatArray:
    try:
        arr = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise FieldError(name, values, f"must be numbers of shape {shape}") from None
    if arr.shape != shape:
        raise FieldError(name, values, f"must have shape {shape}", got=f"shape {arr.shape}")
    arr.setflags(write=False)
    return arr


def chi2_quantile(probability: float, dof: int) -> float:
    """The chi-squared quantile of a probability: ``scipy.stats.chi2.ppf(probability, dof)``.

    Computed as scipy.stats computes it, 2 gammaincinv(dof / 2, probability), to the last
    bit, without importing ``scipy.stats`` (about a second of every process's start-up).

    Parameters
    ----------
    probability : float
        In (0, 1).
    dof : int
        Degrees of freedom, >= 1.

    Returns
    -------
    float
        The NIS below which a sample falls with that probability.
    """
    return float(2 * gammaincinv(dof / 2, probability))


@dataclass(frozen=True, slots=True)
class EkfParams:
    """Noise model, gates and constants of the EKF (SI units, rad)."""

    gravity_m_s2: float  #: gravity along NED down, m/s^2, [9.7, 9.9]
    earth_field_ned_gauss: FloatArray  #: (3,) earth magnetic field, gauss, NED, |m| (0.1, 1)
    gyro_noise_density_rad_s_rt_hz: float  #: gyro white noise, rad/s/sqrt(Hz), > 0
    accel_noise_density_m_s2_rt_hz: float  #: accel white noise, m/s^2/sqrt(Hz), > 0
    gyro_bias_walk_rad_s_rt_s: float  #: gyro-bias random walk, rad/s/sqrt(s), >= 0
    accel_bias_walk_m_s2_rt_s: float  #: accel-bias random walk, m/s^2/sqrt(s), >= 0
    wind_walk_horizontal_m_s_rt_s: float  #: wind random walk north/east, m/s/sqrt(s), >= 0
    wind_walk_vertical_m_s_rt_s: float  #: wind random walk down, m/s/sqrt(s), >= 0
    baro_bias_walk_m_rt_s: float  #: baro altitude-bias random walk, m/sqrt(s), >= 0
    mag_bias_walk_gauss_rt_s: float  #: magnetometer-bias random walk, gauss/sqrt(s), >= 0
    gps_position_horizontal_sigma_m: float  #: GPS north/east noise, m, > 0
    gps_position_vertical_sigma_m: float  #: GPS down noise, m, > 0
    gps_velocity_horizontal_sigma_m_s: float  #: GPS north/east velocity noise, m/s, > 0
    gps_velocity_vertical_sigma_m_s: float  #: GPS down velocity noise, m/s, > 0
    baro_pressure_sigma_pa: float  #: static-pressure noise, Pa, > 0
    baro_temperature_sigma_k: float  #: air-temperature noise, K, >= 0
    mag_sigma_gauss: float  #: magnetometer noise per axis, gauss, > 0
    pitot_sigma_pa: float  #: impact-pressure noise, Pa, > 0
    vane_sigma_rad: float  #: alpha and beta vane noise, rad, > 0
    vane_time_constant_s: float  #: first-order lag of the vanes, s, [0, 0.5]
    gate_probability: float  #: chi-square gate quantile of the NIS, (0.5, 1)
    history_length: int  #: IMU steps kept to align delayed GPS fixes, [8, 4096]
    initial_tilt_sigma_rad: float  #: roll/pitch sigma at initialisation, rad, > 0
    initial_heading_sigma_rad: float  #: heading sigma at initialisation, rad, > 0
    initial_velocity_sigma_m_s: float  #: velocity sigma per axis at initialisation, m/s, > 0
    initial_position_sigma_m: float  #: position sigma per axis at initialisation, m, > 0
    initial_gyro_bias_sigma_rad_s: float  #: gyro-bias sigma, rad/s, > 0
    initial_accel_bias_sigma_m_s2: float  #: accel-bias sigma, m/s^2, > 0
    initial_wind_sigma_m_s: float  #: wind sigma per axis, m/s, > 0
    initial_baro_bias_sigma_m: float  #: baro altitude-bias sigma, m, > 0
    initial_mag_bias_sigma_gauss: float  #: magnetometer-bias sigma per axis, gauss, > 0
    steady_specific_force_error_m_s2: float  #: sensor start needs | |f| - g | below, m/s^2, > 0
    steady_rate_rad_s: float  #: sensor start needs |omega| below this, rad/s, > 0
    gates_nis: FloatArray = field(init=False, repr=False, compare=False)  #: (7,) by dimension
    #: (N_PARAMS,) the kernels' KernelParams, flat (autopilot.estimation.packing)
    packed: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_range(
            "gravity_m_s2", self.gravity_m_s2, Interval(9.7, 9.9, low_closed=True, unit="m/s^2")
        )
        earth = _readonly(self.earth_field_ned_gauss, (3,), "earth_field_ned_gauss")
        norm = float(np.linalg.norm(earth))
        if not 0.1 < norm < 1.0:
            raise FieldError(
                "earth_field_ned_gauss",
                norm,
                "must have a norm in (0.1, 1) gauss",
                got=f"{list(map(float, earth))} (norm {norm:.4g})",
            )
        object.__setattr__(self, "earth_field_ned_gauss", earth)
        for name in _POSITIVE:
            check_range(name, getattr(self, name), Interval(0.0))
        for name in _NON_NEGATIVE:
            check_range(name, getattr(self, name), Interval(0.0, low_closed=True))
        check_range(
            "vane_time_constant_s",
            self.vane_time_constant_s,
            Interval(0.0, 0.5, low_closed=True, unit="s"),
        )
        check_range(
            "gate_probability", self.gate_probability, Interval(0.5, 1.0, high_closed=False)
        )
        check_range("history_length", self.history_length, Interval(8.0, 4096.0, low_closed=True))
        gates = np.array([0.0] + [chi2_quantile(self.gate_probability, d) for d in range(1, 7)])
        gates.setflags(write=False)
        object.__setattr__(self, "gates_nis", gates)
        object.__setattr__(self, "packed", self._pack(gates))

    def _pack(self, gates: FloatArray) -> FloatArray:
        return pack_params(
            KernelParams(
                gravity_m_s2=self.gravity_m_s2,
                earth_field_ned_gauss=self.earth_field_ned_gauss,
                gyro_noise_density=self.gyro_noise_density_rad_s_rt_hz,
                accel_noise_density=self.accel_noise_density_m_s2_rt_hz,
                gyro_bias_walk=self.gyro_bias_walk_rad_s_rt_s,
                accel_bias_walk=self.accel_bias_walk_m_s2_rt_s,
                wind_walk_horizontal=self.wind_walk_horizontal_m_s_rt_s,
                wind_walk_vertical=self.wind_walk_vertical_m_s_rt_s,
                baro_bias_walk=self.baro_bias_walk_m_rt_s,
                gps_position_horizontal_sigma_m=self.gps_position_horizontal_sigma_m,
                gps_position_vertical_sigma_m=self.gps_position_vertical_sigma_m,
                gps_velocity_horizontal_sigma_m_s=self.gps_velocity_horizontal_sigma_m_s,
                gps_velocity_vertical_sigma_m_s=self.gps_velocity_vertical_sigma_m_s,
                baro_pressure_sigma_pa=self.baro_pressure_sigma_pa,
                mag_sigma_gauss=self.mag_sigma_gauss,
                pitot_sigma_pa=self.pitot_sigma_pa,
                vane_sigma_rad=self.vane_sigma_rad,
                gate_nis=gates,
                position_reset_sigma_m=self.gps_position_horizontal_sigma_m,
                baro_bias_reset_sigma_m=self.initial_baro_bias_sigma_m,
                mag_bias_walk=self.mag_bias_walk_gauss_rt_s,
                baro_temperature_sigma_k=self.baro_temperature_sigma_k,
                vane_time_constant_s=self.vane_time_constant_s,
            )
        )


@dataclass(frozen=True, slots=True)
class RejectionCounts:
    """Samples rejected so far (gate, non-finite or stale), per aiding source."""

    gps: int = 0  #: GPS fixes rejected
    baro: int = 0  #: baro samples rejected
    mag: int = 0  #: magnetometer samples rejected
    pitot: int = 0  #: pitot samples rejected
    vanes: int = 0  #: vane samples rejected
    imu: int = 0  #: IMU samples rejected (non-finite; the previous sample is held)

    def as_tuple(self) -> tuple[int, int, int, int, int, int]:
        """Return the counts in ``Source`` order."""
        return (self.gps, self.baro, self.mag, self.pitot, self.vanes, self.imu)

    def count(self, source: Source) -> int:
        """Return the count of one source.

        Parameters
        ----------
        source : Source
            The sensor source.

        Returns
        -------
        int
            Samples of that source rejected so far.
        """
        return self.as_tuple()[source]


@dataclass(frozen=True, slots=True)
class EkfState:
    """Memory of the EKF between frames (layouts in ``layout.py``)."""

    time_us: int  #: time the state is valid for, us
    nominal: FloatArray  #: (N_NOMINAL,) q, v, p, gyro/accel bias, wind, baro/mag bias
    covariance: FloatArray  #: (N_ERROR, N_ERROR) error-state covariance, SI^2
    last_imu: FloatArray  #: (6,) raw gyro rad/s and specific force m/s^2 of the last frame
    omega_b_rad_s: FloatArray  #: (3,) latest bias-corrected rates, rad/s, FRD
    air: FloatArray  #: (2,) last baro static pressure Pa, temperature K (NaN before one)
    history: FloatArray  #: (history_length, N_HIST_COLS) GPS-delay history, newest first
    rejections: RejectionCounts  #: samples rejected so far, per source
    initialised: bool  #: False until ``initial_state`` (or ``state_from_known``) ran
    gps_aligned: bool  #: True once the position was reset to (or known from) a GPS fix
    pending: SensorFrame | None = None  #: newest sample of each kind while not initialised


@dataclass(frozen=True, slots=True)
class EkfDiagnostics:
    """What each aiding source did in one frame: innovations, NIS and status."""

    innovations: FloatArray  #: (N_INNOV,) z - h(x) by source (``INNOV_SLICE``), SI; NaN absent
    nis: FloatArray  #: (N_SOURCES,) normalised innovation squared; NaN if absent
    status: IntArray  #: (N_SOURCES,) ``FusionStatus`` per source

    def innovation(self, source: Source) -> FloatArray:
        """Return the innovation of one source.

        Parameters
        ----------
        source : Source
            The sensor source.

        Returns
        -------
        numpy.ndarray
            ``z - h(x)`` of that source, in its measurement's SI unit (GPS: (6,) position m
            then velocity m/s, NED); NaN if the source had no sample; empty for the IMU.
        """
        return self.innovations[INNOV_SLICE[source]]

    def status_of(self, source: Source) -> FusionStatus:
        """Return what happened to the source's sample in this frame.

        Parameters
        ----------
        source : Source
            The sensor source.

        Returns
        -------
        FusionStatus
            Absent, accepted, reset, or the reason it was rejected.
        """
        return FusionStatus(int(self.status[source]))

    def accepted(self, source: Source) -> bool:
        """Return True if the source's sample was fused (or reset the position).

        Parameters
        ----------
        source : Source
            The sensor source.

        Returns
        -------
        bool
            Whether the status is ``ACCEPTED`` or ``RESET``.
        """
        return self.status_of(source) in (FusionStatus.ACCEPTED, FusionStatus.RESET)

    def rejected(self, source: Source) -> bool:
        """Return True if the source had a sample in this frame and it was not fused.

        Parameters
        ----------
        source : Source
            The sensor source.

        Returns
        -------
        bool
            Whether the sample was rejected by the gate, as non-finite or as stale.
        """
        return self.status_of(source) in (
            FusionStatus.REJECTED_GATE,
            FusionStatus.REJECTED_NONFINITE,
            FusionStatus.REJECTED_STALE,
        )


def empty_diagnostics() -> EkfDiagnostics:
    """Return diagnostics with every source absent."""
    return EkfDiagnostics(
        np.full(N_INNOV, np.nan), np.full(N_SOURCES, np.nan), np.zeros(N_SOURCES, dtype=np.int64)
    )


@dataclass(frozen=True, slots=True)
class KnownState:
    """A known flight state to start the EKF from (a trim point, a test's truth)."""

    time_us: int  #: time of the state, us
    attitude_q: FloatArray  #: (4,) body->NED quaternion [w, x, y, z]
    velocity_ned_m_s: FloatArray  #: (3,) velocity, m/s, NED
    position_ned_m: FloatArray  #: (3,) position, m, NED (down = -altitude MSL)
    wind_ned_m_s: FloatArray  #: (3,) wind, m/s, NED
    attitude_sigma_rad: float  #: attitude sigma per axis, rad, > 0
    velocity_sigma_m_s: float  #: velocity sigma per axis, m/s, > 0
    position_sigma_m: float  #: position sigma per axis, m, > 0
