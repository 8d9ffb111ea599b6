"""The plant's compiled frame lane: from the flight computer's answer to the next frame's bytes.

In lockstep on an unsigned link, once a frame has gone out, the answer to it is offered to
:func:`sitl_plant.simulation.compiled_frame.answer_and_advance` before the parser sees it
(:attr:`simlink.endpoint.MavlinkEndpoint.lane`): it checks and takes the command, flies
the period, samples the sensors and packs the next frame, which the server sends as it is
(:meth:`~simlink.endpoint.MavlinkEndpoint.send_packed`). While the lane flies, the plant's
state lives in its arrays; the server's Python objects (the frame, its samples and truth,
the command, the noise generator's position) are rebuilt from them whenever the Python
path takes over (:meth:`PlantLane.leave`): an answer the lane declines, a resend, the end
of the run. The noise is drawn in blocks from the run's generator, and the generator is
put back exactly where the Python path would have left it (``Generator.standard_normal``
draws each value afresh from the bit stream, so ``n + m`` values are the values of ``n``
then ``m``).

``tests/sitl_plant/test_frame_lane.py`` holds the two paths equal: a plant with the lane
and one without, given the same answers, send the same datagrams byte for byte.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from simlink import frame_codec as fcodec
from simlink.wire import (
    CELSIUS_ZERO_K,
    GPS_FIX_3D,
    PA_PER_HPA,
    SEA_LEVEL_DENSITY_KG_M3,
    STANDARD_GRAVITY_M_S2,
    clip_int,
    earth_radii_m,
)
from sitl_plant.dynamics.outputs import compute_sensor_truth
from sitl_plant.mavlink import codec
from sitl_plant.mavlink.codec import air_data, sensor_link
from sitl_plant.mavlink.codec.wire import UINT16_UNKNOWN
from sitl_plant.messages import ActuatorCommand, PlantState
from sitl_plant.sensors import compiled as sc
from sitl_plant.sensors.air_data import BARO_DRAWS, PITOT_DRAWS, VANE_DRAWS
from sitl_plant.sensors.gps import GPS_DRAWS
from sitl_plant.sensors.imu import IMU_DRAWS
from sitl_plant.sensors.magnetometer import MAG_DRAWS
from sitl_plant.simulation import compiled_frame as cf
from sitl_plant.simulation.frame import PlantFrame, truth_of

BLOCK = 4096  #: standard-normal draws taken from the generator at once
#: the most one frame draws (every sensor due)
_MOST_DRAWS = IMU_DRAWS + MAG_DRAWS + BARO_DRAWS + PITOT_DRAWS + VANE_DRAWS + GPS_DRAWS
_MAX_FRAMES = 4  #: frames an answer datagram may hold (one is taken)


class PlantLane:
    """The compiled lane of one :class:`~sitl_plant.runtime.server.PlantServer`.

    Parameters
    ----------
    server : PlantServer
        The shell whose state the lane takes over and gives back (typed loosely: the
        server imports this module).
    """

    def __init__(self, server: Any) -> None:
        self.server = server
        dialect = codec.DIALECT
        lays = fcodec.layouts(dialect, (*cf.INBOUND, *cf.OUTBOUND))
        out = [lays[n] for n in cf.OUTBOUND]

        s = server.settings
        model = server.model
        origin = s.geo_origin
        o_m, o_n = earth_radii_m(origin.lat_deg)
        quality = sensor_link.NOMINAL_GPS_QUALITY
        k = np.zeros(cf.N_K)
        k[cf.K_LIMITS : cf.K_LIMITS + 3] = server.limits
        k[cf.K_STEP_S] = model.step_us * 1e-6
        k[cf.K_ORIGIN_LAT], k[cf.K_ORIGIN_LON] = origin.lat_deg, origin.lon_deg
        k[cf.K_ORIGIN_M] = o_m
        k[cf.K_ORIGIN_NCOS] = o_n * math.cos(math.radians(origin.lat_deg))
        k[cf.K_PA_PER_HPA], k[cf.K_CELSIUS_ZERO] = PA_PER_HPA, CELSIUS_ZERO_K
        k[cf.K_TO_MG] = 1000.0 / STANDARD_GRAVITY_M_S2
        k[cf.K_SEA_DENSITY], k[cf.K_FIX_3D] = SEA_LEVEL_DENSITY_KG_M3, GPS_FIX_3D
        k[cf.K_EPH] = clip_int(100.0 * quality.hdop, 0, UINT16_UNKNOWN - 1)
        k[cf.K_EPV] = clip_int(100.0 * quality.vdop, 0, UINT16_UNKNOWN - 1)
        k[cf.K_SATS] = clip_int(quality.satellites_visible, 0, 254)
        k[cf.K_UNKNOWN16] = UINT16_UNKNOWN
        k[cf.K_IMU_BITS], k[cf.K_MAG_BITS] = sensor_link.IMU_BITS, sensor_link.MAG_BITS
        k[cf.K_BARO_BITS], k[cf.K_PITOT_BITS] = sensor_link.BARO_BITS, sensor_link.PITOT_BITS
        k[cf.K_FC_SYS], k[cf.K_FC_COMP] = s.autopilot_system_id, s.autopilot_component_id
        k[cf.K_OWN_SYS], k[cf.K_OWN_COMP] = s.system_id, s.component_id
        isa = air_data  # the encoder's own constants, so the kernel computes its numbers
        k[cf.K_ISA_SL_PA], k[cf.K_ISA_SL_K] = isa._ISA_SEA_LEVEL_PA, isa._ISA_SEA_LEVEL_K  # noqa: SLF001
        k[cf.K_ISA_LAPSE] = isa._ISA_LAPSE_K_M  # noqa: SLF001
        k[cf.K_ISA_EXP] = isa._ISA_TROPOSPHERE_EXPONENT  # noqa: SLF001
        k[cf.K_ISA_R] = isa._ISA_R_J_KG_K  # noqa: SLF001
        k[cf.K_ISA_TROP_PA], k[cf.K_ISA_TROP_K] = isa._ISA_TROPOPAUSE_PA, isa._ISA_TROPOPAUSE_K  # noqa: SLF001
        k[cf.K_ISA_TROP_M], k[cf.K_G] = isa._ISA_TROPOPAUSE_M, STANDARD_GRAVITY_M_S2  # noqa: SLF001
        s_c, s_p = sc.sensor_constants(server.sensor_params)
        fields = (cf.AOA_FIELDS, cf.GPS_FIELDS, cf.TRUTH_FIELDS, cf.ACT_FIELDS, cf.SENSOR_FIELDS)
        spec = (*zip(cf.OUTBOUND, fields, strict=True), (cf.INBOUND[0], cf.ANSWER_FIELDS))
        outbound = (
            fcodec.codec_table(dialect, spec),
            np.array([s.system_id, s.component_id, 0], dtype=np.int64),
        )
        params, tables, engine = model.packed
        self.fixed = (
            params,
            tables,
            engine,
            int(server.n_steps),
            int(model.step_us),
            k,
            s_c,
            s_p,
            outbound,
        )
        frame_bytes = sum(m.size + fcodec.HEADER_LEN + fcodec.CRC_LEN for m in out)
        self.buffers = (
            np.zeros((_MAX_FRAMES, fcodec.N_F), dtype=np.int64),
            np.zeros(fcodec.MAX_VALUES),
            tuple(np.zeros(m.n_values) for m in out),
            np.zeros(frame_bytes, dtype=np.uint8),
        )
        self.memory: tuple[Any, ...] | None = None  #: the state while the lane flies
        self._rng_state: dict[str, Any] | None = None  #: the generator before the block
        self.datagram = b""  #: the next frame, packed
        self.messages = 0  #: frames in it
        #: the frame out whose answer the lane may take (set when it is sent, cleared when
        #: taken: one answer per frame)
        self.awaiting_us: int | None = None
        self.taken_us: int | None = None  #: the frame whose answer the lane took last
        self.flown = 0  #: periods the lane flew
        self.declined = 0  #: answers offered and declined

    @property
    def active(self) -> bool:
        """True while the lane holds the plant's state."""
        return self.memory is not None

    @property
    def time_us(self) -> int:
        """The plant's time, us (the lane's while it flies)."""
        if self.memory is None:
            return int(self.server.frame.aircraft.time_us)
        return int(self.memory[1][0])

    def _memory(self, rng: np.random.Generator) -> tuple[Any, ...]:
        """The server's state as the kernel's memory, drawing a first block from ``rng``."""
        srv = self.server
        aircraft = srv.frame.aircraft
        packed = sc.pack_sensors(srv.frame.sensors)
        command = srv.command.validated_array()
        truth = compute_sensor_truth(aircraft.x, command, aircraft.time_s, *srv.model.packed)
        scalars = np.array((aircraft.time_us, int(aircraft.envelope_exceeded), 0), dtype=np.int64)
        return (
            aircraft.x.copy(),
            scalars,
            command,
            truth,
            sc.raw_samples(srv.samples),
            packed.ss,
            packed.sn,
            packed.gps_t,
            packed.gps_pv,
            packed.cursor,
            rng.standard_normal(BLOCK),
        )

    def warm_up(self) -> None:
        """Load (or compile) the kernel before the flight: an empty datagram, declined."""
        memory = self._memory(np.random.default_rng(0))
        cf.answer_and_advance(
            np.frombuffer(bytes(16), dtype=np.uint8), 0, memory, self.fixed, self.buffers
        )

    def enter(self) -> bool:
        """Take the plant's state over for the answer to the frame just sent (if it can)."""
        srv = self.server
        if self.memory is not None:
            return True
        if len(srv.frame.sensors.gps_pending) > sc.GPS_CAPACITY:
            return False
        self._rng_state = srv.rng.bit_generator.state
        self.memory = self._memory(srv.rng)
        return True

    def leave(self) -> None:
        """Give the state back to the server's Python objects (a no-op if not holding it)."""
        memory = self.memory
        if memory is None:
            return
        srv = self.server
        x, scalars, command, tr, s = memory[0], memory[1], memory[2], memory[3], memory[4]
        time_us = int(scalars[0])
        packed = sc.PackedSensors(memory[5], memory[6], memory[7], memory[8], memory[9])
        srv.frame = PlantFrame(
            PlantState(time_us, x.copy(), bool(scalars[1])), sc.unpack_sensors(packed)
        )
        srv.samples = sc.samples_of(time_us, s)
        srv.truth = truth_of(time_us, srv.frame.aircraft.x, tr.copy())
        srv.command = ActuatorCommand(*(float(v) for v in command))
        self._reposition(int(memory[9][sc.CUR_DRAW]))
        self.memory = None
        self.awaiting_us = None

    def _reposition(self, used: int) -> None:
        """Put the generator where the Python path would be after ``used`` draws of the block."""
        rng = self.server.rng
        rng.bit_generator.state = self._rng_state
        rng.standard_normal(used)

    def _refill(self) -> None:
        """A fresh block of draws once the one in use may not hold a whole frame."""
        memory = self.memory
        assert memory is not None
        cursor = memory[9]
        if BLOCK - int(cursor[sc.CUR_DRAW]) >= _MOST_DRAWS:
            return
        self._reposition(int(cursor[sc.CUR_DRAW]))
        rng = self.server.rng
        self._rng_state = rng.bit_generator.state
        cursor[sc.CUR_DRAW] = 0
        self.memory = (*memory[:10], rng.standard_normal(BLOCK))

    def __call__(self, data: bytes, address: tuple[str, int], read_s: float) -> int | None:
        """The endpoint's lane: take the answer to the frame out and fly on, or leave it."""
        memory = self.memory
        srv = self.server
        if memory is None or self.awaiting_us != int(memory[1][0]):
            return None
        self._refill()
        memory = self.memory
        assert memory is not None
        time_us = int(memory[1][0])
        # A heartbeat due now goes out between this answer and the next frame, as the
        # Python path sends it after its advance: the frame is packed after its number.
        due = srv._heartbeat_due()  # noqa: SLF001 - the server's own step, in its order
        memory[1][2] = (srv.link.next_seq + int(due)) % 256
        code, length, messages, _ = cf.answer_and_advance(
            np.frombuffer(data, dtype=np.uint8), len(data), memory, self.fixed, self.buffers
        )
        if code == cf.DECLINED:
            self.declined += 1
            self.leave()
            return None
        if code == cf.UNPACKABLE:
            self.leave()
            raise OverflowError(
                f"the plant's frame at {self.time_us} us has a value MAVLink cannot carry "
                "(a float beyond float32's range, an infinite integer field) or more GPS "
                "fixes in flight than the ring holds"
            )
        srv.stats.latency.record(srv.elapsed_since_sent_us())
        if due:
            srv._heartbeat()  # noqa: SLF001
        self.taken_us, self.awaiting_us = time_us, None
        self.datagram = self.buffers[3][:length].tobytes()
        self.messages = int(messages)
        self.flown += 1
        return 1
