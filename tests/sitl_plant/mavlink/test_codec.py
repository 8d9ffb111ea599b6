"""Plant codec: a frame's messages out, actuator controls in, through the plant's real bytes.

The frame's messages are packed by the plant's compiled encoder
(``codec.frame_messages.encode_frame``, through :mod:`tests.plant_frames`) and read by a
fresh stock pymavlink parser; the expected numbers are the MAVLink units, the WGS-84 and
ISA 1976 formulas written out here, and published table values.
"""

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
    VaneSample,
)
from tests.plant_frames import (
    at_rest,
    by_type,
    encode,
    frame_messages,
    parse,
    plant_record,
    take,
)

LIMITS_RAD = np.radians([25.0, 21.5, 30.0])  # the plant's elevator, aileron, rudder limits
ORIGIN = GeoOrigin(lat_deg=47.3977, lon_deg=8.5456)
T_US = 4_000_000
G0 = 9.80665  # standard gravity, m/s^2 (the G of mG)

# Hand-computed WGS-84 radii: a = 6378137 m, e^2 = 0.00669437999014.
A, E2 = 6378137.0, 0.00669437999014

# ISA 1976 (U.S. Standard Atmosphere 1976), geopotential altitude.
P0, T0, LAPSE, R_AIR, H_TROP = 101325.0, 288.15, -0.0065, 287.05287, 11000.0
T_TROP = T0 + LAPSE * H_TROP  # 216.65 K
P_TROP = P0 * (T_TROP / T0) ** (-G0 / (R_AIR * LAPSE))  # 22632.06 Pa


def isa_pressure_altitude_m(p_pa):
    """The ISA 1976 geopotential altitude of a static pressure (troposphere, tropopause)."""
    if p_pa >= P_TROP:
        return T0 / LAPSE * ((p_pa / P0) ** (-R_AIR * LAPSE / G0) - 1.0)
    return H_TROP - R_AIR * T_TROP / G0 * math.log(p_pa / P_TROP)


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


def imu_frame(time_us=T_US, **sensors):
    """A frame of a resting IMU and ``sensors``."""
    return SensorFrame(time_us, ImuSample(time_us, np.zeros(3), np.zeros(3)), **sensors)


def sent(samples=None, truth=None, **kw):
    """The plant's messages of a frame, by type."""
    return by_type(frame_messages(samples, truth, **kw))


# ---------------------------------------------------------------- the frame
def test_a_frame_is_mavlink2_frames_from_the_plant_in_order_with_hil_sensor_last():
    """GIVEN a frame with every sensor WHEN encoded THEN v2 frames, in order, HIL_SENSOR last.

    Each from the plant's identity, with consecutive sequence numbers wrapping at 256.
    """
    msgs = frame_messages(full_frame(np.random.default_rng(1)), sender=(7, 51), seq=254)
    assert [m.get_type() for m in msgs] == [
        "AOA_SSA",
        "HIL_GPS",
        "HIL_STATE_QUATERNION",
        "ACTUATOR_OUTPUT_STATUS",
        "HIL_SENSOR",
    ]
    for msg, seq in zip(msgs, [254, 255, 0, 1, 2], strict=True):
        assert msg.get_msgbuf()[0] == 0xFD
        assert (msg.get_srcSystem(), msg.get_srcComponent(), msg.get_seq()) == (7, 51, seq)


def test_the_plants_bytes_are_the_bytes_pymavlink_packs_of_the_same_values():
    """GIVEN the parsed frame WHEN pymavlink packs each message again THEN the same bytes."""
    record = plant_record(full_frame(np.random.default_rng(9)), None, LIMITS_RAD * 0.3, 0.6)
    datagram = encode(record, LIMITS_RAD, ORIGIN, seq=10)
    msgs = parse(datagram)
    packed = []
    for seq, msg in enumerate(msgs, start=10):
        tx = stock.MAVLink(None, srcSystem=1, srcComponent=51)
        tx.seq = seq
        packed.append(bytes(msg.pack(tx)))
    assert b"".join(packed) == datagram


