"""Autopilot codec, through real bytes both ways: the plant's stock encoder and the vehicle's
dialect must interoperate, and every codec function round-trips within the wire's precision.

The plant's frame messages are packed by the plant's own (compiled) encoder
(:mod:`tests.plant_frames`), parsed by the vehicle's dialect, and decoded by the flight
computer's one (compiled) frame path, fed message by message
(:func:`tests.autopilot.mavlink.frame_path.frame_of`).
"""

import dataclasses
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.flight import frame_step as fs
from autopilot.mavlink import codec
from autopilot.mavlink.codec import GeoOrigin
from autopilot.mavlink.codec import frame_messages as fm
from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import AttitudeTarget, StateEstimate, SurfaceCommand
from sitl_plant import messages as plant
from sitl_plant.mavlink import codec as plant_codec
from tests.autopilot.mavlink.frame_path import PLANT_IDS, FrameAssembler, frame_of
from tests.plant_frames import at_rest, by_type, frame_messages, take


def answer_of(cmd: SurfaceCommand, mav, limits=None):
    """The flight computer's HIL_ACTUATOR_CONTROLS of a command, packed by its frame path."""
    limits = LIMITS_RAD if limits is None else limits
    link, table = fm.new_link(mav, np.asarray(limits, dtype=float), (1, 51, 1, 1)), fm.table(mav)
    link[0].has_stepped, link[0].stepped_us = True, cmd.time_us
    step = fs.new_record(fs.STEP)
    step[0].command_rad = (cmd.elevator_rad, cmd.aileron_rad, cmd.rudder_rad)
    step[0].throttle_frac = cmd.throttle_frac
    out = np.zeros(128, dtype=np.uint8)
    n = fm.pack_answer(link, table, step, out, 0)
    assert n > 0
    (msg,) = mav.MAVLink(None).parse_buffer(out[:n].tobytes())
    return msg


LIMITS_RAD = np.radians([25.0, 21.5, 30.0])  # the plant's elevator, aileron, rudder limits
LAT0, LON0 = 47.3977, 8.5456
PLANT_ORIGIN = plant_codec.GeoOrigin(LAT0, LON0)
HOME = GeoOrigin(LAT0, LON0)
T_US = 4_000_000
A, E2 = 6378137.0, 0.00669437999014
# Half an LSB of 1e-7 deg of latitude, in metres (plus float slack).
LAT_LSB_M = math.radians(1e-7) * A * 1.01


@pytest.fixture(scope="module")
def mav():
    return load_dialect()


def plant_to_autopilot(msg, mav):
    """Pack with the plant's stock module (the plant's ids), parse with the vehicle's dialect."""
    sender = stock.MAVLink(None, srcSystem=PLANT_IDS[0], srcComponent=PLANT_IDS[1])
    frame = bytes(msg.pack(sender))
    assert frame[0] == 0xFD
    rx = mav.MAVLink(None)
    rx.robust_parsing = True
    (parsed,) = rx.parse_buffer(frame)
    assert parsed.get_type() == msg.get_type()
    return parsed


def autopilot_to(msg, module, mav):
    """Pack with the vehicle's dialect, parse with ``module`` (stock for the plant)."""
    frame = bytes(msg.pack(mav.MAVLink(None, srcSystem=1, srcComponent=1)))
    assert frame[0] == 0xFD
    rx = module.MAVLink(None)
    rx.robust_parsing = True
    (parsed,) = rx.parse_buffer(frame)
    assert parsed.get_type() == msg.get_type()
    return parsed


def plant_frame(rng, time_us=T_US, without=()):
    frame = plant.SensorFrame(
        time_us=time_us,
        imu=plant.ImuSample(time_us, rng.normal(0, 5, 3), rng.normal(0, 0.3, 3)),
        mag=plant.MagSample(time_us, rng.normal(0, 0.3, 3)),
        baro=plant.BaroSample(time_us, 61640.2 + rng.normal(0, 5), 262.15 + rng.normal(0, 1)),
        pitot=plant.PitotSample(time_us, 24000.0 + rng.normal(0, 50)),
        vanes=plant.VaneSample(time_us, rng.normal(0, 0.1), rng.normal(0, 0.05)),
        gps=plant.GpsSample(
            time_us - 120_000, rng.uniform(-5000, 5000, 3) - [0, 0, 4000], rng.normal(0, 100, 3)
        ),
    )
    return plant.SensorFrame(
        **{
            name: getattr(frame, name)
            for name in ("time_us", "imu", "mag", "baro", "pitot", "vanes", "gps")
            if name not in without
        }
    )


