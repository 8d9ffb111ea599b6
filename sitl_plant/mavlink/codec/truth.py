"""Ground truth on the wire: ``HIL_STATE_QUATERNION``, for logs and evaluation only."""

from __future__ import annotations

from typing import Any

from simlink.wire import STANDARD_GRAVITY_M_S2, GeoOrigin, clip_int
from sitl_plant.mavlink.codec.air_data import equivalent_airspeed_m_s
from sitl_plant.mavlink.codec.wire import UINT16_UNKNOWN, int16, lat_lon_alt, mavlink
from sitl_plant.messages import SensorTruth


def encode_truth(
    truth: SensorTruth,
    origin: GeoOrigin,
    *,
    indicated_airspeed_m_s: float | None = None,
) -> mavlink.MAVLink_hil_state_quaternion_message:
    """Ground truth as ``HIL_STATE_QUATERNION`` (for logs and evaluation only).

    Parameters
    ----------
    truth : SensorTruth
        The true state.
    origin : GeoOrigin
        Latitude and longitude of the plant's NED origin.
    indicated_airspeed_m_s : float, optional
        Indicated (equivalent) airspeed, m/s. Default: the equivalent airspeed of the true
        state, V sqrt(rho / rho0) with rho = p / (R T).

    Returns
    -------
    MAVLink_hil_state_quaternion_message
        Quaternion w, x, y, z; rates rad/s; lat/lon 1e-7 deg; alt mm MSL; ``vx, vy, vz``
        north, east, down cm/s; airspeeds cm/s; ``xacc..zacc`` specific force in mG.
    """
    if indicated_airspeed_m_s is None:
        indicated_airspeed_m_s = equivalent_airspeed_m_s(truth)
    values = (
        truth.time_us,
        truth.quaternion_bn,
        truth.omega_b_rad_s,
        truth.position_ned_m,
        truth.velocity_ned_m_s,
        truth.airspeed_m_s,
        truth.specific_force_b_m_s2,
    )
    return _hil_state_quaternion(values, origin, indicated_airspeed_m_s)


def _hil_state_quaternion(
    values: tuple[Any, ...],
    origin: GeoOrigin,
    indicated_airspeed_m_s: float | None,
) -> mavlink.MAVLink_hil_state_quaternion_message:
    time_us, quaternion_bn, omega, position, velocity, airspeed_m_s, force = values
    lat, lon, alt = lat_lon_alt(position, origin)
    ias = airspeed_m_s if indicated_airspeed_m_s is None else indicated_airspeed_m_s
    to_mg = 1000.0 / STANDARD_GRAVITY_M_S2
    return mavlink.MAVLink_hil_state_quaternion_message(
        time_usec=int(time_us),
        attitude_quaternion=[float(q) for q in quaternion_bn],
        rollspeed=float(omega[0]),
        pitchspeed=float(omega[1]),
        yawspeed=float(omega[2]),
        lat=lat,
        lon=lon,
        alt=alt,
        vx=int16(100.0 * float(velocity[0])),
        vy=int16(100.0 * float(velocity[1])),
        vz=int16(100.0 * float(velocity[2])),
        ind_airspeed=clip_int(100.0 * ias, 0, UINT16_UNKNOWN),
        true_airspeed=clip_int(100.0 * airspeed_m_s, 0, UINT16_UNKNOWN),
        xacc=int16(to_mg * float(force[0])),
        yacc=int16(to_mg * float(force[1])),
        zacc=int16(to_mg * float(force[2])),
    )
