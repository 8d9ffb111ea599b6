"""The wire conventions both codecs share, against published and hand-computed values."""

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from simlink import wire


def test_wgs84_and_standard_gravity_are_the_published_values():
    # WGS-84 (NIMA TR8350.2): a = 6378137 m, e^2 = 6.69437999014e-3; g0 = 9.80665 (CGPM 1901)
    assert wire.WGS84_A_M == 6378137.0
    assert wire.WGS84_E2 == 6.69437999014e-3
    assert wire.STANDARD_GRAVITY_M_S2 == 9.80665
    assert (wire.PA_PER_HPA, wire.CELSIUS_ZERO_K) == (100.0, 273.15)
    assert (wire.N_SURFACES, wire.THROTTLE_CHANNEL) == (3, 3)


def test_earth_radii_at_the_equator_and_the_pole():
    a, e2 = 6378137.0, 6.69437999014e-3
    # equator: M = a (1 - e^2), N = a; pole: M = N = a / sqrt(1 - e^2)
    assert wire.earth_radii_m(0.0) == pytest.approx((6335439.327, 6378137.0), abs=1e-3)
    assert wire.earth_radii_m(0.0)[0] == pytest.approx(a * (1 - e2), rel=1e-15)
    pole = a / math.sqrt(1 - e2)
    assert wire.earth_radii_m(90.0) == pytest.approx((pole, pole), rel=1e-12)


def test_clip_int_rounds_saturates_and_zeroes_nan():
    assert wire.clip_int(2.4, 0, 10) == 2
    assert wire.clip_int(-40000.0, -32767, 32767) == -32767
    assert wire.clip_int(1e12, 0, 65534) == 65534
    assert wire.clip_int(math.nan, -5, 5) == 0


@pytest.mark.parametrize(("lat", "lon"), [(90.0, 0.0), (-90.0, 0.0), (0.0, 180.5), (math.nan, 0)])
def test_a_geodetic_origin_off_the_globe_is_refused(lat, lon):
    with pytest.raises(ValueError, match="origin l"):
        wire.GeoOrigin(lat, lon)


def test_expect_message_refuses_another_type():
    msg = stock.MAVLink_heartbeat_message(0, 0, 0, 0, 0, 3)
    wire.expect_message(msg, stock.MAVLINK_MSG_ID_HEARTBEAT)
    with pytest.raises(TypeError, match="expected MAVLink message id 93, got HEARTBEAT"):
        wire.expect_message(msg, 93)