def test_sensors_absent_from_the_frame_send_no_message():
    """GIVEN an IMU-only frame WHEN encoded THEN no AOA_SSA and no HIL_GPS."""
    assert list(sent(imu_frame())) == [
        "HIL_STATE_QUATERNION",
        "ACTUATOR_OUTPUT_STATUS",
        "HIL_SENSOR",
    ]


# ---------------------------------------------------------------- HIL_SENSOR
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
    """GIVEN a frame with some sensors WHEN encoded THEN fields_updated flags exactly those.

    The bits are MAVLink's HIL_SENSOR_UPDATED_FLAGS: xacc..zgyro 1..32, xmag..zmag
    64..256, abs_pressure 512, diff_pressure 1024, pressure_alt 2048, temperature 4096.
    """
    full = full_frame(np.random.default_rng(2))
    frame = SensorFrame(
        time_us=full.time_us, imu=full.imu, **{name: getattr(full, name) for name in present}
    )
    msg = sent(frame)["HIL_SENSOR"]
    assert msg.fields_updated == bits
    assert msg.id == 0


def test_the_fields_of_absent_sensors_are_zero():
    """GIVEN an IMU-only frame WHEN encoded THEN the mag and pressure fields carry 0."""
    msg = sent(imu_frame())["HIL_SENSOR"]
    fields = ("xmag", "ymag", "zmag", "abs_pressure", "diff_pressure", "pressure_alt")
    assert [getattr(msg, f) for f in (*fields, "temperature")] == [0.0] * 7


def test_hil_sensor_round_trips_within_float32():
    """GIVEN random full frames WHEN encoded and parsed THEN SI values, hPa, degC, ISA alt."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        frame = full_frame(rng)
        msg = sent(frame)["HIL_SENSOR"]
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
            isa_pressure_altitude_m(frame.baro.static_pressure_pa), abs=1e-3
        )


def test_the_isa_formulas_of_this_test_give_the_published_tropopause():
    """GIVEN the ISA constants WHEN the tropopause is computed THEN 216.65 K, 22632.1 Pa."""
    assert T_TROP == pytest.approx(216.65, abs=1e-9)
    assert P_TROP == pytest.approx(22632.1, abs=0.1)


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
    """GIVEN ISA 1976 table pressures (geopotential heights) WHEN sent THEN the table's heights."""
    msg = sent(imu_frame(baro=BaroSample(T_US, p_pa, 250.0)))["HIL_SENSOR"]
    assert msg.pressure_alt == pytest.approx(h_m, abs=1.0)
    assert msg.pressure_alt == pytest.approx(isa_pressure_altitude_m(p_pa), abs=2e-3)


def test_pressure_altitude_follows_the_isa_formulas_across_the_tropopause():
    """GIVEN pressures from 110 kPa to 6 kPa WHEN sent THEN the ISA altitude (float32)."""
    for p_pa in np.geomspace(110_000.0, 6_000.0, 40):
        msg = sent(imu_frame(baro=BaroSample(T_US, float(p_pa), 250.0)))["HIL_SENSOR"]
        expected = isa_pressure_altitude_m(float(p_pa))
        assert msg.pressure_alt == pytest.approx(expected, rel=1e-6, abs=1e-3), p_pa


@pytest.mark.parametrize("p_pa", [0.0, -5.0, math.nan])
def test_pressure_altitude_of_a_bad_pressure_is_nan(p_pa):
    """GIVEN a non-positive or NaN static pressure WHEN sent THEN pressure_alt is NaN."""
    msg = sent(imu_frame(baro=BaroSample(T_US, p_pa, 250.0)))["HIL_SENSOR"]
    assert math.isnan(msg.pressure_alt)


# ---------------------------------------------------------------- AOA_SSA
def test_aoa_ssa_carries_the_vanes_in_degrees_at_the_frame_time():
    """GIVEN vanes sampled in the frame WHEN encoded THEN AOA/SSA in deg, the frame's time."""
    frame = full_frame(np.random.default_rng(4))
    msg = sent(frame)["AOA_SSA"]
    assert msg.time_usec == frame.time_us
    assert msg.AOA == pytest.approx(2.659, rel=1e-6)
    assert msg.SSA == pytest.approx(-0.3, rel=1e-6)


