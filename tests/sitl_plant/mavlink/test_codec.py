"""Plant codec: sensor frames, truth and surfaces out, actuator controls in, through real bytes."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from sitl_plant.mavlink import codec
from sitl_plant.mavlink.codec import GeoOrigin
from sitl_plant.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    InvalidCommandError,
    MagSample,
    PitotSample,
    SensorFrame,
    SensorTruth,
    VaneSample,
)

LIMITS_RAD = np.radians([25.0, 21.5, 30.0])  # the plant's elevator, aileron, rudder limits
ORIGIN = GeoOrigin(lat_deg=47.3977, lon_deg=8.5456)
T_US = 4_000_000
F32 = dict(rel=1e-6, abs=1e-6)  # float32 on the wire

# Hand-computed WGS-84 radii: a = 6378137 m, e^2 = 0.00669437999014.
A, E2 = 6378137.0, 0.00669437999014


def wire(msg, sender=None):
    """Pack as the plant would, parse with a fresh stock parser; return (bytes, parsed)."""
    tx = sender or stock.MAVLink(None, srcSystem=1, srcComponent=stock.MAV_COMP_ID_USER1)
    frame = bytes(msg.pack(tx))
    rx = stock.MAVLink(None)
    rx.robust_parsing = True
    parsed = rx.parse_buffer(frame)
    assert parsed is not None and len(parsed) == 1
    assert parsed[0].get_type() == msg.get_type()
    return frame, parsed[0]


def full_frame(rng, time_us=T_US):
    return SensorFrame(
        time_us=time_us,
        imu=ImuSample(time_us, rng.normal(0, 5, 3) + [0, 0, -9.81], rng.normal(0, 0.3, 3)),
        mag=MagSample(time_us, rng.normal(0, 0.3, 3)),
        baro=BaroSample(time_us, 61640.2 + rng.normal(0, 5), 262.15 + rng.normal(0, 1)),
        pitot=PitotSample(time_us, 24000.0 + rng.normal(0, 50)),
        vanes=VaneSample(time_us, math.radians(2.659), math.radians(-0.3)),
        gps=GpsSample(
            time_us - 120_000, np.array([1234.5, -678.9, -4000.25]), np.array([199.5, 3.25, -1.5])
        ),
    )


def by_type(msgs):
    return {m.get_type(): m for m in msgs}


# ---------------------------------------------------------------- HIL_SENSOR
def test_every_message_of_a_frame_is_a_mavlink2_frame_and_hil_sensor_comes_last():
    """GIVEN a frame with every sensor WHEN encoded and packed THEN v2 frames, HIL_SENSOR last."""
    msgs = codec.encode_sensor_frame(full_frame(np.random.default_rng(1)), ORIGIN)
    assert [m.get_type() for m in msgs] == ["AOA_SSA", "HIL_GPS", "HIL_SENSOR"]
    for msg in msgs:
        frame, _ = wire(msg)
        assert frame[0] == 0xFD


@pytest.mark.parametrize(
    ("present", "bits"),
    [
        ((), 0x003F),
        (("mag",), 0x01FF),
        (("baro",), 0x003F | 512 | 2048 | 4096),
        (("pitot",), 0x003F | 1024),
        (("mag", "baro", "pitot"), 0x1FFF),
    ],
)
def test_fields_updated_has_exactly_the_bits_of_the_sensors_present(present, bits):
    """GIVEN a frame with some sensors WHEN encoded THEN fields_updated flags exactly those."""
    full = full_frame(np.random.default_rng(2))
    frame = SensorFrame(
        time_us=full.time_us, imu=full.imu, **{name: getattr(full, name) for name in present}
    )
    _, msg = wire(by_type(codec.encode_sensor_frame(frame, ORIGIN))["HIL_SENSOR"])
    assert msg.fields_updated == bits
    assert msg.id == 0


def test_hil_sensor_round_trips_within_float32():
    """GIVEN random full frames WHEN encoded, packed and parsed THEN values and units survive."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        frame = full_frame(rng)
        _, msg = wire(by_type(codec.encode_sensor_frame(frame, ORIGIN))["HIL_SENSOR"])
        assert msg.time_usec == frame.time_us
        np.testing.assert_allclose(
            [msg.xacc, msg.yacc, msg.zacc], frame.imu.specific_force_b_m_s2, rtol=1e-6
        )
        np.testing.assert_allclose(
            [msg.xgyro, msg.ygyro, msg.zgyro], frame.imu.omega_b_rad_s, rtol=1e-6
        )
        np.testing.assert_allclose(
            [msg.xmag, msg.ymag, msg.zmag], frame.mag.field_b_gauss, rtol=1e-6
        )
        assert msg.abs_pressure * 100.0 == pytest.approx(frame.baro.static_pressure_pa, rel=1e-6)
        assert msg.temperature + 273.15 == pytest.approx(frame.baro.temperature_k, abs=1e-4)
        assert msg.diff_pressure * 100.0 == pytest.approx(
            frame.pitot.differential_pressure_pa, rel=1e-6
        )
        assert msg.pressure_alt == pytest.approx(
            codec.pressure_altitude_m(frame.baro.static_pressure_pa), abs=1e-3
        )