def received(frame, mav, truth=None, surfaces_rad=(0.0, 0.0, 0.0), throttle=0.0):
    """The plant's messages of a frame as the vehicle's dialect parses them, by type."""
    sent = frame_messages(
        frame, truth, surfaces_rad, throttle, LIMITS_RAD, PLANT_ORIGIN, sender=PLANT_IDS,
        dialect=mav,
    )  # fmt: skip
    return by_type(sent)


def imu_only_hil_sensor(time_us, mav):
    """The received ``HIL_SENSOR`` of a frame of the IMU alone at ``time_us``."""
    sent = plant_frame(
        np.random.default_rng(15), time_us, without=("mag", "baro", "pitot", "vanes", "gps")
    )
    return received(sent, mav)["HIL_SENSOR"]


# ---------------------------------------------------------------- plant -> autopilot
def test_a_plant_frame_reassembles_in_the_dialect_within_wire_precision(mav):
    """GIVEN random full plant frames WHEN sent through bytes THEN the same frame comes out."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        sent = plant_frame(rng)
        msgs = received(sent, mav)
        got = frame_of(msgs.values(), home=HOME)
        assert got.time_us == got.imu.time_us == got.mag.time_us == sent.time_us
        np.testing.assert_allclose(
            got.imu.specific_force_b_m_s2, sent.imu.specific_force_b_m_s2, rtol=1e-6
        )
        np.testing.assert_allclose(got.imu.omega_b_rad_s, sent.imu.omega_b_rad_s, rtol=1e-6)
        np.testing.assert_allclose(got.mag.field_b_gauss, sent.mag.field_b_gauss, rtol=1e-6)
        assert got.baro.static_pressure_pa == pytest.approx(sent.baro.static_pressure_pa, rel=1e-6)
        assert got.baro.temperature_k == pytest.approx(sent.baro.temperature_k, abs=1e-4)
        assert got.pitot.differential_pressure_pa == pytest.approx(
            sent.pitot.differential_pressure_pa, rel=1e-6
        )
        assert got.vanes.time_us == sent.vanes.time_us
        assert got.vanes.alpha_rad == pytest.approx(sent.vanes.alpha_rad, rel=1e-6, abs=1e-9)
        assert got.vanes.beta_rad == pytest.approx(sent.vanes.beta_rad, rel=1e-6, abs=1e-9)
        assert got.gps.time_us == sent.gps.time_us < got.time_us  # the fix is late
        np.testing.assert_allclose(got.gps.position_ned_m, sent.gps.position_ned_m, atol=LAT_LSB_M)
        np.testing.assert_allclose(
            got.gps.velocity_ned_m_s, sent.gps.velocity_ned_m_s, atol=0.005 + 1e-9
        )


@pytest.mark.parametrize("drop", [("mag",), ("baro",), ("pitot",), ("mag", "baro", "pitot")])
def test_sensors_without_their_bits_decode_as_none(mav, drop):
    sent = plant_frame(np.random.default_rng(12), without=drop)
    got = frame_of([received(sent, mav)["HIL_SENSOR"]])
    assert got.imu is not None
    for name in ("mag", "baro", "pitot"):
        assert (getattr(got, name) is None) == (name in drop)


def test_baro_without_the_temperature_bit_has_nan_temperature(mav):
    msg = mav.MAVLink_hil_sensor_message(
        time_usec=5,
        xacc=0,
        yacc=0,
        zacc=0,
        xgyro=0,
        ygyro=0,
        zgyro=0,
        xmag=0,
        ymag=0,
        zmag=0,
        abs_pressure=1013.25,
        diff_pressure=0,
        pressure_alt=0,
        temperature=15.0,
        fields_updated=0x3F | mav.HIL_SENSOR_UPDATED_ABS_PRESSURE | mav.HIL_SENSOR_UPDATED_XMAG,
    )
    got = frame_of([plant_to_autopilot(msg, mav)])
    assert (got.mag, got.pitot) == (None, None)  # one mag bit of three is not a mag sample
    assert got.baro.static_pressure_pa == pytest.approx(101325.0)
    assert math.isnan(got.baro.temperature_k)


def test_a_frame_of_imu_only_assembles_with_nothing_else(mav):
    sent = plant_frame(np.random.default_rng(13), without=("mag", "baro", "pitot", "vanes", "gps"))
    msgs = received(sent, mav)
    assert list(msgs) == ["HIL_STATE_QUATERNION", "ACTUATOR_OUTPUT_STATUS", "HIL_SENSOR"]
    got = frame_of(msgs.values())
    assert (got.mag, got.baro, got.pitot, got.vanes, got.gps) == (None,) * 5


def test_one_km_north_is_1000_over_the_meridian_radius():
    """GIVEN home on the equator WHEN a fix is dlat = 1000/(a(1-e^2)) rad north THEN 1000 m."""
    dlat_deg = math.degrees(1000.0 / (A * (1.0 - E2)))
    north, east = codec.lat_lon_to_ned_m(dlat_deg, 0.0, GeoOrigin(0.0, 0.0))
    assert north == pytest.approx(1000.0, abs=1e-9)
    assert east == 0.0


def test_longitude_differences_wrap_across_the_antimeridian():
    _, east = codec.lat_lon_to_ned_m(0.0, -179.99, GeoOrigin(0.0, 179.99))
    assert east == pytest.approx(math.radians(0.02) * A, rel=1e-9)


def test_the_first_fix_is_the_home_and_a_fix_without_3d_is_no_sample(mav):
    msg = mav.MAVLink_hil_gps_message(
        time_usec=7,
        fix_type=3,
        lat=473977000,
        lon=85456000,
        alt=4_000_000,
        eph=80,
        epv=120,
        vel=100,
        vn=100,
        ve=0,
        vd=-50,
        cog=0,
        satellites_visible=12,
    )
    # GIVEN no home yet WHEN the first fix comes with its frame
    assembler = FrameAssembler(LIMITS_RAD)
    assert assembler.add(plant_to_autopilot(msg, mav)) is None
    frame = assembler.add(imu_only_hil_sensor(T_US, mav))
    # THEN it is its own origin, read at its own time, and it made the home
    assert frame.gps.time_us == 7
    np.testing.assert_allclose(frame.gps.position_ned_m, [0.0, 0.0, -4000.0])
    np.testing.assert_allclose(frame.gps.velocity_ned_m_s, [1.0, 0.0, -0.5])
    assert assembler.home == (47.3977, 8.5456)
    # AND with a home, a fix without a 3-D fix gives the frame no fix
    msg.fix_type = 1
    got = frame_of([plant_to_autopilot(msg, mav), imu_only_hil_sensor(T_US, mav)], home=HOME)
    assert got is not None and got.gps is None


def test_aoa_ssa_is_read_in_radians_and_stamped_with_its_frame_time(mav):
    # GIVEN vanes sampled at 123 us, before their frame of 456 us (within the 10 s its time
    # is checked against, test_field_bounds)
    msg = mav.MAVLink_aoa_ssa_message(time_usec=123, AOA=10.0, SSA=-2.0)
    # WHEN the frame is assembled THEN its vane sample is in rad, at the frame's time
    got = frame_of([plant_to_autopilot(msg, mav), imu_only_hil_sensor(456, mav)])
    assert (got.vanes.time_us, got.vanes.alpha_rad, got.vanes.beta_rad) == (
        456,
        pytest.approx(math.radians(10.0)),
        pytest.approx(math.radians(-2.0)),
    )


def test_plant_truth_decodes_in_the_dialect(mav):
    """GIVEN the plant's HIL_STATE_QUATERNION WHEN decoded THEN SI values within the LSBs."""
    q = np.array([0.9, 0.1, -0.2, 0.3]) / np.linalg.norm([0.9, 0.1, -0.2, 0.3])
    pos, vel, f_b = (
        np.array([1234.5, -678.9, -4000.0]),
        np.array([199.0, -3.0, 1.5]),
        np.array([0.3, 0.5, -9.7]),
    )
    true_state = at_rest(
        T_US,
        quaternion_bn=q,
        omega_b_rad_s=np.array([0.1, -0.2, 0.3]),
        specific_force_b_m_s2=f_b,
        position_ned_m=pos,
        velocity_ned_m_s=vel,
        static_pressure_pa=61640.2,
        temperature_k=262.15,
        mach=0.616,
        airspeed_m_s=200.0,
    )
    msg = received(None, mav, truth=true_state)["HIL_STATE_QUATERNION"]
    truth = codec.decode_truth(msg, HOME)
    # the equivalent airspeed V sqrt(rho / 1.225), rho = p / (R T)
    eas = 200.0 * math.sqrt(61640.2 / (287.05287 * 262.15) / 1.225)
    assert truth.time_us == T_US
    np.testing.assert_allclose(truth.quaternion_bn, q, rtol=1e-6)
    np.testing.assert_allclose(truth.omega_b_rad_s, [0.1, -0.2, 0.3], rtol=1e-6)
    np.testing.assert_allclose(truth.position_ned_m, pos, atol=LAT_LSB_M)
    np.testing.assert_allclose(truth.velocity_ned_m_s, vel, atol=0.005)
    assert truth.true_airspeed_m_s == pytest.approx(200.0)
    assert truth.indicated_airspeed_m_s == pytest.approx(eas, abs=0.005)
    np.testing.assert_allclose(truth.specific_force_b_m_s2, f_b, atol=0.5e-3 * 9.80665 + 1e-12)


