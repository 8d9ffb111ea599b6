"""A run folder's logs as time series, one row per control step.

``plant_link.tlog`` gives the truth (``HIL_STATE_QUATERNION``), the actual surfaces
(``ACTUATOR_OUTPUT_STATUS``) and the commands (``HIL_ACTUATOR_CONTROLS``); ``flight.tlog``
gives the flight computer's estimate (``ATTITUDE``, ``AOA_SSA``) and its controller status
(targets, filtered commands, errors, surfaces, observers). Rows are the frames the flight
computer answered, by ``time_usec``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autopilot.mavlink import codec
from gcs_tools.replay.log_reader import ReadReport, read_tlog
from sitl_plant.mavlink import codec as plant_codec

#: Plant surface limits (elevator, aileron, rudder), rad: the wire's normalisation.
SURFACE_LIMITS_RAD = np.radians([25.0, 21.5, 30.0])


@dataclass(frozen=True, slots=True)
class FlightSeries:
    """Per-step records of a SITL run (SI and rad)."""

    time_s: np.ndarray  #: (n,) frame time, s
    truth: np.ndarray  #: (n, 10) alpha, beta, phi, theta, psi, p, q, r, airspeed, altitude
    estimate: np.ndarray  #: (n, 8) estimated alpha, beta, phi, theta, psi, p, q, r
    target_rad: np.ndarray  #: (n, 3) target alpha, beta, phi
    y_c_rad: np.ndarray  #: (n, 3) filtered command
    command_rad: np.ndarray  #: (n, 3) surface commands as the plant received them
    surface_rad: np.ndarray  #: (n, 3) actual surfaces
    status: dict[str, np.ndarray]  #: (n, 3) e1, s, m1_hat, m2_hat, u1, u2 from the status
    mode: np.ndarray  #: (n,) flight mode per step
    reports: tuple[ReadReport, ...]  #: how each log read went

    @property
    def e1_rad(self) -> np.ndarray:
        """(n, 3) tracking error x1 - y_c from the true state, rad."""
        return self.truth[:, 0:3] - self.y_c_rad


def _truth_row(msg: object) -> list[float]:
    t = codec.decode_truth(msg, None)
    w, x, y, z = (float(v) for v in t.quaternion_bn)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    u, v, wb = r.T @ t.velocity_ned_m_s  # still air: body velocity relative to the air
    speed = math.sqrt(u * u + v * v + wb * wb)
    phi = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = math.asin(max(-1.0, min(1.0, 2 * (w * y - x * z))))
    psi = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [
        math.atan2(wb, u),
        math.asin(v / speed) if speed > 0 else 0.0,
        phi,
        theta,
        psi,
        *t.omega_b_rad_s,
        t.true_airspeed_m_s,
        -t.position_ned_m[2],
    ]


_STATUS_FIELDS = ("target_rad", "y_c_rad", "e1_rad", "s", "m1_hat", "m2_hat", "u1_rad", "u2_rad")


class _Rows:
    """Stamped rows of one message kind in growing numpy arrays (no Python list per row)."""

    def __init__(self, width: int, dtype: type = float) -> None:
        self.time_us = np.empty(4096, dtype=np.int64)
        self.values = np.empty((4096, width), dtype=dtype)
        self.n = 0

    def add(self, time_us: int, row: object) -> None:
        if self.n == len(self.time_us):  # double: amortised O(1), at most twice the rows
            self.time_us = np.resize(self.time_us, 2 * self.n)
            self.values = np.resize(self.values, (2 * self.n, self.values.shape[1]))
        self.time_us[self.n] = time_us
        self.values[self.n] = row
        self.n += 1

    def latest(self) -> tuple[np.ndarray, np.ndarray]:
        """Sorted distinct stamps and, for each, the row recorded last (as a dict would)."""
        backwards = self.time_us[: self.n][::-1]
        times, first_backwards = np.unique(backwards, return_index=True)
        return times, self.values[self.n - 1 - first_backwards]


def _pick(times: np.ndarray, rows: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The rows of ``times`` (every one present in ``rows``)."""
    have, values = rows
    return values[np.searchsorted(have, times)]