# ---------------------------------------------------------------- HIL_GPS
def gps_msg(position_ned_m, velocity_ned_m_s=(0.0, 0.0, 0.0), origin=ORIGIN, fix_time=T_US):
    fix = GpsSample(
        fix_time, np.array(position_ned_m, dtype=float), np.array(velocity_ned_m_s, dtype=float)
    )
    return sent(imu_frame(T_US + 100_000, gps=fix), origin=origin)["HIL_GPS"]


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
    """GIVEN an origin at 179.99 deg E WHEN 2 km east (0.018 deg) THEN just past -180."""
    msg = gps_msg([0.0, 2000.0, 0.0], origin=GeoOrigin(0.0, 179.99))
    expected_deg = 179.99 + math.degrees(2000.0 / A) - 360.0
    assert -1_800_000_000 <= msg.lon < -1_799_000_000
    assert msg.lon == round(expected_deg * 1e7)


def test_hil_gps_fields_units_and_fix_time():
    """GIVEN a late fix WHEN encoded THEN its own (older) time, mm MSL, cm/s, cdeg, 3D fix."""
    msg = gps_msg([0.0, 0.0, -4000.2504], [3.0, 4.0, -1.5], fix_time=T_US - 120_000)
    assert msg.time_usec == T_US - 120_000
    assert msg.alt == 4_000_250
    assert (msg.vn, msg.ve, msg.vd, msg.vel) == (300, 400, -150, 500)
    assert msg.cog == round(math.degrees(math.atan2(4.0, 3.0)) * 100)
    assert msg.fix_type == stock.GPS_FIX_TYPE_3D_FIX
    # a receiver with a clear sky: HDOP 0.8, VDOP 1.2 (x 100 on the wire), 12 satellites
    assert (msg.eph, msg.epv, msg.satellites_visible) == (80, 120, 12)


@pytest.mark.parametrize(
    ("v_ned", "cog"),
    [
        ((10.0, 0.0, 0.0), 0),
        ((0.0, 10.0, 0.0), 9000),
        ((-10.0, 0.0, 0.0), 18000),
        ((0.0, -10.0, 0.0), 27000),
        ((10.0, -0.0001, 0.0), 0),  # 359.9994 deg rounds to 36000 cdeg: wraps to 0
        ((0.0, 0.0, 5.0), 65535),
    ],
)
def test_course_over_ground_in_centidegrees_unknown_when_not_moving(v_ned, cog):
    """GIVEN a ground velocity WHEN encoded THEN cog in cdeg [0, 36000), UINT16_MAX at rest."""
    assert gps_msg([0.0, 0.0, 0.0], v_ned).cog == cog


def test_speeds_beyond_the_int16_field_saturate_instead_of_failing_to_pack():
    """GIVEN 400 m/s north and west WHEN encoded THEN vn, ve at +-32767 cm/s, vel exact."""
    msg = gps_msg([0.0, 0.0, -100.0], [400.0, -400.0, 0.0])
    assert (msg.vn, msg.ve) == (32767, -32767)
    assert msg.vel == round(100 * math.hypot(400.0, 400.0))


def test_ground_speed_saturates_below_the_unknown_value():
    """GIVEN 700 m/s over ground WHEN encoded THEN vel 65534 (65535 means unknown)."""
    msg = gps_msg([0.0, 0.0, 0.0], [700.0, 0.0, 0.0])
    assert msg.vel == 65534
    assert msg.cog == 0


