"""What the plant link does to a frame's values, applied in process without MAVLink bytes.

The wire is deterministic: every float field travels as float32, every scaled integer
(lat/lon in 1e-7 deg, alt in mm, speeds in cm/s) is rounded and saturated by the plant's
codec, and the flight computer's decoder refuses any field outside its bound. This module
applies exactly that to a plant frame and hands out what the flight computer's
:class:`~autopilot.mavlink.assembler.FrameAssembler` would have assembled from the bytes:
the same :class:`~autopilot.messages.SensorFrame`, the same reported surfaces, the same
refusals counted by field. The command goes back the same way (float32 controls
normalised by the limits, then denormalised by the plant).

Each scaling is taken from the codecs themselves, never restated: the plant's integer
helpers (:func:`~sitl_plant.mavlink.codec.wire.lat_lon_alt`,
:func:`~sitl_plant.mavlink.codec.wire.int16`), its pressure altitude, the shared
:mod:`simlink.wire` constants, the flight computer's bounds
(:func:`~autopilot.mavlink.codec.field_bounds.checked`), its geodesy
(:func:`~autopilot.mavlink.codec.wire.geo_position`) and its float saturation
(:func:`~autopilot.mavlink.codec.telemetry.wire_float`). Float32 rounding is ``struct``'s
``"f"`` format, the very conversion pymavlink packs with (so a finite value beyond float32's
range raises ``OverflowError`` here as it does in the encoder). The truth message
(``HIL_STATE_QUATERNION``) is left out: the flight computer's assembler does not read it.

``tests/gcs_tools/test_wire_equivalent.py`` compares this path with the real codecs, byte
path against value path, over random frames (edge values, bounds and NaN included) and over
a whole paper run.
"""

from __future__ import annotations

import math
import struct
from collections import Counter
from collections.abc import Sequence

import numpy as np

from autopilot.mavlink.codec.field_bounds import (
    FIELD_BOUNDS,
    FieldRefusedError,
    checked,
    checked_sample_time,
)
from autopilot.mavlink.codec.telemetry import wire_float
from autopilot.mavlink.codec.wire import geo_position, surface_limits
from autopilot.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    SurfaceCommand,
    VaneSample,
)
from simlink.wire import CELSIUS_ZERO_K, PA_PER_HPA, GeoOrigin
from sitl_plant.mavlink.codec.air_data import pressure_altitude_m
from sitl_plant.mavlink.codec.wire import int16, lat_lon_alt
from sitl_plant.messages import ActuatorCommand, FloatArray

_F2 = struct.Struct("<2f")
_F3 = struct.Struct("<3f")
_F4 = struct.Struct("<4f")
_F13 = struct.Struct("<13f")  #: the float fields of HIL_SENSOR, in its field order


def _fields(*names: str) -> tuple[tuple[str, float, float], ...]:
    """Each named field with its bound (from the flight computer's table), in order."""
    return tuple((name, FIELD_BOUNDS[name].low, FIELD_BOUNDS[name].high) for name in names)


def check_in_order(fields: tuple[tuple[str, float, float], ...], values: Sequence[float]) -> None:
    """Refuse, as :func:`checked` would field by field, the first value outside its bound.

    Parameters
    ----------
    fields : tuple
        (``MESSAGE.field``, low, high) per value, in the order the decoder checks them.
    values : sequence of float
        The wire values.

    Raises
    ------
    FieldRefusedError
        Naming the first field whose value is NaN, infinite or outside its bound.
    """
    for (name, low, high), v in zip(fields, values, strict=True):
        if not low <= v <= high:  # the bounds are finite: False for NaN and infinities
            checked(name, v)