def _pick_or_nan(times: np.ndarray, rows: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The rows of ``times``, NaN where a stamp has none."""
    have, values = rows
    out = np.full((len(times), values.shape[1]), math.nan)
    present = np.isin(times, have)
    out[present] = values[np.searchsorted(have, times[present])]
    return out


def _read_plant_link(path: Path, report: ReadReport) -> tuple[_Rows, _Rows, _Rows]:
    truth, surfaces, commands = _Rows(10), _Rows(3), _Rows(3)
    for _, msg in read_tlog(path, codec.load_dialect(), report):
        kind = msg.get_type()
        if kind == "HIL_STATE_QUATERNION":
            truth.add(int(msg.time_usec), _truth_row(msg))
        elif kind == "ACTUATOR_OUTPUT_STATUS":
            surfaces.add(
                int(msg.time_usec), codec.decode_actuator_positions(msg, SURFACE_LIMITS_RAD)[0]
            )
        elif kind == "HIL_ACTUATOR_CONTROLS":
            t, cmd = plant_codec.decode_actuator_controls(msg, SURFACE_LIMITS_RAD)
            commands.add(t, (cmd.elevator_rad, cmd.aileron_rad, cmd.rudder_rad))
    return truth, surfaces, commands


def _read_flight(path: Path, report: ReadReport) -> tuple[_Rows, _Rows, _Rows, _Rows]:
    attitude, flow = _Rows(6), _Rows(2)
    status, mode = _Rows(3 * len(_STATUS_FIELDS)), _Rows(1, np.int64)
    for stamp, msg in read_tlog(path, codec.load_dialect(), report):
        kind = msg.get_type()
        if kind == "ATTITUDE":
            attitude.add(
                stamp,
                (msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed),
            )
        elif kind == "AOA_SSA":
            flow.add(stamp, (math.radians(msg.AOA), math.radians(msg.SSA)))
        elif kind == "F16_CONTROLLER_STATUS":
            st = codec.decode_controller_status(msg)
            status.add(stamp, np.concatenate([getattr(st, k) for k in _STATUS_FIELDS]))
            mode.add(stamp, st.mode)
    return attitude, flow, status, mode


def load_flight_series(run_dir: Path | str) -> FlightSeries:
    """Read a run folder's ``plant_link.tlog`` and ``flight.tlog`` into time series.

    The logs are read record by record into numpy arrays (memory about the size of the
    series, however long the run).

    Raises
    ------
    FileNotFoundError
        If a log is missing (the message names it).
    ValueError
        If the logs share no control step.
    """
    run_dir = Path(run_dir)
    reports = (ReadReport(run_dir / "plant_link.tlog"), ReadReport(run_dir / "flight.tlog"))
    for rep in reports:
        if not rep.path.exists():
            raise FileNotFoundError(f"{rep.path}: no such log in the run folder")
    plant = [rows.latest() for rows in _read_plant_link(reports[0].path, reports[0])]
    attitude, flow, status, mode = (r.latest() for r in _read_flight(reports[1].path, reports[1]))
    truth, surfaces, commands = plant
    times = status[0]
    for rows in (truth, commands, surfaces):
        times = np.intersect1d(times, rows[0], assume_unique=True)
    if not len(times):
        raise ValueError(f"{run_dir}: the logs share no control step")
    st = _pick(times, status)
    fields = {
        k: np.ascontiguousarray(st[:, 3 * i : 3 * i + 3]) for i, k in enumerate(_STATUS_FIELDS)
    }
    return FlightSeries(
        time_s=times * 1e-6,
        truth=_pick(times, truth),
        estimate=np.concatenate([_pick_or_nan(times, flow), _pick_or_nan(times, attitude)], 1),
        target_rad=fields["target_rad"],
        y_c_rad=fields["y_c_rad"],
        command_rad=_pick(times, commands),
        surface_rad=_pick(times, surfaces),
        status={k: fields[k] for k in _STATUS_FIELDS[2:]},
        mode=_pick(times, mode)[:, 0],
        reports=reports,
    )