@pytest.mark.parametrize(
    ("p_pa", "h_m"),
    [
        (101325.0, 0.0),
        (61640.2, 4000.0),
        (54019.9, 5000.0),
        (22632.1, 11000.0),
        (12044.6, 15000.0),
    ],
)
def test_pressure_altitude_matches_the_isa_table(p_pa, h_m):
    """GIVEN ISA 1976 pressures (geopotential heights) WHEN inverted THEN the table's heights."""
    assert codec.pressure_altitude_m(p_pa) == pytest.approx(h_m, abs=1.0)


def test_pressure_altitude_of_a_bad_pressure_is_nan():
    assert math.isnan(codec.pressure_altitude_m(0.0))
    assert math.isnan(codec.pressure_altitude_m(math.nan))


# ---------------------------------------------------------------- AOA_SSA
def test_aoa_ssa_carries_the_vanes_in_degrees_with_their_time():
    """GIVEN vanes sampled at the frame time WHEN encoded THEN AOA/SSA in deg and that time."""
    frame = full_frame(np.random.default_rng(4))
    _, msg = wire(by_type(codec.encode_sensor_frame(frame, ORIGIN))["AOA_SSA"])
    assert msg.time_usec == frame.vanes.time_us
    assert msg.AOA == pytest.approx(2.659, rel=1e-6)
    assert msg.SSA == pytest.approx(-0.3, rel=1e-6)


def test_sensors_absent_from_the_frame_send_no_message():
    frame = full_frame(np.random.default_rng(5))
    imu_only = SensorFrame(time_us=frame.time_us, imu=frame.imu)
    assert [m.get_type() for m in codec.encode_sensor_frame(imu_only, ORIGIN)] == ["HIL_SENSOR"]


# ---------------------------------------------------------------- HIL_GPS
def gps_msg(position_ned_m, velocity_ned_m_s=(0.0, 0.0, 0.0), origin=ORIGIN, fix_time=T_US):
    imu = ImuSample(T_US, np.zeros(3), np.zeros(3))
    frame = SensorFrame(
        time_us=T_US + 100_000,
        imu=imu,
        gps=GpsSample(
            fix_time, np.array(position_ned_m, dtype=float), np.array(velocity_ned_m_s, dtype=float)
        ),
    )
    return wire(by_type(codec.encode_sensor_frame(frame, origin))["HIL_GPS"])[1]


def test_one_km_north_is_1000_over_the_meridian_radius_at_the_equator():
    """GIVEN an origin on the equator WHEN 1 km north THEN dlat = 1000 / (a (1 - e^2)) rad."""
    msg = gps_msg([1000.0, 0.0, 0.0], origin=GeoOrigin(0.0, 0.0))
    expected_deg = math.degrees(1000.0 / (A * (1.0 - E2)))  # 0.00904369... deg
    assert msg.lat == round(expected_deg * 1e7) == 90437
    assert msg.lon == 0


