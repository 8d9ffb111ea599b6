"""Flat-array layouts of the EKF: the one definition of every index.

Two kinds live here. The state vectors the filter's algebra works on (nominal ``NOM_*``,
error ``ERR_*``, which also index the covariance and the Jacobians; estimate ``EST_*``;
GPS-delay history ``HIST_*``) are read through these named slices. The packed
parameters ``PR_*`` and sensor frame ``MZ_*`` exist only to cross into compiled code:
:mod:`autopilot.estimation.packing` packs and unpacks them, and the kernels read the
records (``KernelParams``, ``FrameSamples``) by name. The typed dataclasses in
``types.py`` are the named view at the boundary.

Nominal state (``N_NOMINAL`` = 23): attitude quaternion body->NED ``[w, x, y, z]``,
velocity NED (m/s), position NED (m), gyro bias (rad/s, FRD), accelerometer bias
(m/s^2, FRD), wind NED (m/s, the air mass's velocity over ground), baro altitude bias (m,
``h_baro = h + b_h``), magnetometer bias (gauss, FRD: the calibration residual).

Error state (``N_ERROR`` = 22): the same quantities with the attitude as a body-frame
rotation vector ``dtheta`` (``q_true = q (x) Exp(dtheta)``), so the quaternion itself is
never in the covariance.
"""

from __future__ import annotations

import enum

# ---------------------------------------------------------------- nominal state
NOM_Q = slice(0, 4)  #: attitude quaternion body->NED [w, x, y, z]
NOM_V = slice(4, 7)  #: velocity, m/s, NED
NOM_P = slice(7, 10)  #: position, m, NED (down = -altitude MSL)
NOM_BG = slice(10, 13)  #: gyro bias, rad/s, FRD
NOM_BA = slice(13, 16)  #: accelerometer bias, m/s^2, FRD
NOM_WIND = slice(16, 19)  #: wind, m/s, NED
NOM_BH = 19  #: baro altitude bias, m
NOM_BM = slice(20, 23)  #: magnetometer bias, gauss, FRD
N_NOMINAL = 23

# ---------------------------------------------------------------- error state
ERR_TH = slice(0, 3)  #: attitude error, rad, body frame
ERR_V = slice(3, 6)  #: velocity error, m/s, NED
ERR_P = slice(6, 9)  #: position error, m, NED
ERR_BG = slice(9, 12)  #: gyro-bias error, rad/s
ERR_BA = slice(12, 15)  #: accelerometer-bias error, m/s^2
ERR_WIND = slice(15, 18)  #: wind error, m/s, NED
ERR_BH = 18  #: baro-bias error, m
ERR_BM = slice(19, 22)  #: magnetometer-bias error, gauss
N_ERROR = 22

# ---------------------------------------------------------------- packed parameters
PR_GRAVITY = 0  #: m/s^2
PR_FIELD = slice(1, 4)  #: earth field, gauss, NED
PR_GYRO_NOISE, PR_ACCEL_NOISE = 4, 5  #: white-noise densities, SI/sqrt(Hz)
PR_GYRO_WALK, PR_ACCEL_WALK = 6, 7  #: bias random walks, SI/sqrt(s)
PR_WIND_WALK_H, PR_WIND_WALK_V, PR_BARO_WALK = 8, 9, 10  #: m/s/sqrt(s), m/sqrt(s)
PR_GPS_POS_H, PR_GPS_POS_V, PR_GPS_VEL_H, PR_GPS_VEL_V = 11, 12, 13, 14  #: m, m/s
PR_BARO_PA, PR_MAG, PR_PITOT_PA, PR_VANE = 15, 16, 17, 18  #: Pa, gauss, Pa, rad
PR_GATE = slice(19, 26)  #: NIS gate by measurement dimension 0..6 (index = dimension)
PR_POS_RESET_SIGMA_M = 26  #: position sigma after the first-fix reset, m
PR_BARO_BIAS_SIGMA_M = 27  #: baro-bias sigma after the first-fix reset, m
PR_MAG_WALK = 28  #: magnetometer-bias random walk, gauss/sqrt(s)
PR_BARO_T_SIGMA = 29  #: baro temperature noise, K (enters the pitot prediction)
PR_VANE_TAU = 30  #: vane lag time constant, s
N_PARAMS = 31

# ---------------------------------------------------------------- packed sensor frame
MZ_GYRO = slice(0, 3)  #: rad/s, FRD
MZ_ACCEL = slice(3, 6)  #: specific force, m/s^2, FRD
MZ_MAG = slice(6, 9)  #: gauss, FRD
MZ_BARO_P, MZ_BARO_T = 9, 10  #: Pa, K
MZ_PITOT = 11  #: impact pressure, Pa
MZ_VANES = slice(12, 14)  #: alpha, beta, rad
MZ_GPS_P = slice(14, 17)  #: m, NED
MZ_GPS_V = slice(17, 20)  #: m/s, NED
MZ_GPS_AGE = 20  #: frame time minus fix time, s
N_MEAS = 21


SRC_GPS, SRC_BARO, SRC_MAG, SRC_PITOT, SRC_VANES, SRC_IMU = 0, 1, 2, 3, 4, 5
ST_ABSENT, ST_ACCEPTED, ST_REJECTED_GATE = 0, 1, 2
ST_REJECTED_NONFINITE, ST_REJECTED_STALE, ST_RESET = 3, 4, 5


class Source(enum.IntEnum):
    """Sensor sources; the aiding ones in the order they are fused within one frame."""

    GPS = SRC_GPS
    BARO = SRC_BARO
    MAG = SRC_MAG
    PITOT = SRC_PITOT
    VANES = SRC_VANES
    IMU = SRC_IMU  #: not fused; a non-finite IMU sample is rejected and the last one held


N_SOURCES = 6
#: Innovations of each source (its measurement dimension) in the diagnostics, by source
INNOV_SLICE = (slice(0, 6), slice(6, 7), slice(7, 10), slice(10, 11), slice(11, 13), slice(13, 13))
INNOV_START = tuple(s.start for s in INNOV_SLICE)  #: first innovation index, by source
N_INNOV = 13


class FusionStatus(enum.IntEnum):
    """What happened to a source's sample in one frame."""

    ABSENT = ST_ABSENT  #: no new sample in the frame
    ACCEPTED = ST_ACCEPTED  #: fused
    REJECTED_GATE = ST_REJECTED_GATE  #: normalised innovation squared above the gate
    REJECTED_NONFINITE = ST_REJECTED_NONFINITE  #: the sample or its prediction is NaN/inf
    REJECTED_STALE = ST_REJECTED_STALE  #: GPS fix older than the kept history
    RESET = ST_RESET  #: first GPS fix: the position was reset to it (no gate)


# ---------------------------------------------------------------- estimate vector
EST_ALPHA, EST_BETA, EST_PHI, EST_THETA, EST_PSI = 0, 1, 2, 3, 4
EST_RATES = slice(5, 8)  #: p, q, r, rad/s
EST_AIRSPEED, EST_ALTITUDE, EST_QBAR = 8, 9, 10
N_EST = 11

# ---------------------------------------------------------------- GPS-delay history
HIST_TIME = 0  #: time of the row, us
HIST_DP = slice(1, 4)  #: position propagated from that time to now, m, NED
HIST_DV = slice(4, 7)  #: velocity propagated from that time to now, m/s, NED
N_HIST_COLS = 7
