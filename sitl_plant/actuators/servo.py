"""Control-surface actuator: first-order lag with position and rate limits.

The commanded deflection is first clipped to the position limit, then the surface moves
towards it at ``bandwidth * error``, clipped to the rate limit. Because the target is
inside the limits, the surface never leaves them.

References
----------
Stevens & Lewis, App. A.4: lag 1/(0.0495 s + 1), i.e. 20.2 rad/s; elevator +-25 deg,
60 deg/s; aileron +-21.5 deg, 80 deg/s; rudder +-30 deg, 120 deg/s.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True, error_model="numpy")
def servo_rate_rad_s(
    command_rad: float,
    position_rad: float,
    limit_rad: float,
    rate_limit_rad_s: float,
    bandwidth_rad_s: float,
) -> float:
    """Surface rate for a commanded deflection.

    Parameters
    ----------
    command_rad : float
        Commanded deflection, rad.
    position_rad : float
        Actual deflection, rad.
    limit_rad : float
        Position limit (symmetric), rad.
    rate_limit_rad_s : float
        Rate limit, rad/s.
    bandwidth_rad_s : float
        First-order lag bandwidth, rad/s.

    Returns
    -------
    float
        d(deflection)/dt, rad/s.
    """
    target = min(max(command_rad, -limit_rad), limit_rad)
    rate = bandwidth_rad_s * (target - position_rad)
    return min(max(rate, -rate_limit_rad_s), rate_limit_rad_s)