def test_east_offsets_scale_with_the_prime_vertical_radius_and_cos_lat():
    """GIVEN an origin at 60 deg N WHEN 1 km east THEN dlon = 1000 / (N cos 60) rad."""
    msg = gps_msg([0.0, 1000.0, 0.0], origin=GeoOrigin(60.0, 10.0))
    prime_vertical = A / math.sqrt(1.0 - E2 * math.sin(math.radians(60.0)) ** 2)
    expected_deg = 10.0 + math.degrees(1000.0 / (prime_vertical * 0.5))
    assert msg.lat == 600_000_000
    assert msg.lon == round(expected_deg * 1e7)


def test_longitude_wraps_across_the_antimeridian():
    msg = gps_msg([0.0, 2000.0, 0.0], origin=GeoOrigin(0.0, 179.99))
    assert -1_800_000_000 <= msg.lon < -1_799_000_000


def test_hil_gps_fields_units_and_fix_time():
    """GIVEN a late fix WHEN encoded THEN its own (older) time, mm MSL, cm/s, cdeg, 3D fix."""
    msg = gps_msg([0.0, 0.0, -4000.2504], [3.0, 4.0, -1.5], fix_time=T_US - 120_000)
    assert msg.time_usec == T_US - 120_000
    assert msg.alt == 4_000_250
    assert (msg.vn, msg.ve, msg.vd, msg.vel) == (300, 400, -150, 500)
    assert msg.cog == round(math.degrees(math.atan2(4.0, 3.0)) * 100)
    assert msg.fix_type == 3
    assert msg.satellites_visible == codec.NOMINAL_GPS_QUALITY.satellites_visible
    assert (msg.eph, msg.epv) == (80, 120)


@pytest.mark.parametrize(
    ("v_ned", "cog"),
    [
        ((10.0, 0.0, 0.0), 0),
        ((0.0, 10.0, 0.0), 9000),
        ((-10.0, 0.0, 0.0), 18000),
        ((0.0, -10.0, 0.0), 27000),
        ((0.0, 0.0, 5.0), 65535),
    ],
)
def test_course_over_ground_in_centidegrees_unknown_when_not_moving(v_ned, cog):
    assert gps_msg([0.0, 0.0, 0.0], v_ned).cog == cog


def test_speeds_beyond_the_int16_field_saturate_instead_of_failing_to_pack():
    msg = gps_msg([0.0, 0.0, -100.0], [400.0, -400.0, 0.0])
    assert (msg.vn, msg.ve) == (32767, -32767)
    assert msg.vel == round(100 * math.hypot(400.0, 400.0))


def test_gps_position_round_trips_within_the_1e7_degree_quantisation():
    """GIVEN random positions WHEN encoded THEN the inverse projection is within 1e-7 deg."""
    rng = np.random.default_rng(6)
    meridian = A * (1 - E2) / (1 - E2 * math.sin(math.radians(ORIGIN.lat_deg)) ** 2) ** 1.5
    prime = A / math.sqrt(1 - E2 * math.sin(math.radians(ORIGIN.lat_deg)) ** 2)
    for _ in range(50):
        ned = rng.uniform(-20_000, 20_000, 3)
        msg = gps_msg(ned)
        north = math.radians(msg.lat * 1e-7 - ORIGIN.lat_deg) * meridian
        east = (
            math.radians(msg.lon * 1e-7 - ORIGIN.lon_deg)
            * prime
            * math.cos(math.radians(ORIGIN.lat_deg))
        )
        assert abs(north - ned[0]) <= 0.5e-7 * math.radians(1) * meridian * 1.0001
        assert abs(east - ned[1]) <= 0.5e-7 * math.radians(1) * prime * 1.0001
        assert abs(msg.alt * 1e-3 + ned[2]) <= 0.5e-3


