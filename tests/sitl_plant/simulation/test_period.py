"""One sensor-frame period of the plant: the noise block, the aircraft, the outputs, the sensors.

``sitl_plant.simulation.period`` advances the plant's record one period at a time. These
tests hold it to references outside it: numpy's generator (a call of ``n + m`` values is a
call of ``n`` then ``m``), the physics of trimmed level flight (it holds; the
accelerometers read gravity in body axes), the tables' envelope, and the sensors' rates
in ``configs/sensors.toml``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.messages import ActuatorCommand
from sitl_plant.sensor_config import load_sensor_config
from sitl_plant.sensors import compiled as sc
from sitl_plant.simulation import period
from sitl_plant.simulation.model import step
from sitl_plant.trim.solver import TrimRequest, trim

CONFIGS = Path(__file__).resolve().parents[3] / "configs"
FRAME_US = 4000  #: the shipped sensor-frame period (IMU at 250 Hz)
BLOCK = period.NOISE_BLOCK
SEED = 20240611
G_M_S2 = 9.80665  #: configs/plant.toml gravity_m_s2


@pytest.fixture(scope="module")
def sensor_params():
    return load_sensor_config(CONFIGS / "sensors.toml").params


@pytest.fixture(scope="module")
def trimmed(standard_model):
    """Straight and level at 200 m/s, 4000 m, heading north (the project's trim solver)."""
    return trim(TrimRequest(200.0, 4000.0), standard_model)


@pytest.fixture(scope="module")
def model(standard_model, sensor_params):
    return period.model_record(
        standard_model, sensor_params, FRAME_US // standard_model.step_us,
        np.zeros(period.N_ENCODER),
    )  # fmt: skip


def _trim_record(trimmed) -> np.recarray:
    """The plant's record at the trim without sensors (truth feedback)."""
    aircraft = trimmed.state()
    return period.start_record(
        aircraft.time_us, aircraft.x, trimmed.command.validated_array(), None, None
    )


def _noise_record(rng: np.random.Generator, used: int) -> np.recarray:
    """A record holding a block drawn from ``rng`` whose first ``used`` draws are taken."""
    plant = np.zeros(1, dtype=period.plant_dtype()).view(np.recarray)
    plant[0].z = rng.standard_normal(BLOCK)
    plant[0].cursor[sc.CUR_DRAW] = used
    return plant


# ---------------------------------------------------------------- the noise block


def test_numpy_draws_n_plus_m_as_n_then_m():
    # The premise of the noise block, checked on numpy itself: one call of n + m values
    # gives the values of a call of n and then one of m, and leaves the generator equal.
    one, two = np.random.default_rng(SEED), np.random.default_rng(SEED)
    joined = one.standard_normal(BLOCK + 1000)
    split = np.concatenate([two.standard_normal(BLOCK), two.standard_normal(1000)])
    np.testing.assert_array_equal(joined, split)
    assert one.bit_generator.state == two.bit_generator.state


@pytest.mark.parametrize("left", [1, 7, period.MOST_DRAWS - 1])
def test_a_refill_keeps_the_generators_draw_sequence(left):
    """GIVEN a block drawn from a generator with only ``left`` (< a frame's) draws unused
    WHEN it is refilled from that generator
    THEN z[:left] is the unused tail, then come exactly the next values of a second
    generator of the same seed advanced by the same number of draws (equally: values
    BLOCK - left .. 2 BLOCK - left of one long call), the cursor is back at 0, and both
    generators go on drawing the same values."""
    rng = np.random.default_rng(SEED)
    used = BLOCK - left
    plant = _noise_record(rng, used)
    tail = plant[0].z[used:].copy()
    period.refill_noise(plant, rng)
    z = plant[0].z
    twin = np.random.default_rng(SEED)
    first = twin.standard_normal(BLOCK)
    fresh = twin.standard_normal(used)
    np.testing.assert_array_equal(z[:left], tail)
    np.testing.assert_array_equal(z[:left], first[used:])
    np.testing.assert_array_equal(z[left:], fresh)
    whole = np.random.default_rng(SEED).standard_normal(2 * BLOCK - left)
    np.testing.assert_array_equal(z, whole[used:])
    assert plant[0].cursor[sc.CUR_DRAW] == 0
    np.testing.assert_array_equal(rng.standard_normal(16), twin.standard_normal(16))


@pytest.mark.parametrize("used", [0, 26, 1000, BLOCK - period.MOST_DRAWS])
def test_a_refill_is_a_no_op_while_the_block_holds_a_whole_frame(used):
    # GIVEN at least a whole frame's draws (every sensor due) left in the block
    rng = np.random.default_rng(SEED)
    plant = _noise_record(rng, used)
    before = plant[0].z.copy()
    # WHEN it is refilled THEN nothing changes and the generator is not drawn from
    period.refill_noise(plant, rng)
    np.testing.assert_array_equal(plant[0].z, before)
    assert plant[0].cursor[sc.CUR_DRAW] == used
    twin = np.random.default_rng(SEED)
    twin.standard_normal(BLOCK)
    np.testing.assert_array_equal(rng.standard_normal(16), twin.standard_normal(16))


def test_a_frame_with_every_sensor_due_takes_the_most_draws(standard_model, trimmed, sensor_params):
    """GIVEN the sensors switched on at the trim WHEN they take their first samples (every
    sensor due at t = 0) THEN the frame took 12 IMU draws (gyro and accel noise, gyro and
    accel bias walks), 3 magnetometer, 2 baro, 1 pitot, 2 vanes and 6 GPS: 26, the most."""
    assert period.MOST_DRAWS == 12 + 3 + 2 + 1 + 2 + 6
    rng = np.random.default_rng(SEED)
    plant = period.initial_record(standard_model, trimmed, sensor_params, FRAME_US, rng)
    assert plant[0].cursor[sc.CUR_DRAW] == period.MOST_DRAWS
    assert plant[0].samples[sc.S_HAS_MAG : sc.S_HAS_VANES + 1].tolist() == [1.0] * 4


# ---------------------------------------------------------------- the aircraft


def test_advance_aircraft_moves_time_by_one_period_and_the_trim_holds(
    standard_model, trimmed, model
):
    """GIVEN the 200 m/s, 4000 m level trim and its command held
    WHEN 25 periods are advanced (0.1 s)
    THEN each advances time_us by n_sub * step_us = 4 * 1000 us, stays inside the tables,
    and the flight holds: 20 m flown north (200 m/s for 0.1 s, heading north), airspeed,
    altitude and alpha at the trim's, no rates built up."""
    plant = _trim_record(trimmed)
    assert model[0].n_sub == 4 and model[0].step_us == 1000 == standard_model.step_us
    x0 = plant[0].x.copy()
    for k in range(1, 26):
        assert period.advance_aircraft(plant, model, plant[0].time_us * 1e-6)
        assert plant[0].time_us == k * FRAME_US
    assert not plant[0].envelope_exceeded
    x = plant[0].x
    assert x[sl.NORTH] - x0[sl.NORTH] == pytest.approx(20.0, abs=1e-6)
    assert abs(x[sl.EAST] - x0[sl.EAST]) < 1e-9 and abs(x[sl.DOWN] - x0[sl.DOWN]) < 1e-6
    assert np.abs(x[sl.P : sl.R + 1]).max() < 1e-9
    np.testing.assert_allclose(x[sl.U : sl.W + 1], x0[sl.U : sl.W + 1], rtol=0, atol=1e-6)
    assert period.observe(plant, model)
    out = plant[0].outputs
    assert out[po.OUT_AIRSPEED] == pytest.approx(200.0, abs=1e-6)
    assert out[po.OUT_ALTITUDE] == pytest.approx(4000.0, abs=1e-6)
    assert out[po.OUT_ALPHA] == pytest.approx(trimmed.condition.alpha_rad, abs=1e-9)


def test_one_period_is_n_sub_steps_of_the_models_python_face(standard_model, trimmed, model):
    # GIVEN the trim perturbed by an elevator 1 deg down WHEN one period is advanced
    # THEN the state is the one simulation.model.step gives after n_sub integration steps
    plant = _trim_record(trimmed)
    plant[0].command[sl.CMD_ELEVATOR] += math.radians(1.0)
    command = ActuatorCommand(*plant[0].command.tolist())
    period.advance_aircraft(plant, model, 0.0)
    expected = step(trimmed.state(), command, standard_model, 4)
    np.testing.assert_array_equal(plant[0].x, expected.x)
    assert plant[0].time_us == expected.time_us == FRAME_US


def test_advance_aircraft_flags_a_state_outside_the_tables(trimmed, model):
    # GIVEN the trim with the velocity turned to alpha 60 deg (the tables end at 45)
    plant = _trim_record(trimmed)
    plant[0].x = _alpha_beta_state(trimmed, 60.0, 0.0)
    # WHEN it is advanced THEN it reports leaving the tables and the record keeps the flag
    assert not period.advance_aircraft(plant, model, 0.0)
    assert plant[0].envelope_exceeded


def _descending_record(trimmed, altitude_m: float, dive_deg: float) -> np.recarray:
    """The trim record at ``altitude_m``, its attitude pitched ``dive_deg`` nose down.

    The body velocity is the trim's, so alpha stays at the trim's and the flight path
    points ``dive_deg`` below the horizon: the aircraft sinks at 200 m/s * sin(dive).
    """
    plant = _trim_record(trimmed)
    x = plant[0].x
    theta = trimmed.condition.alpha_rad - math.radians(dive_deg)  # heading north, wings level
    x[sl.QW : sl.QZ + 1] = (math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0)
    x[sl.DOWN] = -altitude_m
    return plant


def test_advance_aircraft_ends_the_flight_on_the_period_that_reaches_the_ground(trimmed, model):
    """GIVEN the aircraft 1 m above the terrain (sea level), diving 30 deg at 200 m/s
    (it sinks 100 m/s: 0.4 m a period) WHEN periods are advanced THEN the first two fly on
    (0.6 m, 0.2 m left) and the third, which would take it to -0.2 m, latches
    ground_contact and says it cannot fly on; the flag stays set."""
    assert period.GROUND_ALTITUDE_M == 0.0
    plant = _descending_record(trimmed, 1.0, 30.0)
    flown = [period.advance_aircraft(plant, model, plant[0].time_us * 1e-6) for _ in range(3)]
    assert flown == [True, True, False]
    assert plant[0].ground_contact and not plant[0].envelope_exceeded
    assert -plant[0].x[sl.DOWN] == pytest.approx(-0.2, abs=0.01)
    assert not period.advance_aircraft(plant, model, plant[0].time_us * 1e-6)
    assert plant[0].ground_contact


def test_level_flight_just_above_the_terrain_flies_on(trimmed, model):
    # GIVEN the level trim 0.5 m above the terrain WHEN 25 periods are advanced THEN it
    # flies on: level flight neither climbs nor sinks, so the ground is never reached
    plant = _descending_record(trimmed, 0.5, 0.0)
    assert all(period.advance_aircraft(plant, model, plant[0].time_us * 1e-6) for _ in range(25))
    assert not plant[0].ground_contact


# ---------------------------------------------------------------- the outputs


def test_observe_gives_the_trims_outputs(trimmed, model):
    # GIVEN the trim record WHEN observed THEN True and the trim's alpha = theta, 200 m/s,
    # 4000 m, wings level, and a normal load factor of cos(theta) (lift balances the weight)
    plant = _trim_record(trimmed)
    assert period.observe(plant, model)
    out = plant[0].outputs
    assert out[po.OUT_ALPHA] == pytest.approx(trimmed.condition.alpha_rad, abs=1e-12)
    assert out[po.OUT_THETA] == pytest.approx(trimmed.condition.theta_rad, abs=1e-12)
    assert out[po.OUT_AIRSPEED] == pytest.approx(200.0, abs=1e-9)
    assert out[po.OUT_ALTITUDE] == pytest.approx(4000.0, abs=1e-9)
    assert abs(out[po.OUT_BETA]) < 1e-12 and abs(out[po.OUT_PHI]) < 1e-12
    assert out[po.OUT_NZ] == pytest.approx(math.cos(trimmed.condition.theta_rad), abs=1e-6)


def _alpha_beta_state(trimmed, alpha_deg: float, beta_deg: float) -> np.ndarray:
    """The trim's state with its 200 m/s body velocity at the given alpha and beta."""
    x = trimmed.state().x.copy()
    a, b, v = math.radians(alpha_deg), math.radians(beta_deg), 200.0
    x[sl.U : sl.W + 1] = (
        v * math.cos(a) * math.cos(b),
        v * math.sin(b),
        v * math.sin(a) * math.cos(b),
    )
    return x


@pytest.mark.parametrize(
    "change",
    ["nan state", "nan rate", "inf position", "alpha 60 deg", "alpha -15 deg", "beta 35 deg"],
)
def test_observe_gives_nan_and_false_off_the_tables_or_not_finite(trimmed, model, change):
    """GIVEN the trim record with its state made non-finite or taken off the tables
    (alpha -10..45 deg, |beta| <= 30 deg) WHEN observed THEN False and every output NaN."""
    plant = _trim_record(trimmed)
    x = plant[0].x
    if change == "nan state":
        x[:] = math.nan
    elif change == "nan rate":
        x[sl.Q] = math.nan
    elif change == "inf position":
        x[sl.NORTH] = math.inf
    else:
        alpha, beta = {"alpha 60 deg": (60, 0), "alpha -15 deg": (-15, 0), "beta 35 deg": (2, 35)}[
            change
        ]
        x[:] = _alpha_beta_state(trimmed, alpha, beta)
    plant[0].outputs = 1.0
    assert not period.observe(plant, model)
    assert np.isnan(plant[0].outputs).all()


def test_observe_takes_states_just_inside_the_tables(trimmed, model):
    # GIVEN alpha 44 deg, beta -29 deg (inside -10..45, +-30) THEN observed, those angles out
    plant = _trim_record(trimmed)
    plant[0].x = _alpha_beta_state(trimmed, 44.0, -29.0)
    assert period.observe(plant, model)
    assert plant[0].outputs[po.OUT_ALPHA] == pytest.approx(math.radians(44.0), abs=1e-9)
    assert plant[0].outputs[po.OUT_BETA] == pytest.approx(math.radians(-29.0), abs=1e-9)


# ---------------------------------------------------------------- the sensors


def _fly_a_second(standard_model, trimmed, sensor_params, model, seed=SEED):
    """The sensors' first frame at the trim, then 250 frames (1 s) with the trim held."""
    rng = np.random.default_rng(seed)
    plant = period.initial_record(standard_model, trimmed, sensor_params, FRAME_US, rng)
    frames = [(int(plant[0].time_us), plant[0].samples.copy())]
    for _ in range(250):
        assert period.advance_aircraft(plant, model, plant[0].time_us * 1e-6)
        assert period.sense(plant, model)
        frames.append((int(plant[0].time_us), plant[0].samples.copy()))
        period.refill_noise(plant, rng)
    return frames


@pytest.fixture(scope="module")
def a_second(standard_model, trimmed, sensor_params, model):
    return _fly_a_second(standard_model, trimmed, sensor_params, model)


def test_the_imu_reads_gravity_in_body_axes_in_level_trimmed_flight(
    a_second, trimmed, sensor_params
):
    """GIVEN level trimmed flight (no acceleration) at pitch theta = alpha = 1.665 deg
    WHEN the IMU samples for a second
    THEN its specific force is gravity's reaction in body axes, (g sin theta, 0,
    -g cos theta) = (0.285, 0, -9.806) m/s^2, within 5 sigma of its white noise and turn-on
    bias at every frame (and its mean within 5 bias sigmas), and the gyros read 0 within 5
    sigma of theirs."""
    theta = trimmed.condition.theta_rad
    assert math.degrees(theta) == pytest.approx(1.665, abs=0.01)
    expected = np.array([G_M_S2 * math.sin(theta), 0.0, -G_M_S2 * math.cos(theta)])
    imu = sensor_params.imu
    accel_sigma = math.hypot(imu.accel_sigma_m_s2, imu.accel_bias_sigma_m_s2)
    gyro_sigma = math.hypot(imu.gyro_sigma_rad_s, imu.gyro_bias_sigma_rad_s)
    accel = np.array([s[sc.S_ACC : sc.S_ACC + 3] for _, s in a_second])
    gyro = np.array([s[sc.S_GYRO : sc.S_GYRO + 3] for _, s in a_second])
    assert np.abs(accel - expected).max() < 5.0 * accel_sigma
    assert np.abs(gyro).max() < 5.0 * gyro_sigma
    mean_tol = 5.0 * imu.accel_bias_sigma_m_s2 + 5.0 * imu.accel_sigma_m_s2 / math.sqrt(251)
    assert np.abs(accel.mean(axis=0) - expected).max() < mean_tol
    # and it is not (0, 0, -g): the pitch shows, 0.285 m/s^2 is many sigmas
    assert accel[:, 0].mean() > 10.0 * accel_sigma


@pytest.mark.parametrize(
    ("flag", "sensor"),
    [
        (sc.S_HAS_MAG, "mag"),
        (sc.S_HAS_BARO, "baro"),
        (sc.S_HAS_PITOT, "pitot"),
        (sc.S_HAS_VANES, "vanes"),
    ],
)
def test_the_air_data_and_magnetometer_sample_at_their_rates(a_second, sensor_params, flag, sensor):
    """GIVEN the shipped suite (magnetometer, baro, pitot and vanes at 50 Hz) WHEN a second
    is flown after the first frame THEN each sampled 1 s / period times (50), every
    period_us exactly, starting at t = 0; the frames between hold NaN for it."""
    period_us = getattr(sensor_params, sensor).period_us
    assert period_us == 20000
    times = [t for t, s in a_second if s[flag] == 1.0]
    assert times[0] == 0
    assert len([t for t in times if t > 0]) == 1_000_000 // period_us
    assert set(np.diff(times)) == {period_us}
    for _, s in a_second:
        assert s[flag] == 1.0 or math.isnan(s[flag])


def test_the_gps_delivers_its_fixes_at_its_rate_after_its_latency(a_second, sensor_params):
    """GIVEN the shipped GPS (10 Hz, 0.1 s latency) WHEN a second is flown THEN a fix is
    delivered every 100 ms from t = 100 ms, 10 in the second, each taken latency_us before
    it arrives, at the aircraft's position within 5 sigma (north grows 200 m/s)."""
    gps = sensor_params.gps
    assert (gps.period_us, gps.latency_us) == (100_000, 100_000)
    fixes = [(t, s) for t, s in a_second if s[sc.S_HAS_GPS] == 1.0]
    times = [t for t, _ in fixes]
    assert times == list(range(gps.latency_us, 1_000_001, gps.period_us))
    assert len(fixes) == 1_000_000 // gps.period_us
    for t, s in fixes:
        taken = int(s[sc.S_GPS_T])
        assert taken == t - gps.latency_us
        north = 200.0 * taken * 1e-6
        assert abs(s[sc.S_GPS_P] - north) < 5.0 * gps.position_horizontal_sigma_m
        assert abs(s[sc.S_GPS_P + 2] + 4000.0) < 5.0 * gps.position_vertical_sigma_m


def test_the_same_seed_gives_the_same_frames(
    standard_model, trimmed, sensor_params, model, a_second
):
    # GIVEN a second flown twice from the same seed (refilling as it goes) THEN the samples
    # are the same bit for bit; another seed gives other samples
    again = _fly_a_second(standard_model, trimmed, sensor_params, model)
    for (t1, s1), (t2, s2) in zip(a_second, again, strict=True):
        assert t1 == t2
        np.testing.assert_array_equal(s1, s2)
    other = _fly_a_second(standard_model, trimmed, sensor_params, model, seed=SEED + 1)
    assert not np.array_equal(other[5][1][:3], a_second[5][1][:3])