def test_plant_actuator_positions_decode_in_the_dialect(mav):
    surfaces = LIMITS_RAD * np.array([0.3, -0.9, 1.0])
    msg = received(None, mav, surfaces_rad=surfaces, throttle=0.55)["ACTUATOR_OUTPUT_STATUS"]
    got, throttle = codec.decode_actuator_positions(msg, LIMITS_RAD)
    np.testing.assert_allclose(got, surfaces, rtol=1e-6)
    assert throttle == pytest.approx(0.55, rel=1e-7)


def test_actuator_positions_without_throttle_give_nan_throttle(mav):
    # (the plant always reports its throttle: the channel is taken out, as another
    # sender might, and the message sent again)
    msg = received(None, mav)["ACTUATOR_OUTPUT_STATUS"]
    msg.active, msg.actuator[3] = 0b111, 0.0
    got, throttle = codec.decode_actuator_positions(plant_to_autopilot(msg, mav), LIMITS_RAD)
    np.testing.assert_array_equal(got, np.zeros(3))
    assert math.isnan(throttle)


# ---------------------------------------------------------------- autopilot -> plant
def test_surface_command_reaches_the_plant_normalised_by_the_limits(mav):
    """GIVEN a command at fractions of the limits WHEN sent THEN those fractions, and the plant
    decodes the same radians."""
    cmd = SurfaceCommand(
        time_us=T_US,
        elevator_rad=-0.5 * LIMITS_RAD[0],
        aileron_rad=0.25 * LIMITS_RAD[1],
        rudder_rad=LIMITS_RAD[2],
        throttle_frac=0.62,
    )
    msg = answer_of(cmd, mav)
    assert msg.mode & mav.MAV_MODE_FLAG_HIL_ENABLED and msg.flags == 0
    parsed = autopilot_to(msg, stock, mav)
    assert parsed.time_usec == T_US
    np.testing.assert_allclose(parsed.controls[:4], [-0.5, 0.25, 1.0, 0.62], rtol=1e-7)
    assert not any(parsed.controls[4:]) and len(parsed.controls) == 16
    time_us, got = plant_codec.decode_actuator_controls(parsed, LIMITS_RAD)
    assert time_us == cmd.time_us
    for name in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle_frac"):
        assert getattr(got, name) == pytest.approx(getattr(cmd, name), rel=1e-7)
    # and the plant's own answer path takes it as the same command
    taken = take(parsed, LIMITS_RAD).command
    np.testing.assert_allclose(taken, [*LIMITS_RAD * [-0.5, 0.25, 1.0], 0.62], rtol=1e-7)


