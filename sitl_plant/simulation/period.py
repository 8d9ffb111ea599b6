"""One sensor-frame period of the plant, compiled: read top to bottom as the physics.

The command from the flight computer is held over the period (zero-order hold): the
servos, forces and rigid body advance by RK4 (:func:`advance_aircraft`); then the sensors
sample the new state (:func:`sense`: the truth they measure, the IMU, magnetometer,
barometer, pitot, vanes and GPS with their noise, ``sitl_plant.sensors.compiled``), or,
on truth feedback, the observable outputs are computed (:func:`observe`). The plant
process calls them for every period, in lockstep and real time, signed or not; the
in-process loops of ``gcs_tools`` call the same ones.

The plant's state travels in one record (:func:`plant_dtype`: the aircraft, the command
held, the sensor truth and samples, the sensors' biases, lags, schedule and the GPS fixes
in flight, a block of noise drawn beforehand from the run's generator) and its model in
another (:func:`model_record`: the packed aerodynamic and engine tables and parameters,
the integration step, the sensor constants, the encoder's constants). The noise: the
standard-normal draws a frame takes are fixed by the sensor schedule alone, and numpy's
``Generator.standard_normal`` draws each value afresh from the bit stream, so a block of
``n + m`` values holds the values of ``n`` then ``m``; :func:`refill_noise` tops the block
up from the generator between frames, so the run draws exactly what one generator call
per frame would.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from simlink.borrowed import borrowed
from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import Airframe, inside_tables, rk4_advance_into
from sitl_plant.dynamics.outputs import compute_outputs, compute_sensor_truth
from sitl_plant.dynamics.packing import unpack_engine, unpack_params, unpack_tables
from sitl_plant.sensors import compiled as sc
from sitl_plant.sensors.air_data import BARO_DRAWS, PITOT_DRAWS, VANE_DRAWS
from sitl_plant.sensors.gps import GPS_DRAWS
from sitl_plant.sensors.imu import IMU_DRAWS
from sitl_plant.sensors.magnetometer import MAG_DRAWS
from sitl_plant.sensors.suite import (
    SensorParams,
    SensorSuiteState,
    initial_sensor_state,
    pack_sensors,
    sensor_constants,
    truth_of,
)
from sitl_plant.simulation.model import PlantModel
from sitl_plant.trim.solver import TrimResult

NOISE_BLOCK = 4096  #: standard-normal draws the plant's record holds at once
#: the most one frame draws (every sensor due)
MOST_DRAWS = IMU_DRAWS + MAG_DRAWS + BARO_DRAWS + PITOT_DRAWS + VANE_DRAWS + GPS_DRAWS
#: the terrain's altitude, m MSL (flat, at sea level): an aircraft at or below it has crashed
GROUND_ALTITUDE_M = 0.0
N_ENCODER = 34  #: constants of the frame's encoder (``mavlink.codec.frame_messages.K_*``)


def plant_dtype() -> np.dtype:
    """The plant's record: everything it keeps between two sensor frames.

    Returns
    -------
    numpy.dtype
        Fields: ``time_us``, ``envelope_exceeded``, ``ground_contact`` (latched: the
        aircraft reached :data:`GROUND_ALTITUDE_M`), the packed aircraft state ``x``
        (``dynamics.state_layout``), the ``command`` held (elevator, aileron, rudder rad,
        throttle), the sensor ``truth`` (``dynamics.outputs.compute_sensor_truth``), the
        observable ``outputs`` (``OUT_*``), the frame's raw ``samples``
        (``sensors.compiled.S_*``), the sensors' state ``ss`` and schedule ``sn``, the GPS
        fixes in flight (``gps_t``, ``gps_pv``), the draws ``cursor``, the noise block ``z``
        and the integrator's ``work`` scratch.
    """
    return np.dtype(
        [
            ("time_us", np.int64),
            ("envelope_exceeded", np.bool_),
            ("ground_contact", np.bool_),
            ("x", np.float64, (sl.N_STATES,)),
            ("command", np.float64, (sl.N_COMMANDS,)),
            ("truth", np.float64, (po.N_TRUTH,)),
            ("outputs", np.float64, (po.N_OUTPUTS,)),
            ("samples", np.float64, (sc.N_S,)),
            ("ss", np.float64, (sc.N_SS,)),
            ("sn", np.int64, (5,)),
            ("gps_t", np.int64, (sc.GPS_CAPACITY,)),
            ("gps_pv", np.float64, (sc.GPS_CAPACITY, 6)),
            ("cursor", np.int64, (sc.N_CURSOR,)),
            ("z", np.float64, (NOISE_BLOCK,)),
            ("work", np.float64, (5, sl.N_STATES)),
        ],
        align=True,
    )


def model_record(
    model: PlantModel, sensor_params: SensorParams | None, n_sub: int, encoder: np.ndarray
) -> np.recarray:
    """The plant's fixed inputs as one read-only record.

    Parameters
    ----------
    model : PlantModel
        The aircraft model (its ``packed`` records).
    sensor_params : SensorParams or None
        The sensor suite (None: no sensors, truth feedback; its constants are zeros).
    n_sub : int
        Integration steps of ``model.step_us`` in one sensor-frame period.
    encoder : numpy.ndarray
        (N_ENCODER,) the frame encoder's constants.

    Returns
    -------
    numpy.recarray
        (1,) with ``params``, ``tables``, ``engine`` (packed), ``step_us``, ``step_s``,
        ``n_sub``, the sensor constants ``sc`` and periods ``sp``, the encoder's ``k``.
    """
    params, tables, engine = model.packed
    if sensor_params is None:
        s_c, s_p = np.zeros(sc.N_SC), np.zeros(sc.N_SP, dtype=np.int64)
    else:
        s_c, s_p = sensor_constants(sensor_params)
    dtype = np.dtype(
        [
            ("params", np.float64, params.shape),
            ("tables", np.float64, tables.shape),
            ("engine", np.float64, engine.shape),
            ("step_us", np.int64),
            ("step_s", np.float64),
            ("n_sub", np.int64),
            ("sc", np.float64, s_c.shape),
            ("sp", np.int64, s_p.shape),
            ("k", np.float64, (N_ENCODER,)),
        ],
        align=True,
    )
    r = np.zeros(1, dtype=dtype).view(np.recarray)
    m = r[0]
    m.params, m.tables, m.engine = params, tables, engine
    m.step_us, m.step_s, m.n_sub = model.step_us, model.step_us * 1e-6, n_sub
    m.sc, m.sp, m.k = s_c, s_p, encoder
    r.flags.writeable = False
    return r


def start_record(
    time_us: int,
    x: np.ndarray,
    command: np.ndarray,
    sensors: SensorSuiteState | None,
    rng: np.random.Generator | None,
) -> np.recarray:
    """The plant's record at a start (the trim), its first block of noise drawn from ``rng``.

    Parameters
    ----------
    time_us : int
        The start's time, us.
    x : numpy.ndarray
        (N_STATES,) the packed aircraft state.
    command : numpy.ndarray
        (N_COMMANDS,) the command held (the trim's).
    sensors : SensorSuiteState or None
        The sensors at switch-on (``sensors.suite.initial_sensor_state``); None: no sensors
        (truth feedback).
    rng : numpy.random.Generator or None
        The run's noise generator (after the switch-on draws); None without sensors.

    Returns
    -------
    numpy.recarray
        (1,) the record; :func:`sense` then takes the first samples.
    """
    r = np.zeros(1, dtype=plant_dtype()).view(np.recarray)
    p = r[0]
    p.time_us, p.x, p.command = time_us, x, command
    if sensors is None or rng is None:
        return r
    packed = pack_sensors(sensors)
    p.ss, p.sn, p.gps_t, p.gps_pv, p.cursor = (
        packed.ss,
        packed.sn,
        packed.gps_t,
        packed.gps_pv,
        packed.cursor,
    )
    p.z = rng.standard_normal(NOISE_BLOCK)
    return r


def initial_record(
    model: PlantModel,
    trimmed: TrimResult,
    sensor_params: SensorParams,
    frame_period_us: int,
    rng: np.random.Generator,
) -> np.recarray:
    """The plant's record at the trim: the sensors switched on and their first samples.

    Parameters
    ----------
    model : PlantModel
        The aircraft model.
    trimmed : TrimResult
        The trim the flight starts from.
    sensor_params : SensorParams
        The sensor suite.
    frame_period_us : int
        Sensor-frame period, us.
    rng : numpy.random.Generator
        The run's noise generator: the turn-on biases are drawn first, then the samples.

    Returns
    -------
    numpy.recarray
        (1,) the record at t = 0.
    """
    aircraft, command = trimmed.state(), trimmed.command.validated_array()
    n_sub = frame_period_us // model.step_us
    m = model_record(model, sensor_params, n_sub, np.zeros(N_ENCODER))
    y = _truth_at(aircraft.x, command, aircraft.time_s, m)
    sensors = initial_sensor_state(truth_of(aircraft.time_us, aircraft.x, y), sensor_params, rng)
    plant = start_record(aircraft.time_us, aircraft.x, command, sensors, rng)
    if not sense(plant, m):
        raise ValueError("the sensors could not take their first samples")
    return plant


@numba.njit(cache=True, error_model="numpy")
def _truth_at(x: np.ndarray, command: np.ndarray, t_s: float, model: np.ndarray) -> np.ndarray:
    """The sensor truth of a state (``dynamics.outputs.compute_sensor_truth``), a new array."""
    params, tables, engine = airframe_of(model)
    return compute_sensor_truth(x, command, t_s, params, tables, engine)


def refill_noise(plant: np.recarray, rng: np.random.Generator) -> None:
    """Top the noise block up from ``rng`` once it may not hold a whole frame's draws.

    The draws not used yet move to the front and fresh ones follow, so the run draws the
    generator's values in order, exactly as one call per frame would.

    Parameters
    ----------
    plant : numpy.recarray
        (1,) the plant's record, written.
    rng : numpy.random.Generator
        The run's noise generator.
    """
    p = plant[0]
    used = int(p.cursor[sc.CUR_DRAW])
    if NOISE_BLOCK - used >= MOST_DRAWS:
        return
    left = NOISE_BLOCK - used
    p.z[:left] = p.z[used:]
    p.z[left:] = rng.standard_normal(used)
    p.cursor[sc.CUR_DRAW] = 0


@numba.njit(cache=True, error_model="numpy")
def airframe_of(model: np.ndarray) -> Airframe:
    """The model record's parameters and tables, as the equations of motion read them.

    The records are borrowed views of the model's arrays: valid while ``model`` lives. A
    compiled loop over many periods takes them once and passes them to each period.

    Parameters
    ----------
    model : numpy.ndarray
        (1,) :func:`model_record`.

    Returns
    -------
    Airframe
        Plant parameters, aerodynamic and thrust tables.
    """
    m = model[0]
    return Airframe(
        unpack_params(borrowed(m.params)), unpack_tables(borrowed(m.tables)),
        unpack_engine(borrowed(m.engine)),
    )  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def advance_aircraft(
    plant: np.ndarray, model: np.ndarray, t0_s: float, airframe: Airframe | None = None
) -> bool:
    """Hold the command over one period: servos, forces and rigid body by RK4.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record: ``x`` advanced, ``time_us`` by one period,
        ``envelope_exceeded`` set if the state left the tables, ``ground_contact`` if it
        reached the ground.
    model : numpy.ndarray
        (1,) :func:`model_record`.
    t0_s : float
        The period's start time for the model, s (the plant's ``time_us * 1e-6``; the
        truth loop's ``k * dt``).
    airframe : Airframe, optional
        :func:`airframe_of` ``model``, taken once by a loop over periods (None: taken here).

    Returns
    -------
    bool
        Whether the aircraft can fly on: the state reached is inside the tables' alpha
        and beta range and above the ground.
    """
    if airframe is None:
        airframe = airframe_of(model)
    p, m = plant[0], model[0]
    x = borrowed(p.x)
    rk4_advance_into(x, borrowed(p.command), t0_s, m.step_s, m.n_sub, airframe, borrowed(p.work))
    p.time_us += m.n_sub * m.step_us
    inside = inside_tables(x)
    if not inside:
        p.envelope_exceeded = True
    if -x[sl.DOWN] <= GROUND_ALTITUDE_M:
        p.ground_contact = True
    return inside and not p.ground_contact


@numba.njit(cache=True, error_model="numpy")
def sense(plant: np.ndarray, model: np.ndarray, airframe: Airframe | None = None) -> bool:
    """The sensors at the plant's time: the truth they measure, then the frame's samples.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record: ``truth`` and ``samples`` written, the sensors' state
        and the draws cursor advanced.
    model : numpy.ndarray
        (1,) :func:`model_record`.
    airframe : Airframe, optional
        :func:`airframe_of` ``model`` (None: taken here).

    Returns
    -------
    bool
        False if more GPS fixes are in flight than the record holds (nothing sampled).
    """
    if airframe is None:
        airframe = airframe_of(model)
    p, m = plant[0], model[0]
    x, t = borrowed(p.x), p.time_us
    p.truth[:] = compute_sensor_truth(
        x, borrowed(p.command), t * 1e-6, airframe.params, airframe.tables, airframe.engine
    )
    samples, ok = sc.sample_packed(
        t, x, borrowed(p.truth),
        sc.PackedSensors(
            borrowed(p.ss), borrowed(p.sn), borrowed(p.gps_t), borrowed(p.gps_pv),
            borrowed(p.cursor),
        ),
        borrowed(p.z), borrowed(m.sc), borrowed(m.sp),
    )  # fmt: skip
    p.samples[:] = samples
    return bool(ok)


@numba.njit(cache=True, error_model="numpy")
def observe(plant: np.ndarray, model: np.ndarray, airframe: Airframe | None = None) -> bool:
    """The observable outputs of the state reached (truth feedback), NaN if it diverged.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record: ``outputs`` written (``OUT_*``, at ``time_us``).
    model : numpy.ndarray
        (1,) :func:`model_record`.
    airframe : Airframe, optional
        :func:`airframe_of` ``model`` (None: taken here).

    Returns
    -------
    bool
        Whether the state is inside the tables and finite (else the outputs are NaN).
    """
    if airframe is None:
        airframe = airframe_of(model)
    p = plant[0]
    x = borrowed(p.x)
    finite = True
    for v in x:
        if not math.isfinite(v):
            finite = False
    if not (inside_tables(x) and finite):
        p.outputs[:] = np.nan
        return False
    params, tables, engine = airframe
    p.outputs[:] = compute_outputs(x, p.command[3], p.time_us * 1e-6, params, tables, engine)
    return True


@numba.njit(cache=True, error_model="numpy")
def fly_period(plant: np.ndarray, model: np.ndarray) -> bool:
    """The plant process's period: :func:`advance_aircraft` at the plant's time, then :func:`sense`.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record, advanced by one period and sampled.
    model : numpy.ndarray
        (1,) :func:`model_record`.

    Returns
    -------
    bool
        False if more GPS fixes are in flight than the record holds (nothing sampled).
    """
    airframe = airframe_of(model)
    advance_aircraft(plant, model, plant[0].time_us * 1e-6, airframe)
    return sense(plant, model, airframe)