# ---------------------------------------------------------------- HIL_STATE_QUATERNION
def _truth(**values):
    """A SensorTruth at rest at the origin, ISA sea level, with ``values`` replaced."""
    base = dict(
        time_us=0,
        quaternion_bn=np.array([1.0, 0, 0, 0]),
        omega_b_rad_s=np.zeros(3),
        omega_dot_b_rad_s2=np.zeros(3),
        specific_force_b_m_s2=np.zeros(3),
        position_ned_m=np.zeros(3),
        velocity_ned_m_s=np.zeros(3),
        static_pressure_pa=101325.0,
        temperature_k=288.15,
        mach=0.0,
        airspeed_m_s=0.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )
    return SensorTruth(**{**base, **values})


def test_truth_carries_quaternion_rates_position_speeds_and_specific_force():
    """GIVEN a true state WHEN encoded and packed THEN every field in its wire unit."""
    q = np.array([0.9, 0.1, -0.2, 0.3])
    q /= np.linalg.norm(q)
    truth = _truth(
        time_us=T_US,
        quaternion_bn=q,
        omega_b_rad_s=np.array([0.1, -0.2, 0.3]),
        position_ned_m=np.array([1000.0, 0.0, -4000.0]),
        velocity_ned_m_s=np.array([199.0, -3.0, 1.5]),
        airspeed_m_s=200.0,
        specific_force_b_m_s2=np.array([0.0, 0.5, -9.80665]),
    )
    msg = codec.encode_truth(truth, GeoOrigin(0.0, 0.0), indicated_airspeed_m_s=160.0)
    frame, msg = wire(msg)
    assert frame[0] == 0xFD
    assert msg.time_usec == T_US
    np.testing.assert_allclose(msg.attitude_quaternion, q, rtol=1e-6)
    np.testing.assert_allclose(
        [msg.rollspeed, msg.pitchspeed, msg.yawspeed], [0.1, -0.2, 0.3], rtol=1e-6
    )
    assert (msg.lat, msg.lon, msg.alt) == (90437, 0, 4_000_000)
    assert (msg.vx, msg.vy, msg.vz) == (19900, -300, 150)
    assert (msg.ind_airspeed, msg.true_airspeed) == (16000, 20000)
    assert (msg.xacc, msg.yacc, msg.zacc) == (0, round(500 / 9.80665), -1000)


def test_truth_from_a_sensor_truth_reports_equivalent_airspeed():
    """GIVEN a SensorTruth at 4000 m WHEN encoded THEN ind_airspeed = V sqrt(rho / rho0)."""
    truth = _truth(
        time_us=T_US,
        specific_force_b_m_s2=np.array([0.0, 0.0, -9.80665]),
        position_ned_m=np.array([0.0, 0.0, -4000.0]),
        velocity_ned_m_s=np.array([200.0, 0, 0]),
        static_pressure_pa=61640.2,
        temperature_k=262.15,
        mach=0.616,
        airspeed_m_s=200.0,
        alpha_rad=0.04,
    )
    _, msg = wire(codec.encode_truth(truth, ORIGIN))
    rho = 61640.2 / (287.05287 * 262.15)
    assert msg.true_airspeed == 20000
    assert msg.ind_airspeed == round(20000 * math.sqrt(rho / 1.225))
    assert (msg.alt, msg.zacc) == (4_000_000, -1000)


def test_truth_at_isa_sea_level_has_equal_indicated_and_true_airspeed():
    """GIVEN ISA sea level (101325 Pa, 288.15 K: rho = 1.225 kg/m^3) THEN EAS = TAS."""
    msg = codec.encode_truth(_truth(airspeed_m_s=123.45), ORIGIN)
    assert msg.ind_airspeed == msg.true_airspeed == 12345


def test_truth_takes_only_a_sensor_truth():
    with pytest.raises(TypeError):
        codec.encode_truth(0, np.array([1.0, 0, 0, 0]), ORIGIN)


# ---------------------------------------------------------------- surfaces
def test_actuator_positions_are_normalised_by_the_limits():
    """GIVEN deflections at fractions of the limits WHEN encoded THEN those fractions."""
    surfaces = LIMITS_RAD * np.array([0.5, -1.0, 0.25])
    _, msg = wire(codec.encode_actuator_positions(T_US, surfaces, LIMITS_RAD))
    assert msg.time_usec == T_US
    assert msg.active == 0b111
    np.testing.assert_allclose(msg.actuator[:3], [0.5, -1.0, 0.25], rtol=1e-7)
    assert not any(msg.actuator[3:])