def test_a_nan_command_is_carried_faithfully_and_refused_by_the_plant(mav):
    cmd = SurfaceCommand(
        time_us=1, elevator_rad=math.nan, aileron_rad=0.0, rudder_rad=0.0, throttle_frac=0.5
    )
    parsed = autopilot_to(answer_of(cmd, mav), stock, mav)
    _, got = plant_codec.decode_actuator_controls(parsed, LIMITS_RAD)
    with pytest.raises(plant.InvalidCommandError, match="elevator"):
        got.validated_array()
    answer = take(parsed, LIMITS_RAD)  # the plant refuses it by its elevator
    assert answer.command is None and answer.refused == (0,)


# ---------------------------------------------------------------- autopilot -> GCS
def estimate(**changes):
    values = dict(
        time_us=T_US,
        alpha_rad=0.05,
        beta_rad=0.0,
        phi_rad=0.0,
        theta_rad=0.05,
        psi_rad=3.5,
        omega_b_rad_s=np.array([0.01, -0.02, 0.03]),
        airspeed_m_s=200.0,
        altitude_m=4000.0,
        qbar_pa=16412.0,
        variance=np.zeros(11),
    )
    values.update(changes)
    return StateEstimate(**values)


def test_attitude_carries_euler_angles_and_rates_with_yaw_wrapped(mav):
    msg = autopilot_to(codec.encode_attitude(4000, estimate()), mav, mav)
    assert msg.time_boot_ms == 4000
    assert (msg.roll, msg.pitch) == (0.0, pytest.approx(0.05))
    assert msg.yaw == pytest.approx(3.5 - 2 * math.pi, rel=1e-6)
    np.testing.assert_allclose(
        [msg.rollspeed, msg.pitchspeed, msg.yawspeed], [0.01, -0.02, 0.03], rtol=1e-6
    )


