"""Truth for the EKF tests: an analytic manoeuvring trajectory and sensor samples made from it.

Written independently of ``autopilot.estimation``: its own ISA, pitot formula and
rotations (scipy), so the filter is checked against physics, not against itself.

The trajectory is kinematic. Heading rate, airspeed, alpha, beta and the flight-path
term are smooth analytic functions of time (sinusoids, optionally faded in after a steady
start); the bank follows the heading rate as in a coordinated turn
(``tan phi = V psi' / g``); pitch is ``gamma + alpha cos phi``. Body rates come from the
Euler-angle rates, the air-relative velocity from V, alpha, beta;
``a_ned = R (omega x v_r + v_r')`` (constant wind) and ``f_b = R^T (a_ned - g_ned)``.
Heading and position are integrals (Simpson) on a grid 8x finer than the IMU's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.spatial.transform import Rotation

from autopilot.estimation.layout import (
    N_NOMINAL,
    NOM_BA,
    NOM_BG,
    NOM_BH,
    NOM_BM,
    NOM_P,
    NOM_Q,
    NOM_V,
    NOM_WIND,
)
from autopilot.estimation.types import KnownState
from autopilot.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    VaneSample,
)

G_M_S2 = 9.80665
IMU_PERIOD_US = 4000  #: 250 Hz
AIR_EVERY = 5  #: mag, baro, pitot, vanes at 50 Hz
GPS_EVERY = 25  #: 10 Hz
GPS_LATENCY_STEPS = 25  #: 0.1 s
EARTH_FIELD_NED_GAUSS = np.array([0.21, 0.0, 0.43])
SUBSTEPS = 8  #: position-integration points per IMU step


@dataclass(frozen=True)
class Manoeuvre:
    """Shape of the truth trajectory (SI, rad)."""

    airspeed_m_s: float = 200.0
    airspeed_amplitude_m_s: float = 5.0
    airspeed_period_s: float = 20.0
    bank_max_rad: float = math.radians(50.0)  #: peak bank of the turn reversals
    turn_period_s: float = 8.0  #: period of the heading-rate sinusoid
    alpha_mean_rad: float = math.radians(6.0)
    alpha_amplitude_rad: float = math.radians(4.0)  #: alpha in [2, 10] deg
    alpha_period_s: float = 5.0
    beta_amplitude_rad: float = math.radians(1.0)
    beta_period_s: float = 3.7
    gamma_amplitude_rad: float = math.radians(2.0)
    gamma_period_s: float = 13.0
    psi0_rad: float = 0.4
    altitude0_m: float = 4000.0
    wind_ned_m_s: tuple[float, float, float] = (8.0, -5.0, 0.0)
    onset_s: float | None = None  #: steady flight until then, manoeuvre after; None: always
    ramp_s: float = 2.0  #: duration of the smooth onset, s


def _envelope(t: np.ndarray, m: Manoeuvre) -> tuple[np.ndarray, np.ndarray]:
    """Quintic smooth step from 0 (before ``onset_s``) to 1 over ``ramp_s``; and its rate."""
    if m.onset_s is None:
        return np.ones_like(t), np.zeros_like(t)
    x = np.clip((t - m.onset_s) / m.ramp_s, 0.0, 1.0)
    return (6 * x**5 - 15 * x**4 + 10 * x**3, (30 * x**4 - 60 * x**3 + 30 * x**2) / m.ramp_s)


def _sine(
    t: np.ndarray, amp: float, period: float, env: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """``amp e(t) sin(w t)`` and its time derivative."""
    w = 2.0 * math.pi / period
    e, e_d = env
    return amp * e * np.sin(w * t), amp * (e_d * np.sin(w * t) + e * w * np.cos(w * t))


@dataclass(frozen=True)
class Truth:
    """Truth sampled at times ``t_s`` (arrays with time along axis 0)."""

    t_s: np.ndarray
    euler_rad: np.ndarray  #: (n, 3) phi, theta, psi
    rotation: Rotation  #: body -> NED
    omega_b_rad_s: np.ndarray
    force_b_m_s2: np.ndarray
    velocity_ned_m_s: np.ndarray
    position_ned_m: np.ndarray
    v_r_b_m_s: np.ndarray
    alpha_rad: np.ndarray
    beta_rad: np.ndarray
    airspeed_m_s: np.ndarray

    def quaternion(self, k: int) -> np.ndarray:
        """Return the body->NED quaternion [w, x, y, z] at sample k."""
        return self.rotation[k].as_quat(scalar_first=True)


def truth_at(t_s: np.ndarray, m: Manoeuvre) -> Truth:
    """Evaluate the trajectory on a uniform grid ``t_s`` from 0 (position left zero)."""
    env = _envelope(t_s, m)
    v, v_d = _sine(t_s, m.airspeed_amplitude_m_s, m.airspeed_period_s, env)
    v = v + m.airspeed_m_s
    turn_amp = G_M_S2 * math.tan(m.bank_max_rad) / m.airspeed_m_s
    psi_d, psi_dd = _sine(t_s, turn_amp, m.turn_period_s, env)
    psi = m.psi0_rad + cumulative_simpson(psi_d, x=t_s, initial=0.0)
    c = v * psi_d / G_M_S2
    phi = np.arctan(c)
    phi_d = (v_d * psi_d + v * psi_dd) / G_M_S2 / (1.0 + c * c)
    alpha, alpha_d = _sine(t_s, m.alpha_amplitude_rad, m.alpha_period_s, env)
    alpha = alpha + m.alpha_mean_rad
    beta, beta_d = _sine(t_s, m.beta_amplitude_rad, m.beta_period_s, env)
    gam, gam_d = _sine(t_s, m.gamma_amplitude_rad, m.gamma_period_s, env)
    theta = gam + alpha * np.cos(phi)
    theta_d = gam_d + alpha_d * np.cos(phi) - alpha * np.sin(phi) * phi_d
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    omega = np.stack(
        [phi_d - psi_d * st, theta_d * cp + psi_d * ct * sp, -theta_d * sp + psi_d * ct * cp],
        axis=1,
    )
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    unit = np.stack([ca * cb, sb, sa * cb], axis=1)
    d_unit = np.stack(
        [-sa * cb * alpha_d - ca * sb * beta_d, cb * beta_d, ca * cb * alpha_d - sa * sb * beta_d],
        axis=1,
    )
    v_r = v[:, None] * unit
    v_r_d = v_d[:, None] * unit + v[:, None] * d_unit
    rot = Rotation.from_euler("ZYX", np.stack([psi, theta, phi], axis=1))
    g_b = rot.inv().apply(np.array([0.0, 0.0, G_M_S2]))
    force = np.cross(omega, v_r) + v_r_d - g_b
    vel = rot.apply(v_r) + np.asarray(m.wind_ned_m_s)
    return Truth(
        t_s,
        np.stack([phi, theta, psi], axis=1),
        rot,
        omega,
        force,
        vel,
        np.zeros_like(vel),
        v_r,
        alpha,
        beta,
        v,
    )


def flight(duration_s: float, m: Manoeuvre = Manoeuvre()) -> Truth:
    """Truth on the IMU grid, with the position integrated from the velocity."""
    n = round(duration_s * 1e6 / IMU_PERIOD_US) + 1
    fine_t = np.arange((n - 1) * SUBSTEPS + 1) * (IMU_PERIOD_US * 1e-6 / SUBSTEPS)
    fine = truth_at(fine_t, m)
    pos = cumulative_simpson(fine.velocity_ned_m_s, x=fine_t, axis=0, initial=0.0)
    pos = pos + np.array([0.0, 0.0, -m.altitude0_m])
    k = slice(None, None, SUBSTEPS)
    return Truth(
        fine_t[k],
        fine.euler_rad[k],
        fine.rotation[k],
        fine.omega_b_rad_s[k],
        fine.force_b_m_s2[k],
        fine.velocity_ned_m_s[k],
        pos[k],
        fine.v_r_b_m_s[k],
        fine.alpha_rad[k],
        fine.beta_rad[k],
        fine.airspeed_m_s[k],
    )


# ---------------------------------------------------------------- sensors
def isa(altitude_m: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """ISA troposphere: static pressure (Pa) and temperature (K)."""
    temp = 288.15 - 0.0065 * np.asarray(altitude_m)
    return 101325.0 * (temp / 288.15) ** (9.80665 / (287.05287 * 0.0065)), temp


def impact_pressure(airspeed_m_s: float, pressure_pa: float, temperature_k: float) -> float:
    """Subsonic isentropic pitot: q_c = p ((1 + 0.2 M^2)^3.5 - 1)."""
    mach = airspeed_m_s / math.sqrt(1.4 * 287.05287 * temperature_k)
    return pressure_pa * ((1.0 + 0.2 * mach * mach) ** 3.5 - 1.0)


@dataclass(frozen=True)
class SensorNoise:
    """Per-sample 1-sigma noise of the synthetic sensors (0 switches a sensor's noise off)."""

    gyro_rad_s: float = math.radians(0.03)
    accel_m_s2: float = 0.01
    mag_gauss: float = 0.002
    baro_pa: float = 2.0
    pitot_pa: float = 5.0
    vane_rad: float = math.radians(0.1)
    gps_position_m: tuple[float, float, float] = (0.5, 0.5, 1.0)
    gps_velocity_m_s: tuple[float, float, float] = (0.05, 0.05, 0.1)
    gyro_bias_rad_s: tuple[float, float, float] = tuple(
        math.radians(v) for v in (0.02, -0.015, 0.01)
    )
    accel_bias_m_s2: tuple[float, float, float] = (0.01, -0.008, 0.012)
    mag_bias_gauss: tuple[float, float, float] = (0.003, -0.003, 0.002)
    temperature_k: float = 0.2
    vane_time_constant_s: float = 0.02  #: first-order lag of the vanes

    @staticmethod
    def zero() -> SensorNoise:
        """Ideal sensors: no noise, no bias, no vane lag."""
        return SensorNoise(
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            (0.0,) * 3,
            (0.0,) * 3,
            (0.0,) * 3,
            (0.0,) * 3,
            (0.0,) * 3,
            0.0,
            0.0,
        )


@dataclass(frozen=True)
class FrameOptions:
    """Which samples the frames carry."""

    gps_outage_s: tuple[float, float] | None = None  #: no GPS fixes in [start, end)
    skip_first: int = 0  #: frames before this index are not built
    extra: dict = field(default_factory=dict)


def make_frames(
    truth: Truth, noise: SensorNoise, seed: int, options: FrameOptions = FrameOptions()
) -> list[SensorFrame]:
    """Sensor frames from the truth: IMU every step, air data at 50 Hz, GPS at 10 Hz."""
    rng = np.random.default_rng(seed)
    n = truth.t_s.size
    gyro = (
        truth.omega_b_rad_s
        + np.asarray(noise.gyro_bias_rad_s)
        + noise.gyro_rad_s * rng.standard_normal((n, 3))
    )
    accel = (
        truth.force_b_m_s2
        + np.asarray(noise.accel_bias_m_s2)
        + noise.accel_m_s2 * rng.standard_normal((n, 3))
    )
    field_b = truth.rotation.inv().apply(EARTH_FIELD_NED_GAUSS) + np.asarray(noise.mag_bias_gauss)
    p_s, temp = isa(-truth.position_ned_m[:, 2])
    vanes = _lagged(np.stack([truth.alpha_rad, truth.beta_rad], axis=1), noise.vane_time_constant_s)
    frames = []
    for k in range(options.skip_first, n):
        t_us = k * IMU_PERIOD_US
        imu = ImuSample(t_us, accel[k].copy(), gyro[k].copy())
        air = {}
        if k % AIR_EVERY == 0:
            z = rng.standard_normal(8)
            q_c = impact_pressure(truth.airspeed_m_s[k], p_s[k], temp[k])
            air = dict(
                mag=MagSample(t_us, field_b[k] + noise.mag_gauss * z[0:3]),
                baro=BaroSample(
                    t_us,
                    float(p_s[k] + noise.baro_pa * z[3]),
                    float(temp[k] + noise.temperature_k * z[7]),
                ),
                pitot=PitotSample(t_us, q_c + noise.pitot_pa * z[4]),
                vanes=VaneSample(
                    t_us,
                    float(vanes[k, 0] + noise.vane_rad * z[5]),
                    float(vanes[k, 1] + noise.vane_rad * z[6]),
                ),
            )
        gps = None
        t_s = k * IMU_PERIOD_US * 1e-6
        outage = options.gps_outage_s
        if (
            k % GPS_EVERY == 0
            and k >= GPS_LATENCY_STEPS
            and not (outage and outage[0] <= t_s < outage[1])
        ):
            j = k - GPS_LATENCY_STEPS
            z = rng.standard_normal(6)
            gps = GpsSample(
                j * IMU_PERIOD_US,
                truth.position_ned_m[j] + np.asarray(noise.gps_position_m) * z[0:3],
                truth.velocity_ned_m_s[j] + np.asarray(noise.gps_velocity_m_s) * z[3:6],
            )
        frames.append(SensorFrame(t_us, imu, gps=gps, **air))
    return frames


def _lagged(angles: np.ndarray, time_constant_s: float) -> np.ndarray:
    """First-order lag of the true angles, stepped at the IMU rate from rest at the start."""
    if time_constant_s <= 0.0:
        return angles
    gain = -math.expm1(-IMU_PERIOD_US * 1e-6 / time_constant_s)
    out = np.empty_like(angles)
    out[0] = angles[0]
    for k in range(1, angles.shape[0]):
        out[k] = out[k - 1] + gain * (angles[k - 1] - out[k - 1])
    return out


def attitude_error_rad(truth: Truth, k: int, q_est: np.ndarray) -> np.ndarray:
    """Body-frame rotation vector from the estimate to the truth, rad (3,)."""
    est = Rotation.from_quat(q_est, scalar_first=True)
    return (est.inv() * truth.rotation[k]).as_rotvec()


def wrap(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap an angle to (-pi, pi]."""
    return np.arctan2(np.sin(angle), np.cos(angle))


def random_nominal(rng: np.random.Generator) -> np.ndarray:
    """A flight-like nominal state: any attitude, 200 m/s mostly along body x, some wind."""
    x = np.zeros(N_NOMINAL)
    rot = Rotation.from_euler(
        "ZYX", [rng.uniform(-3, 3), rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0)]
    )
    x[NOM_Q] = rot.as_quat(scalar_first=True)
    wind = rng.normal(0.0, 8.0, 3)
    v_r_b = 200.0 * np.array([math.cos(0.1), 0.02, math.sin(0.1)]) + rng.normal(0, 5, 3)
    x[NOM_V] = rot.apply(v_r_b) + wind
    x[NOM_P] = [rng.normal(0, 1e3), rng.normal(0, 1e3), -4000.0]
    x[NOM_BG] = rng.normal(0, 1e-3, 3)
    x[NOM_BA] = rng.normal(0, 1e-2, 3)
    x[NOM_WIND] = wind
    x[NOM_BH] = rng.normal(0, 3.0)
    x[NOM_BM] = rng.normal(0, 3e-3, 3)
    return x


# ---------------------------------------------------------------- running the filter
def known_start(
    truth: Truth, attitude_offset_rad: float = 0.0, velocity_offset_m_s: float = 0.0
) -> KnownState:
    """The truth at t = 0, optionally offset, with sigmas that cover the offset."""
    rot = truth.rotation[0] * Rotation.from_rotvec(
        [attitude_offset_rad, -attitude_offset_rad, attitude_offset_rad]
    )
    return KnownState(
        time_us=0,
        attitude_q=rot.as_quat(scalar_first=True),
        velocity_ned_m_s=truth.velocity_ned_m_s[0] + velocity_offset_m_s,
        position_ned_m=truth.position_ned_m[0].copy(),
        wind_ned_m_s=np.array(Manoeuvre().wind_ned_m_s),
        attitude_sigma_rad=math.radians(0.5),
        velocity_sigma_m_s=1.0,
        position_sigma_m=1.0,
    )


@dataclass(frozen=True)
class Run:
    """What a filter run produced, one row per frame (NaN before initialisation)."""

    t_s: np.ndarray
    attitude_error_rad: np.ndarray  #: (n, 3) body-frame rotation vector, estimate -> truth
    euler_error_rad: np.ndarray  #: (n, 3) phi, theta, psi estimate minus truth, wrapped
    air_angle_error_rad: np.ndarray  #: (n, 2) alpha, beta
    rate_error_rad_s: np.ndarray  #: (n, 3)
    velocity_error_m_s: np.ndarray  #: (n, 3) truth minus estimate, NED
    nees: np.ndarray  #: (n,) NEES of [attitude error, velocity error] (6 dof)
    quat_norm_error: np.ndarray  #: (n,) | |q| - 1 |
    estimates: list
    diagnostics: list
    final_state: object


def run_filter(truth: Truth, frames: list[SensorFrame], state, params, first_index: int = 0) -> Run:
    """Step the EKF through the frames (frame i is truth sample first_index + i)."""
    from autopilot.estimation.ekf import step

    n = len(frames)
    att, eul, air, rates, vel = (np.full((n, d), np.nan) for d in (3, 3, 2, 3, 3))
    nees, qn = np.full(n, np.nan), np.full(n, np.nan)
    estimates, diagnostics = [], []
    for i, frame in enumerate(frames):
        k = first_index + i
        state, est, diag = step(state, frame, params)
        estimates.append(est)
        diagnostics.append(diag)
        if not state.initialised:
            continue
        q = state.nominal[NOM_Q]
        att[i] = attitude_error_rad(truth, k, q)
        eul[i] = wrap(np.array([est.phi_rad, est.theta_rad, est.psi_rad]) - truth.euler_rad[k])
        air[i] = [est.alpha_rad - truth.alpha_rad[k], est.beta_rad - truth.beta_rad[k]]
        rates[i] = est.omega_b_rad_s - truth.omega_b_rad_s[k]
        vel[i] = truth.velocity_ned_m_s[k] - state.nominal[NOM_V]
        err = np.concatenate([att[i], vel[i]])
        nees[i] = err @ np.linalg.solve(state.covariance[:6, :6], err)
        qn[i] = abs(float(np.linalg.norm(q)) - 1.0)
    t = truth.t_s[first_index : first_index + n]
    return Run(t, att, eul, air, rates, vel, nees, qn, estimates, diagnostics, state)


def rms(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Root mean square over the rows selected by mask, per column."""
    return np.sqrt(np.mean(values[mask] ** 2, axis=0))