def test_actuator_positions_carry_the_throttle_on_channel_3():
    _, msg = wire(codec.encode_actuator_positions(T_US, np.zeros(3), LIMITS_RAD, 0.8))
    assert msg.active == 0b1111
    assert msg.actuator[3] == pytest.approx(0.8, rel=1e-7)


def test_plant_heartbeat_is_a_generic_non_autopilot_component():
    frame, msg = wire(codec.encode_heartbeat())
    assert frame[0] == 0xFD
    assert (msg.type, msg.autopilot) == (stock.MAV_TYPE_GENERIC, stock.MAV_AUTOPILOT_INVALID)
    assert codec.DIALECT is stock


def controls_msg(controls, time_us=T_US):
    values = list(controls) + [0.0] * (16 - len(controls))
    return stock.MAVLink_hil_actuator_controls_message(
        time_usec=time_us, controls=values, mode=stock.MAV_MODE_FLAG_HIL_ENABLED, flags=0
    )


def test_actuator_controls_decode_to_radians_by_the_plant_limits():
    """GIVEN normalised controls WHEN decoded THEN limit * control rad, throttle as sent."""
    _, msg = wire(controls_msg([1.0, -1.0, 0.5, 0.7]))
    time_us, cmd = codec.decode_actuator_controls(msg, LIMITS_RAD)
    assert time_us == T_US
    assert cmd.elevator_rad == pytest.approx(math.radians(25.0), rel=1e-7)
    assert cmd.aileron_rad == pytest.approx(-math.radians(21.5), rel=1e-7)
    assert cmd.rudder_rad == pytest.approx(math.radians(15.0), rel=1e-7)
    assert cmd.throttle_frac == pytest.approx(0.7, rel=1e-7)


def test_nan_controls_come_out_as_nan_for_the_plant_to_refuse():
    """GIVEN a NaN aileron on the wire WHEN decoded THEN NaN, and the plant's check refuses it."""
    _, msg = wire(controls_msg([0.1, math.nan, 0.0, 0.5]))
    _, cmd = codec.decode_actuator_controls(msg, LIMITS_RAD)
    assert math.isnan(cmd.aileron_rad)
    with pytest.raises(InvalidCommandError, match="aileron"):
        cmd.validated_array()


def test_codec_refuses_bad_limits_and_wrong_messages():
    with pytest.raises(ValueError):
        codec.decode_actuator_controls(controls_msg([0.0] * 4), [0.4, 0.0, 0.5])
    with pytest.raises(ValueError):
        codec.encode_actuator_positions(0, np.zeros(3), [0.4, 0.5])
    with pytest.raises(TypeError):
        codec.decode_actuator_controls(stock.MAVLink_aoa_ssa_message(0, 1.0, 2.0), LIMITS_RAD)


def test_geo_origin_is_validated():
    with pytest.raises(ValueError):
        GeoOrigin(91.0, 0.0)
    with pytest.raises(ValueError):
        GeoOrigin(0.0, math.nan)


def test_nan_samples_still_pack_float_fields_nan_and_integer_fields_zero():
    """GIVEN NaN samples WHEN encoded and packed THEN no error; NaN floats, 0 in integer fields."""
    nan3 = np.full(3, math.nan)
    frame = SensorFrame(
        time_us=T_US, imu=ImuSample(T_US, nan3, nan3), gps=GpsSample(T_US, nan3, nan3)
    )
    msgs = by_type(wire(m)[1] for m in codec.encode_sensor_frame(frame, ORIGIN))
    assert math.isnan(msgs["HIL_SENSOR"].xacc)
    gps = msgs["HIL_GPS"]
    assert (gps.lat, gps.lon, gps.alt, gps.vn, gps.cog) == (0, 0, 0, 0, 65535)