def test_vfr_hud_in_level_flight(mav):
    """GIVEN alpha = theta, wings level WHEN encoded THEN no climb, groundspeed = V, EAS from q."""
    msg = autopilot_to(codec.encode_vfr_hud(estimate(), 0.623), mav, mav)
    assert msg.climb == pytest.approx(0.0, abs=1e-4)
    assert msg.groundspeed == pytest.approx(200.0, rel=1e-6)
    assert msg.airspeed == pytest.approx(math.sqrt(2 * 16412.0 / 1.225), rel=1e-6)
    assert msg.heading == round(math.degrees(3.5))
    assert msg.throttle == 62
    assert msg.alt == pytest.approx(4000.0)


def test_climb_rate_of_a_climb_at_gamma():
    """GIVEN theta = alpha + gamma, wings level WHEN evaluated THEN V sin(gamma)."""
    gamma = math.radians(10.0)
    est = estimate(theta_rad=0.05 + gamma)
    assert codec.climb_rate_m_s(est) == pytest.approx(200.0 * math.sin(gamma), rel=1e-12)


def test_aoa_ssa_telemetry_is_in_degrees(mav):
    msg = autopilot_to(codec.encode_aoa_ssa(T_US, estimate(beta_rad=-0.01)), mav, mav)
    assert (msg.time_usec, msg.AOA, msg.SSA) == (
        T_US,
        pytest.approx(math.degrees(0.05)),
        pytest.approx(math.degrees(-0.01)),
    )


