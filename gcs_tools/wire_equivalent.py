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

import numpy as np

from autopilot.mavlink.codec.field_bounds import (
    FieldRefusedError,
    checked,
    checked_sample_time,
)
from autopilot.mavlink.codec.telemetry import wire_float
from autopilot.mavlink.codec.wire import as_vector, geo_position, surface_limits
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
            self._vanes = VaneSample(
                time_us=int(vanes.time_us),
                alpha_rad=math.radians(checked("AOA_SSA.AOA", aoa)),
                beta_rad=math.radians(checked("AOA_SSA.SSA", ssa)),
            )
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1

    def _take_gps(self, gps: GpsSample) -> None:
        lat, lon, alt = lat_lon_alt(gps.position_ned_m, self.origin)
        vn, ve, vd = (int16(100.0 * float(v)) for v in gps.velocity_ned_m_s)
        try:
            home = self.home
            if home is None:
                home = GeoOrigin(
                    lat_deg=checked("HIL_GPS.lat", lat) * 1e-7,
                    lon_deg=checked("HIL_GPS.lon", lon) * 1e-7,
                )
            for name, value in (("lat", lat), ("lon", lon), ("alt", alt)):
                checked(f"HIL_GPS.{name}", value)
            velocity = as_vector(
                [checked("HIL_GPS.vn", vn), checked("HIL_GPS.ve", ve), checked("HIL_GPS.vd", vd)]
            )
            fix = GpsSample(
                time_us=int(gps.time_us),
                position_ned_m=geo_position(lat, lon, alt, home),
                velocity_ned_m_s=velocity * 0.01,
            )
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return
        self.home, self._gps = home, fix

    def _take_actuators(self, surfaces_rad: FloatArray, throttle_frac: float) -> None:
        e, a, r = self._limits
        s = surfaces_rad
        values = float32((float(s[0]) / e, float(s[1]) / a, float(s[2]) / r, throttle_frac), _F4)
        try:
            throttle = checked("ACTUATOR_OUTPUT_STATUS.throttle", values[3])
            surfaces = as_vector(
                [
                    checked("ACTUATOR_OUTPUT_STATUS.elevator", values[0]),
                    checked("ACTUATOR_OUTPUT_STATUS.aileron", values[1]),
                    checked("ACTUATOR_OUTPUT_STATUS.rudder", values[2]),
                ]
            )
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return
        self.positions_rad, self.throttle_frac = surfaces * self.limits_rad, throttle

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
        imu = ImuSample(
            time_us=time_us,
            specific_force_b_m_s2=as_vector(
                [
                    checked("HIL_SENSOR.xacc", v[0]),
                    checked("HIL_SENSOR.yacc", v[1]),
                    checked("HIL_SENSOR.zacc", v[2]),
                ]
            ),
            omega_b_rad_s=as_vector(
                [
                    checked("HIL_SENSOR.xgyro", v[3]),
                    checked("HIL_SENSOR.ygyro", v[4]),
                    checked("HIL_SENSOR.zgyro", v[5]),
                ]
            ),
        )
        mag_sample = None
        if samples.mag is not None:
            mag_sample = MagSample(
                time_us=time_us,
                field_b_gauss=as_vector(
                    [
                        checked("HIL_SENSOR.xmag", v[6]),
                        checked("HIL_SENSOR.ymag", v[7]),
                        checked("HIL_SENSOR.zmag", v[8]),
                    ]
                ),
            )
        baro = None
        if samples.baro is not None:
            temperature_k = checked("HIL_SENSOR.temperature", v[12]) + CELSIUS_ZERO_K
            baro = BaroSample(
                time_us=time_us,
                static_pressure_pa=checked("HIL_SENSOR.abs_pressure", v[9]) * PA_PER_HPA,
                temperature_k=temperature_k,
            )
        pitot = None
        if samples.pitot is not None:
            diff = checked("HIL_SENSOR.diff_pressure", v[10])
            pitot = PitotSample(time_us=time_us, differential_pressure_pa=diff * PA_PER_HPA)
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