_AOA_SSA = _fields("AOA_SSA.AOA", "AOA_SSA.SSA")
_GPS_HOME = _fields("HIL_GPS.lat", "HIL_GPS.lon")
_GPS_FIX = _fields(
    "HIL_GPS.lat", "HIL_GPS.lon", "HIL_GPS.alt", "HIL_GPS.vn", "HIL_GPS.ve", "HIL_GPS.vd"
)
_ACTUATORS = _fields(
    "ACTUATOR_OUTPUT_STATUS.throttle",
    "ACTUATOR_OUTPUT_STATUS.elevator",
    "ACTUATOR_OUTPUT_STATUS.aileron",
    "ACTUATOR_OUTPUT_STATUS.rudder",
)
_IMU = _fields(*(f"HIL_SENSOR.{n}" for n in ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro")))
_MAG = _fields("HIL_SENSOR.xmag", "HIL_SENSOR.ymag", "HIL_SENSOR.zmag")
_BARO = _fields("HIL_SENSOR.temperature", "HIL_SENSOR.abs_pressure")
_PITOT = _fields("HIL_SENSOR.diff_pressure")


def float32(values: tuple[float, ...], fmt: struct.Struct) -> tuple[float, ...]:
    """The values as float32 fields carry them (struct's rounding, as pymavlink packs)."""
    return fmt.unpack(fmt.pack(*values))


class WireEquivalentLink:
    """The plant link in process: the assembler's frames from the plant's values.

    Holds what :class:`~autopilot.mavlink.assembler.FrameAssembler` holds between
    messages (the home, the vanes and fix waiting for their frame, the last reported
    surfaces and throttle, the refusals by field) and changes it as the assembler does
    when fed the plant's messages for one frame in the order the plant sends them.

    Parameters
    ----------
    limits_rad : FloatArray
        (3,) elevator, aileron, rudder position limits, rad (both sides' normalisation).
    origin : GeoOrigin
        Geodetic position of the plant's NED origin.
    """

    def __init__(self, limits_rad: FloatArray, origin: GeoOrigin) -> None:
        self.limits_rad = surface_limits(limits_rad)
        self._limits = tuple(float(v) for v in self.limits_rad)
        self.origin = origin
        self.home: GeoOrigin | None = None
        self._vanes: VaneSample | None = None
        self._gps: GpsSample | None = None
        self.positions_rad: FloatArray | None = None  #: last reported surface positions
        self.throttle_frac: float | None = None  #: last reported throttle
        self.refused: Counter[str] = Counter()  #: refused messages, by ``MESSAGE.field``

    def frame(
        self,
        samples: SensorFrame,
        surfaces_rad: FloatArray,
        throttle_frac: float,
        truth: object = None,
    ) -> SensorFrame | None:
        """One plant frame through the link: the frame the flight computer assembles.

        Parameters
        ----------
        samples : SensorFrame
            The plant's sensor samples of the frame.
        surfaces_rad : FloatArray
            (3,) actual elevator, aileron, rudder, rad (``ACTUATOR_OUTPUT_STATUS``).
        throttle_frac : float
            Throttle in force, 0..1.
        truth : SensorTruth, optional
            The true state the plant sends with the frame (``HIL_STATE_QUATERNION``, for
            logs); the flight computer's assembler does not read it, so neither does this.

        Returns
        -------
        SensorFrame or None
            The assembled frame, or None if its ``HIL_SENSOR`` (or the vanes or fix that
            came with it) was refused; :attr:`positions_rad` and :attr:`throttle_frac`
            are then the reported actuators.
        """
        if samples.vanes is not None:
            self._take_vanes(samples.vanes)
        if samples.gps is not None:
            self._take_gps(samples.gps)
        self._take_actuators(surfaces_rad, throttle_frac)
        try:
            imu, mag, baro, pitot = self._hil_sensor(samples)
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return None
        return self._assemble(imu, mag, baro, pitot)

    def _take_vanes(self, vanes: VaneSample) -> None:
        aoa, ssa = float32((math.degrees(vanes.alpha_rad), math.degrees(vanes.beta_rad)), _F2)
        try:
            check_in_order(_AOA_SSA, (aoa, ssa))
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return
        self._vanes = VaneSample(int(vanes.time_us), math.radians(aoa), math.radians(ssa))

    def _take_gps(self, gps: GpsSample) -> None:
        lat, lon, alt = lat_lon_alt(gps.position_ned_m, self.origin)
        vn, ve, vd = (int16(100.0 * float(v)) for v in gps.velocity_ned_m_s)
        home = self.home
        try:
            if home is None:
                check_in_order(_GPS_HOME, (lat, lon))
                home = GeoOrigin(lat_deg=float(lat) * 1e-7, lon_deg=float(lon) * 1e-7)
            check_in_order(_GPS_FIX, (lat, lon, alt, vn, ve, vd))
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return
        velocity = np.array([float(vn), float(ve), float(vd)]) * 0.01
        position = geo_position(lat, lon, alt, home)
        self.home, self._gps = home, GpsSample(int(gps.time_us), position, velocity)

    def _take_actuators(self, surfaces_rad: FloatArray, throttle_frac: float) -> None:
        e, a, r = self._limits
        s = surfaces_rad
        values = float32((float(s[0]) / e, float(s[1]) / a, float(s[2]) / r, throttle_frac), _F4)
        try:
            check_in_order(_ACTUATORS, (values[3], values[0], values[1], values[2]))
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return
        self.positions_rad = np.array(values[:3]) * self.limits_rad
        self.throttle_frac = values[3]

    def _hil_sensor(
        self, samples: SensorFrame
    ) -> tuple[ImuSample, MagSample | None, BaroSample | None, PitotSample | None]:
        acc, gyro = samples.imu.specific_force_b_m_s2, samples.imu.omega_b_rad_s
        mag = (0.0, 0.0, 0.0) if samples.mag is None else samples.mag.field_b_gauss
        abs_hpa = diff_hpa = pressure_alt = temperature_c = 0.0
        if samples.baro is not None:
            abs_hpa = samples.baro.static_pressure_pa / PA_PER_HPA
            pressure_alt = pressure_altitude_m(samples.baro.static_pressure_pa)
            temperature_c = samples.baro.temperature_k - CELSIUS_ZERO_K
        if samples.pitot is not None:
            diff_hpa = samples.pitot.differential_pressure_pa / PA_PER_HPA
        v = float32(
            (
                float(acc[0]),
                float(acc[1]),
                float(acc[2]),
                float(gyro[0]),
                float(gyro[1]),
                float(gyro[2]),
                float(mag[0]),
                float(mag[1]),
                float(mag[2]),
                float(abs_hpa),
                float(diff_hpa),
                float(pressure_alt),
                float(temperature_c),
            ),
            _F13,
        )
        time_us = int(samples.time_us)
        check_in_order(_IMU, v[0:6])
        imu = ImuSample(time_us, np.array(v[0:3]), np.array(v[3:6]))
        mag_sample = baro = pitot = None
        if samples.mag is not None:
            check_in_order(_MAG, v[6:9])
            mag_sample = MagSample(time_us, np.array(v[6:9]))
        if samples.baro is not None:
            check_in_order(_BARO, (v[12], v[9]))
            baro = BaroSample(time_us, v[9] * PA_PER_HPA, v[12] + CELSIUS_ZERO_K)
        if samples.pitot is not None:
            check_in_order(_PITOT, v[10:11])
            pitot = PitotSample(time_us, v[10] * PA_PER_HPA)
        return imu, mag_sample, baro, pitot

    def _assemble(
        self,
        imu: ImuSample,
        mag: MagSample | None,
        baro: BaroSample | None,
        pitot: PitotSample | None,
    ) -> SensorFrame | None:
        vanes, gps = self._vanes, self._gps
        try:
            if vanes is not None:
                checked_sample_time("AOA_SSA.time_usec", vanes.time_us, imu.time_us)
            if gps is not None:
                checked_sample_time("HIL_GPS.time_usec", gps.time_us, imu.time_us)
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            if refused.field.startswith("AOA_SSA."):
                self._vanes = None
            else:
                self._gps = None
            return None
        self._vanes = self._gps = None
        return SensorFrame(
            time_us=imu.time_us, imu=imu, mag=mag, baro=baro, pitot=pitot, vanes=vanes, gps=gps
        )

    def command(self, cmd: SurfaceCommand) -> ActuatorCommand:
        """The flight computer's command as the plant decodes it from the wire.

        Parameters
        ----------
        cmd : SurfaceCommand
            Surfaces rad and throttle, as the flight step gave them.

        Returns
        -------
        ActuatorCommand
            ``HIL_ACTUATOR_CONTROLS`` decoded: each surface / limit as float32 (saturated
            at float32's range), times the limit; the throttle as float32.
        """
        e, a, r = self._limits
        c = float32(
            (
                wire_float(cmd.elevator_rad / e),
                wire_float(cmd.aileron_rad / a),
                wire_float(cmd.rudder_rad / r),
                wire_float(cmd.throttle_frac),
            ),
            _F4,
        )
        return ActuatorCommand(
            elevator_rad=c[0] * e, aileron_rad=c[1] * a, rudder_rad=c[2] * r, throttle_frac=c[3]
        )


def reported(link: WireEquivalentLink) -> tuple[np.ndarray | None, float | None]:
    """The actuators' reported (surfaces, throttle), as the flight computer last decoded them."""
    return link.positions_rad, link.throttle_frac