def test_controller_status_round_trips_through_the_dialect(mav):
    """GIVEN plain arrays WHEN sent as F16_CONTROLLER_STATUS THEN they come back (float32)."""
    rng = np.random.default_rng(14)
    arrays = {
        name: rng.normal(0, 1, 3)
        for name in (
            "target_rad",
            "y_c_rad",
            "e1_rad",
            "s",
            "m1_hat",
            "m2_hat",
            "u1_rad",
            "u2_rad",
            "surface_cmd_rad",
        )
    }
    msg = codec.encode_controller_status(
        time_us=T_US,
        controller=mav.F16_CONTROLLER_BASELINE,
        mode=mav.F16_FLIGHT_MODE_HOLD,
        rejected_samples=70000,
        **arrays,
    )
    msg = autopilot_to(msg, mav, mav)
    assert msg.get_msgId() == 52500
    got = codec.decode_controller_status(msg)
    assert (got.time_us, got.controller, got.mode, got.rejected_samples) == (T_US, 1, 1, 65535)
    for name, values in arrays.items():
        np.testing.assert_allclose(getattr(got, name), values, rtol=1e-6)
    again = codec.encode_controller_status(**dataclasses.asdict(got))
    assert list(again.s) == list(msg.s)


def test_controller_status_refuses_arrays_of_the_wrong_length():
    arrays = dict.fromkeys(
        (
            "target_rad",
            "y_c_rad",
            "e1_rad",
            "s",
            "m1_hat",
            "m2_hat",
            "u1_rad",
            "u2_rad",
            "surface_cmd_rad",
        ),
        (0.0, 0.0, 0.0),
    )
    arrays["s"] = (0.0, 0.0)
    with pytest.raises(ValueError, match="s needs 3"):
        codec.encode_controller_status(
            time_us=0, controller=0, mode=0, rejected_samples=0, **arrays
        )


def test_heartbeat_says_fixed_wing_armed_mode_and_failsafe(mav):
    msg = autopilot_to(
        codec.encode_heartbeat(armed=True, mode=mav.F16_FLIGHT_MODE_HOLD, critical=True), mav, mav
    )
    assert (msg.type, msg.autopilot) == (mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_GENERIC)
    assert msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert msg.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert (msg.custom_mode, msg.system_status) == (1, mav.MAV_STATE_CRITICAL)
    idle = codec.encode_heartbeat()
    assert not idle.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert idle.system_status == mav.MAV_STATE_STANDBY


@pytest.mark.parametrize(
    ("fresh", "estimate_ok", "healthy"),
    [(True, True, True), (False, True, False), (True, False, False)],
)
def test_sys_status_health_is_what_a_ground_station_reads(mav, fresh, estimate_ok, healthy):
    msg = autopilot_to(
        codec.encode_sys_status(
            sensors_fresh=fresh,
            estimate_healthy=estimate_ok,
            controller_engaged=True,
            rejections=70000,
            malformed=3,
        ),
        mav,
        mav,
    )
    enabled = msg.onboard_control_sensors_enabled
    assert ((enabled & msg.onboard_control_sensors_health) == enabled) is healthy
    assert enabled & mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    assert (msg.errors_count1, msg.errors_comm) == (65535, 3)


def test_sys_status_carries_loop_load_and_overruns(mav):
    # GIVEN a step taking 23.4 % of its period and 70 000 overruns WHEN sent
    msg = autopilot_to(
        codec.encode_sys_status(
            sensors_fresh=True,
            estimate_healthy=True,
            controller_engaged=True,
            rejections=0,
            malformed=0,
            load_frac=0.234,
            overruns=70000,
        ),
        mav,
        mav,
    )
    # THEN load is in 0.1 % and the overrun count saturates at the field's range
    assert (msg.load, msg.errors_count2) == (234, 65535)


def test_pack_for_log_gives_the_mavlink2_frame():
    frame = codec.pack_for_log(codec.encode_heartbeat())
    assert frame[0] == 0xFD
    assert (frame[5], frame[6]) == (1, 1)  # system, component


# ---------------------------------------------------------------- GCS -> autopilot
@pytest.mark.parametrize("stock_command", [False, True])
def test_attitude_target_decodes_from_either_command(mav, stock_command):
    """GIVEN alpha/beta/phi 10/0/50 deg WHEN sent as the dialect's command or USER_1 THEN rad."""
    target = AttitudeTarget(math.radians(10.0), 0.0, math.radians(50.0))
    msg = codec.encode_attitude_target(target, 1, 1, stock_command=stock_command)
    parsed = autopilot_to(msg, mav, mav)
    assert parsed.command == (31010 if stock_command else 52100)
    got = codec.decode_attitude_target(parsed)
    assert got.alpha_rad == pytest.approx(target.alpha_rad, rel=1e-6)
    assert got.beta_rad == 0.0
    assert got.phi_rad == pytest.approx(target.phi_rad, rel=1e-6)


