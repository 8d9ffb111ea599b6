"""The wire-equivalent link delivers what the MAVLink bytes deliver, to the last bit.

The reference is the real codecs: the plant's encoder packs MAVLink 2 bytes, the flight
computer's parser and frame assembler decode them (and the command the other way). Over
seeded random frames, edge values at the field bounds, NaN and infinities included, and over
a whole paper run, the two links must give bit-identical frames, reported actuators,
refusals and commands.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import struct

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from autopilot.mavlink.codec.field_bounds import FIELD_BOUNDS
from autopilot.messages import SurfaceCommand
from gcs_tools.closed_loop import prepare
from gcs_tools.estimated_loop import ORIGIN, _ByteLink, fly_estimated
from gcs_tools.scenario import load_scenario
from gcs_tools.wire_equivalent import WireEquivalentLink
from sitl_plant.config import load_plant_config
from sitl_plant.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    SensorTruth,
    VaneSample,
)
from sitl_plant.sensor_config import load_sensor_config

from ..conftest import CONFIGS  # noqa: TID252

LIMITS = np.radians([25.0, 21.5, 30.0])
F32_MAX = float(np.finfo(np.float32).max)


def bits(value: object) -> object:
    """A value as comparable bits: arrays and floats by their bytes (NaN equals NaN)."""
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, float):
        return struct.pack("<d", value)
    if dataclasses.is_dataclass(value):
        return tuple((f.name, bits(getattr(value, f.name))) for f in dataclasses.fields(value))
    return value


def edge(rng: np.random.Generator, low: float, high: float, scale: float) -> float:
    """A value near a bound (either side, within a float32 ulp or so), a special, or typical."""
    pick = rng.integers(0, 8)
    if pick == 0:
        return math.nan
    if pick == 1:
        return math.inf * rng.choice([-1.0, 1.0])
    if pick in (2, 3):
        bound = low if pick == 2 else high
        ulp = max(abs(bound), 1.0) * 2.0**-23
        return bound + float(rng.uniform(-3.0, 3.0)) * ulp
    return float(rng.normal(0.0, scale))


def value(rng: np.random.Generator, field: str, scale: float, extreme: float) -> float:
    """Mostly typical; with probability ``extreme`` a value at the edges of ``field``."""
    if rng.random() < extreme:
        b = FIELD_BOUNDS[field]
        return edge(rng, b.low, b.high, scale)
    return float(rng.normal(0.0, scale))


def random_frame(rng: np.random.Generator, time_us: int, extreme: float) -> SensorFrame:
    """A plant frame with random sensors present and values at or beyond the bounds."""

    def vec(kind: str, names: tuple[str, ...], scale: float) -> np.ndarray:
        return np.array([value(rng, f"{kind}.{n}", scale, extreme) for n in names])

    imu = ImuSample(
        time_us,
        vec("HIL_SENSOR", ("xacc", "yacc", "zacc"), 20.0),
        vec("HIL_SENSOR", ("xgyro", "ygyro", "zgyro"), 1.0),
    )
    mag = baro = pitot = vanes = gps = None
    if rng.random() < 0.5:
        mag = MagSample(time_us, vec("HIL_SENSOR", ("xmag", "ymag", "zmag"), 0.4))
    if rng.random() < 0.5:
        hpa = abs(value(rng, "HIL_SENSOR.abs_pressure", 900.0, extreme))
        celsius = value(rng, "HIL_SENSOR.temperature", 20.0, extreme)
        if rng.random() < 0.1:
            hpa = -hpa  # a negative pressure: NaN pressure altitude on the wire
        baro = BaroSample(time_us, hpa * 100.0, celsius + 273.15)
    if rng.random() < 0.5:
        diff = abs(value(rng, "HIL_SENSOR.diff_pressure", 300.0, extreme))
        pitot = PitotSample(time_us, diff * 100.0)
    if rng.random() < 0.5:
        age = int(rng.choice([0, 1000, 9_999_999, 10_000_000, 10_000_001, -1]))
        aoa = value(rng, "AOA_SSA.AOA", 10.0, extreme)
        ssa = value(rng, "AOA_SSA.SSA", 3.0, extreme)
        vanes = VaneSample(time_us - age, math.radians(aoa), math.radians(ssa))
    if rng.random() < 0.5:
        age = int(rng.choice([100_000, 0, 10_000_001, -4000]))
        pos = np.array([*rng.normal(0.0, 5000.0, 2), rng.uniform(-12000.0, 900.0)])
        if rng.random() < extreme:
            # beyond the latitude, longitude and altitude bounds, or not a number
            pos[rng.integers(0, 3)] = rng.choice([1.1e7, -2.1e7, 2.0e6, -1.0e8, math.nan])
        vel = rng.normal(0.0, 200.0, 3)
        if rng.random() < extreme:
            vel[rng.integers(0, 3)] = rng.choice([400.0, -400.0, 327.675, math.nan])
        gps = GpsSample(time_us - age, pos, vel)
    return SensorFrame(time_us, imu, mag, baro, pitot, vanes, gps)


def some_truth(time_us: int) -> SensorTruth:
    """A plausible true state (the truth message must pack; no one reads it)."""
    return SensorTruth(
        time_us=time_us,
        quaternion_bn=np.array([1.0, 0.0, 0.0, 0.0]),
        omega_b_rad_s=np.zeros(3),
        omega_dot_b_rad_s2=np.zeros(3),
        specific_force_b_m_s2=np.array([0.0, 0.0, -9.8]),
        position_ned_m=np.array([0.0, 0.0, -3000.0]),
        velocity_ned_m_s=np.array([150.0, 0.0, 0.0]),
        static_pressure_pa=70000.0,
        temperature_k=268.0,
        mach=0.46,
        airspeed_m_s=150.0,
        alpha_rad=0.05,
        beta_rad=0.0,
    )


def random_surfaces(rng: np.random.Generator, extreme: float) -> tuple[np.ndarray, float]:
    """Actual surfaces (rad) and throttle, at times at the 1.5x bound or beyond."""
    names = ("elevator", "aileron", "rudder")
    norm = np.array([value(rng, f"ACTUATOR_OUTPUT_STATUS.{n}", 0.3, extreme) for n in names])
    throttle = abs(value(rng, "ACTUATOR_OUTPUT_STATUS.throttle", 0.5, extreme))
    return norm * LIMITS, throttle


@pytest.mark.parametrize("seed", range(4))
def test_random_frames_decode_the_same_as_the_bytes(seed: int):
    # GIVEN a byte link (real codecs) and the wire-equivalent link, fed the same frames,
    # with sensors present at random and a third of the values at or beyond their bounds
    rng = np.random.default_rng(seed)
    wire, fast = _ByteLink(LIMITS), WireEquivalentLink(LIMITS, ORIGIN)
    refusals = 0
    for k in range(400):
        time_us = 20_000_000 + 4000 * k
        samples = random_frame(rng, time_us, extreme=0.05 if seed < 2 else 0.3)
        surfaces, throttle = random_surfaces(rng, 0.2)
        # WHEN both carry the frame
        expected = wire.frame(samples, surfaces, throttle, some_truth(time_us))
        got = fast.frame(samples, surfaces, throttle)
        # THEN the assembled frame, the reported actuators, the home and every refusal
        # counted by field are bit-identical
        assert bits(got) == bits(expected), k
        assert bits(fast.positions_rad) == bits(wire.positions_rad), k
        assert bits(fast.throttle_frac) == bits(wire.throttle_frac), k
        assert bits(fast.home) == bits(wire.assembler.home), k
        assert fast.refused == wire.assembler.refused, k
        refusals = sum(fast.refused.values())
    # AND the edge values did reach the bounds (refusals happened, frames got through)
    assert refusals > 0


def test_float32_rounding_at_a_bound_is_the_wires():
    # GIVEN an acceleration just above the 160 m/s^2 bound that rounds down to it in float32,
    # and one that rounds above it
    link = WireEquivalentLink(LIMITS, ORIGIN)
    below = np.nextafter(np.float32(160.0), np.float32(0.0))
    above = float(np.nextafter(np.float32(160.0), np.float32(200.0)))
    just_above = 160.0 + (above - 160.0) / 4.0  # nearest float32 is 160.0
    imu = ImuSample(0, np.array([just_above, 0.0, float(below)]), np.zeros(3))
    # WHEN each is carried
    frame = link.frame(SensorFrame(0, imu), np.zeros(3), 0.5)
    refused = link.frame(
        SensorFrame(4000, ImuSample(4000, np.array([above, 0.0, 0.0]), np.zeros(3))),
        np.zeros(3),
        0.5,
    )
    # THEN the first arrives as exactly 160.0 (accepted), the second is refused by its field
    assert frame is not None and frame.imu.specific_force_b_m_s2[0] == 160.0
    assert refused is None and link.refused == {"HIL_SENSOR.xacc": 1}


@pytest.mark.parametrize("seed", range(2))
def test_random_commands_come_back_the_same_as_the_bytes(seed: int):
    # GIVEN commands at, near and far beyond the limits (beyond float32, NaN, infinite)
    rng = np.random.default_rng(100 + seed)
    wire, fast = _ByteLink(LIMITS), WireEquivalentLink(LIMITS, ORIGIN)
    specials = [math.nan, math.inf, -math.inf, 1e39, -1e300, F32_MAX, 0.0, -0.0, 5e-324]
    for k in range(2000):
        values = [
            float(rng.choice(specials)) if rng.random() < 0.2 else float(rng.normal(0.0, lim))
            for lim in (*LIMITS, 0.5)
        ]
        cmd = SurfaceCommand(4000 * k, *values)
        # WHEN both carry it to the plant
        # THEN the plant decodes the same command, bit for bit
        assert bits(fast.command(cmd)) == bits(wire.command(cmd)), values


@functools.cache
def paper_run(wire: str):
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    setup = prepare(scenario, "tsmc", load_plant_config(CONFIGS / "plant.toml"), autopilot)
    sensors = load_sensor_config(CONFIGS / "sensors.toml")
    return fly_estimated(setup, sensors.params, sensors.seed, wire=wire)


def test_a_whole_paper_run_flies_the_same_numbers_on_both_links():
    # GIVEN the paper scenario (uncertainties on) flown on the EKF through the real codecs
    # and through the wire-equivalent link
    by_bytes, by_values = paper_run("bytes"), paper_run("equivalent")
    # THEN every record, the actuator stream first, is bit-identical, and so are the
    # estimates and the EKF's rejections
    assert by_values.loop.time_s.size == 5000
    for name in ("command_rad", "surface_rad", "truth", "target_rad", "diagnostics"):
        assert bits(getattr(by_values.loop, name)) == bits(getattr(by_bytes.loop, name)), name
    assert bits(by_values.estimate) == bits(by_bytes.estimate)
    assert by_values.rejections == by_bytes.rejections


def test_an_unknown_wire_is_refused():
    with pytest.raises(ValueError, match="wire must be one of"):
        fly_estimated(None, None, 0, wire="udp")  # type: ignore[arg-type]