def test_positions_beyond_their_fields_saturate():
    """GIVEN a fix past the pole and 3e6 m up WHEN encoded THEN lat +90 deg, alt int32 max."""
    msg = gps_msg([2.0e7, 0.0, -3.0e6])
    assert msg.lat == 900_000_000
    assert msg.alt == 2**31 - 1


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
def test_truth_carries_quaternion_rates_position_speeds_and_specific_force():
    """GIVEN a true state WHEN encoded THEN every field in its wire unit."""
    q = np.array([0.9, 0.1, -0.2, 0.3])
    q /= np.linalg.norm(q)
    truth = at_rest(
        T_US,
        quaternion_bn=q,
        omega_b_rad_s=np.array([0.1, -0.2, 0.3]),
        position_ned_m=np.array([1000.0, 0.0, -4000.0]),
        velocity_ned_m_s=np.array([199.0, -3.0, 1.5]),
        airspeed_m_s=200.0,
        specific_force_b_m_s2=np.array([0.0, 0.5, -9.80665]),
    )
    msg = sent(None, truth, origin=GeoOrigin(0.0, 0.0))["HIL_STATE_QUATERNION"]
    assert msg.get_msgbuf()[0] == 0xFD
    assert msg.time_usec == T_US
    np.testing.assert_allclose(msg.attitude_quaternion, q, rtol=1e-6)
    np.testing.assert_allclose(
        [msg.rollspeed, msg.pitchspeed, msg.yawspeed], [0.1, -0.2, 0.3], rtol=1e-6
    )
    dlat = round(math.degrees(1000.0 / (A * (1.0 - E2))) * 1e7)
    assert (msg.lat, msg.lon, msg.alt) == (dlat, 0, 4_000_000) == (90437, 0, 4_000_000)
    assert (msg.vx, msg.vy, msg.vz) == (19900, -300, 150)
    assert msg.true_airspeed == 20000
    assert (msg.xacc, msg.yacc, msg.zacc) == (0, round(500 / G0), -1000)


def test_truth_reports_the_equivalent_airspeed():
    """GIVEN a true state at 4000 m WHEN encoded THEN ind_airspeed = V sqrt(rho / 1.225)."""
    truth = at_rest(
        T_US,
        specific_force_b_m_s2=np.array([0.0, 0.0, -9.80665]),
        position_ned_m=np.array([0.0, 0.0, -4000.0]),
        velocity_ned_m_s=np.array([200.0, 0, 0]),
        static_pressure_pa=61640.2,
        temperature_k=262.15,
        mach=0.616,
        airspeed_m_s=200.0,
        alpha_rad=0.04,
    )
    msg = sent(None, truth)["HIL_STATE_QUATERNION"]
    rho = 61640.2 / (287.05287 * 262.15)
    assert msg.true_airspeed == 20000
    assert msg.ind_airspeed == round(20000 * math.sqrt(rho / 1.225))
    assert (msg.alt, msg.zacc) == (4_000_000, -1000)


def test_truth_at_isa_sea_level_has_equal_indicated_and_true_airspeed():
    """GIVEN ISA sea level (101325 Pa, 288.15 K: rho = 1.225 kg/m^3) THEN EAS = TAS."""
    msg = sent(None, at_rest(T_US, airspeed_m_s=123.45))["HIL_STATE_QUATERNION"]
    assert msg.ind_airspeed == msg.true_airspeed == 12345


def test_truth_integer_fields_saturate():
    """GIVEN 400 m/s, 700 m/s airspeed and 50 g WHEN encoded THEN the fields' limits."""
    truth = at_rest(
        T_US,
        velocity_ned_m_s=np.array([400.0, -400.0, 0.0]),
        airspeed_m_s=700.0,
        specific_force_b_m_s2=np.array([50 * G0, -50 * G0, 0.0]),
    )
    msg = sent(None, truth)["HIL_STATE_QUATERNION"]
    assert (msg.vx, msg.vy) == (32767, -32767)
    assert (msg.ind_airspeed, msg.true_airspeed) == (65535, 65535)
    assert (msg.xacc, msg.yacc) == (32767, -32767)


def test_truth_of_a_negative_density_reports_zero_indicated_airspeed():
    """GIVEN a negative static pressure WHEN encoded THEN EAS 0 (no density), TAS as it is."""
    msg = sent(None, at_rest(T_US, airspeed_m_s=100.0, static_pressure_pa=-1.0))
    assert msg["HIL_STATE_QUATERNION"].ind_airspeed == 0
    assert msg["HIL_STATE_QUATERNION"].true_airspeed == 10000