def test_user_1_from_a_stock_ground_station_decodes_to_the_target(mav):
    msg = stock.MAVLink_command_long_message(
        1, 1, stock.MAV_CMD_USER_1, 0, 2.659, -1.0, 0.0, 0, 0, 0, 0
    )
    frame = bytes(msg.pack(stock.MAVLink(None, 255, 190)))
    rx = mav.MAVLink(None)
    (parsed,) = rx.parse_buffer(frame)
    got = codec.decode_attitude_target(parsed)
    assert got == AttitudeTarget(
        pytest.approx(math.radians(2.659)), pytest.approx(math.radians(-1.0)), 0.0
    )


def test_other_commands_and_messages_are_not_targets(mav):
    other = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_USER_2, 0, 1, 2, 3, 0, 0, 0, 0)
    assert codec.decode_attitude_target(other) is None
    heartbeat = mav.MAVLink_heartbeat_message(
        mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
    )
    assert codec.decode_attitude_target(heartbeat) is None


def test_target_command_carries_its_effective_time(mav):
    """GIVEN a target for t = 10 s WHEN decoded THEN the target and 10 000 000 us."""
    target = AttitudeTarget(math.radians(-2.0), 0.0, 0.0)
    msg = autopilot_to(
        codec.encode_attitude_target(target, 1, 1, effective_us=10_000_000), mav, mav
    )
    got, effective_us = codec.decode_target_command(msg)
    assert effective_us == 10_000_000
    assert got.alpha_rad == pytest.approx(target.alpha_rad, rel=1e-6)
    now = codec.encode_attitude_target(target, 1, 1)
    assert codec.decode_target_command(now)[1] is None
    assert codec.decode_target_command(codec.encode_heartbeat()) is None


def test_commands_addressing_and_arming(mav):
    arm = mav.MAVLink_command_long_message(
        1, 1, codec.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
    )
    assert codec.command_id(arm) == 400 and codec.arm_requested(arm)
    assert codec.addressed_to(arm, 1) and not codec.addressed_to(arm, 2)
    arm.param1 = 0.0
    arm.target_system = 0
    assert not codec.arm_requested(arm) and codec.addressed_to(arm, 2)


def test_protocol_constants_are_the_dialects(mav):
    assert codec.MAV_CMD_COMPONENT_ARM_DISARM == mav.MAV_CMD_COMPONENT_ARM_DISARM
    for name in ("ACCEPTED", "TEMPORARILY_REJECTED", "DENIED", "UNSUPPORTED", "FAILED"):
        assert getattr(codec, f"MAV_RESULT_{name}") == getattr(mav, f"MAV_RESULT_{name}")


def test_command_ack_round_trips(mav):
    msg = autopilot_to(codec.encode_command_ack(52100, codec.MAV_RESULT_DENIED), mav, mav)
    assert (msg.command, msg.result) == (52100, 2)


def test_statustext_is_ascii_and_cut_at_50_characters(mav):
    msg = autopilot_to(
        codec.encode_statustext(4, "target refused: |phi| 95 deg ° " + "x" * 40), mav, mav
    )
    assert msg.severity == 4
    assert len(msg.text) == 50 and msg.text.startswith("target refused: |phi| 95 deg ? ")