# ---------------------------------------------------------------- surfaces
def test_actuator_positions_are_the_actual_deflections_normalised_by_the_limits():
    """GIVEN deflections at fractions of the limits, another command held WHEN encoded
    THEN those fractions (the servos', not the command's), the throttle in channel 3."""
    record = plant_record(imu_frame(), None, LIMITS_RAD * np.array([0.5, -1.0, 0.25]), 0.8)
    record[0].command[:3] = LIMITS_RAD * 0.9  # commanded, not reached yet
    msg = by_type(parse(encode(record)))["ACTUATOR_OUTPUT_STATUS"]
    assert msg.time_usec == T_US
    assert msg.active == 0b1111
    np.testing.assert_allclose(msg.actuator[:3], [0.5, -1.0, 0.25], rtol=1e-7)
    assert msg.actuator[3] == pytest.approx(0.8, rel=1e-7)
    assert not any(msg.actuator[4:]) and len(msg.actuator) == 32


def test_plant_heartbeat_is_a_generic_non_autopilot_component():
    """GIVEN the plant's heartbeat WHEN packed THEN v2, MAV_TYPE_GENERIC, no autopilot."""
    frame = bytes(codec.encode_heartbeat().pack(stock.MAVLink(None, 1, 51)))
    (msg,) = stock.MAVLink(None).parse_buffer(frame)
    assert frame[0] == 0xFD
    assert (msg.type, msg.autopilot) == (stock.MAV_TYPE_GENERIC, stock.MAV_AUTOPILOT_INVALID)
    assert (msg.base_mode, msg.system_status) == (0, stock.MAV_STATE_ACTIVE)
    assert codec.DIALECT is stock


def test_a_timesync_request_is_answered_with_the_plants_time_in_ns():
    """GIVEN a TIMESYNC request (tc1 = 0) WHEN answered THEN tc1 = our time ns, ts1 echoed."""
    request = stock.MAVLink_timesync_message(tc1=0, ts1=123_456)
    reply = codec.encode_timesync_reply(request, T_US)
    assert (reply.tc1, reply.ts1) == (T_US * 1000, 123_456)
    # at t = 0 the answer's tc1 is 1: 0 would read as another request
    assert codec.encode_timesync_reply(request, 0).tc1 == 1
    # a reply is not answered
    assert codec.encode_timesync_reply(reply, T_US) is None


# ---------------------------------------------------------------- actuator controls in
def controls_msg(controls, time_us=T_US):
    values = list(controls) + [0.0] * (16 - len(controls))
    return stock.MAVLink_hil_actuator_controls_message(
        time_usec=time_us, controls=values, mode=stock.MAV_MODE_FLAG_HIL_ENABLED, flags=0
    )


def test_actuator_controls_are_taken_as_radians_by_the_plant_limits():
    """GIVEN normalised controls WHEN taken THEN limit * control rad, throttle as sent."""
    answer = take(controls_msg([1.0, -1.0, 0.5, 0.7]), LIMITS_RAD)
    assert answer.frames == 1 and answer.refused == ()
    np.testing.assert_allclose(
        answer.command,
        [math.radians(25.0), -math.radians(21.5), math.radians(15.0), 0.7],
        rtol=1e-7,
    )


def test_actuator_controls_decode_to_radians_by_the_plant_limits():
    """GIVEN normalised controls WHEN decoded from a log THEN limit * control rad."""
    (msg,) = stock.MAVLink(None).parse_buffer(
        bytes(controls_msg([1.0, -1.0, 0.5, 0.7]).pack(stock.MAVLink(None, 1, 1)))
    )
    time_us, cmd = codec.decode_actuator_controls(msg, LIMITS_RAD)
    assert time_us == T_US
    assert cmd.elevator_rad == pytest.approx(math.radians(25.0), rel=1e-7)
    assert cmd.aileron_rad == pytest.approx(-math.radians(21.5), rel=1e-7)
    assert cmd.rudder_rad == pytest.approx(math.radians(15.0), rel=1e-7)
    assert cmd.throttle_frac == pytest.approx(0.7, rel=1e-7)


def test_nan_controls_are_refused_by_the_plant_and_decode_as_nan():
    """GIVEN a NaN aileron on the wire WHEN taken THEN refused by the aileron (index 1);
    decoded from a log it is NaN, which the command's own check refuses too."""
    msg = controls_msg([0.1, math.nan, 0.0, 0.5])
    answer = take(msg, LIMITS_RAD)
    assert answer.command is None and answer.refused == (1,)
    assert codec.CONTROL_NAMES[answer.refused[0]] == "aileron"
    (parsed,) = stock.MAVLink(None).parse_buffer(bytes(msg.pack(stock.MAVLink(None, 1, 1))))
    _, cmd = codec.decode_actuator_controls(parsed, LIMITS_RAD)
    assert math.isnan(cmd.aileron_rad)
    with pytest.raises(InvalidCommandError, match="aileron"):
        cmd.validated_array()


def test_decoding_refuses_bad_limits_and_wrong_messages():
    """GIVEN a zero limit or another message WHEN decoded THEN ValueError, TypeError."""
    with pytest.raises(ValueError):
        codec.decode_actuator_controls(controls_msg([0.0] * 4), [0.4, 0.0, 0.5])
    with pytest.raises(ValueError):
        codec.decode_actuator_controls(controls_msg([0.0] * 4), [0.4, 0.5])
    with pytest.raises(TypeError):
        codec.decode_actuator_controls(stock.MAVLink_aoa_ssa_message(0, 1.0, 2.0), LIMITS_RAD)


def test_geo_origin_is_validated():
    """GIVEN a latitude of 91 deg or a NaN longitude THEN no origin."""
    with pytest.raises(ValueError):
        GeoOrigin(91.0, 0.0)
    with pytest.raises(ValueError):
        GeoOrigin(0.0, math.nan)


# ---------------------------------------------------------------- values the wire cannot carry
def test_nan_samples_still_pack_float_fields_nan_and_integer_fields_zero():
    """GIVEN NaN samples and truth WHEN encoded THEN NaN floats, 0 in integer fields."""
    nan3 = np.full(3, math.nan)
    frame = SensorFrame(
        time_us=T_US, imu=ImuSample(T_US, nan3, nan3), gps=GpsSample(T_US, nan3, nan3)
    )
    truth = at_rest(
        T_US, position_ned_m=nan3, velocity_ned_m_s=nan3, airspeed_m_s=math.nan,
        specific_force_b_m_s2=nan3,
    )  # fmt: skip
    msgs = sent(frame, truth)
    assert math.isnan(msgs["HIL_SENSOR"].xacc)
    gps = msgs["HIL_GPS"]
    assert (gps.lat, gps.lon, gps.alt, gps.vn, gps.vel, gps.cog) == (0, 0, 0, 0, 0, 65535)
    state = msgs["HIL_STATE_QUATERNION"]
    assert (state.lat, state.alt, state.vx, state.true_airspeed, state.xacc) == (0,) * 5


@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
@pytest.mark.parametrize(
    "frame",
    [
        imu_frame(gps=GpsSample(T_US, np.array([math.inf, 0.0, 0.0]), np.zeros(3))),  # int field
        imu_frame(gps=GpsSample(T_US, np.zeros(3), np.array([0.0, 0.0, -math.inf]))),
        imu_frame(gps=GpsSample(T_US, np.array([0.0, math.inf, 0.0]), np.zeros(3))),  # lon
        SensorFrame(T_US, ImuSample(T_US, np.array([1e39, 0.0, 0.0]), np.zeros(3))),  # > f32
    ],
)
def test_a_frame_the_wire_cannot_carry_is_refused_not_sent_wrong(frame):
    """GIVEN an infinite integer field or a float beyond float32 WHEN encoded THEN refused.

    (pymavlink's ``struct`` and Python's ``round`` raise on them: the plant raises too.)
    """
    with pytest.raises(OverflowError):
        frame_messages(frame)