def test_parameter_protocol_round_trips(mav):
    msg = autopilot_to(codec.encode_param_value("TSMC_K1_ALPHA", 10.0, 3, 40), mav, mav)
    assert (msg.param_id, msg.param_value, msg.param_index, msg.param_count) == (
        "TSMC_K1_ALPHA",
        10.0,
        3,
        40,
    )
    assert msg.param_type == mav.MAV_PARAM_TYPE_REAL32
    read = mav.MAVLink_param_request_read_message(1, 1, b"TSMC_K1_ALPHA", -1)
    assert codec.decode_param_request_read(autopilot_to(read, mav, mav)) == ("TSMC_K1_ALPHA", -1)
    put = mav.MAVLink_param_set_message(1, 1, b"TSMC_K2_PHI", 0.1, mav.MAV_PARAM_TYPE_REAL32)
    name, value, kind = codec.decode_param_set(autopilot_to(put, mav, mav))
    assert (name, value, kind) == (
        "TSMC_K2_PHI",
        pytest.approx(0.1, rel=1e-7),
        "MAV_PARAM_TYPE_REAL32",
    )
    with pytest.raises(ValueError):
        codec.encode_param_value("A_NAME_LONGER_THAN_16", 1.0, 0, 1)


# ---------------------------------------------------------------- total encoders
FLOAT32_MAX = float(np.finfo(np.float32).max)
EXTREMES = [1e20, -1e20, 1e300, -1e300, math.inf, -math.inf, math.nan, 3.5e38, -3.5e38]


def _same(a, b):
    return a == b or (math.isnan(a) and math.isnan(b))


def _expected_f32(value):
    """What a float32 field must carry: NaN and inf as they are, finite values saturated."""
    if math.isfinite(value) and abs(value) > FLOAT32_MAX:
        return math.copysign(FLOAT32_MAX, value)
    return float(np.float32(value))


@pytest.mark.parametrize("value", EXTREMES)
def test_controller_status_packs_any_value_saturating_beyond_float32(mav, value):
    # GIVEN every signal of the controller status at an extreme value (a runaway estimate)
    arrays = {
        name: [value, 0.5, value]
        for name in (
            "target_rad",
            "y_c_rad",
            "e1_rad",
            "s",
            "m1_hat",
            "m2_hat",
            "u1_rad",
            "u2_rad",
            "surface_cmd_rad",
        )
    }
    # WHEN it is encoded and packed for the log (this raised OverflowError for 1e20 rad/s)
    msg = codec.encode_controller_status(
        time_us=2**70, controller=0, mode=0, rejected_samples=10**9, **arrays
    )
    frame = codec.pack_for_log(msg)
    # THEN it packs, and reads back saturated at float32's limit (NaN, inf unchanged)
    (back,) = mav.MAVLink(None).parse_buffer(frame)
    status = codec.decode_controller_status(back)
    assert _same(float(status.s[0]), _expected_f32(value)) and float(status.s[1]) == 0.5
    assert status.time_us == 2**64 - 1 and status.rejected_samples == 65535


@pytest.mark.parametrize("value", EXTREMES)
def test_telemetry_of_an_extreme_estimate_packs(mav, value):
    # GIVEN an estimate with every number at an extreme value
    est = estimate(
        alpha_rad=value,
        beta_rad=value,
        phi_rad=value,
        theta_rad=value,
        psi_rad=value,
        omega_b_rad_s=np.array([value, value, value]),
        airspeed_m_s=value,
        altitude_m=value,
        qbar_pa=value,
    )
    # WHEN ATTITUDE, VFR_HUD and AOA_SSA are encoded and packed THEN nothing raises
    for msg in (
        codec.encode_attitude(4000, est),
        codec.encode_vfr_hud(est, value),
        codec.encode_aoa_ssa(T_US, est),
    ):
        (back,) = mav.MAVLink(None).parse_buffer(codec.pack_for_log(msg))
        assert back.get_type() == msg.get_type()
    (att,) = mav.MAVLink(None).parse_buffer(codec.pack_for_log(codec.encode_attitude(4000, est)))
    assert _same(att.roll, _expected_f32(value))


@pytest.mark.parametrize("value", EXTREMES)
def test_a_surface_command_of_any_value_packs(mav, value):
    cmd = SurfaceCommand(T_US, value, value, value, value)
    back = answer_of(cmd, mav)
    assert _same(back.controls[3], _expected_f32(value))


def test_ordinary_values_travel_unchanged_through_the_total_encoders():
    from autopilot.mavlink.codec.telemetry import wire_float

    for v in (0.0, -0.0, 1.5, -1e-30, 3.4e38, -FLOAT32_MAX, 1e-45):
        assert wire_float(v) == v
