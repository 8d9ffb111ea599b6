"""A run's time series as a Rerun recording (``.rrd``), for browsing in the Rerun viewer.

Everything sits on the duration timeline ``sim_time`` (simulated seconds) and is sent in
column batches, one ``send_columns`` call per channel. The stream has only a file sink: no
viewer is spawned or connected and nothing leaves the machine.

Scalar channels (angles in degrees for the plots, as in the paper's figures):

- ``/state/<alpha|beta|phi|theta|psi>`` deg, ``/state/<p|q|r>`` deg/s,
  ``/state/airspeed`` m/s, ``/state/altitude`` m: the true state.
- ``/estimate/<alpha ... r>``: the flight computer's estimate (NaN while not healthy).
- ``/command/target/<axis>``, ``/command/y_c/<axis>`` deg: target y_d and filtered command.
- ``/error/e1/<axis>`` deg: e1 = x1 - y_c from the true state.
- ``/controller/s/<p|q|r>`` deg/s, ``/controller/m1_hat/<axis>`` deg/s,
  ``/controller/m2_hat/<p|q|r>`` deg/s^2, ``/controller/u1/<surface>`` and
  ``/controller/u2/<surface>`` deg: the controller status.
- ``/surface/command/<surface>``, ``/surface/actual/<surface>`` deg.
- ``/status/mode``: flight mode number.

3-D: ``/aircraft`` carries a ``Transform3D`` per step (translation = NED position, m;
rotation = body-to-NED quaternion from the true Euler angles), with a static box model at
``/aircraft/body`` and body axes at ``/aircraft/axes``; ``/trajectory`` is the flown path.
The world root ``/`` is NED (``ViewCoordinates.FRD``: x north, y east, z down).
"""

from __future__ import annotations

import uuid
from pathlib import Path

import numpy as np
import rerun as rr

from autopilot.mavlink import codec
from gcs_tools.replay.flight_series import FlightSeries
from gcs_tools.replay.log_reader import read_tlog

TIMELINE = "sim_time"  #: the recording's timeline, simulated seconds
APPLICATION_ID = "f16_sitl"
AXES = ("alpha", "beta", "phi")
RATES = ("p", "q", "r")
SURFACES = ("elevator", "aileron", "rudder")
_STATE = (
    ("alpha", "deg"),
    ("beta", "deg"),
    ("phi", "deg"),
    ("theta", "deg"),
    ("psi", "deg"),
    ("p", "deg/s"),
    ("q", "deg/s"),
    ("r", "deg/s"),
    ("airspeed", "m/s"),
    ("altitude", "m"),
)
#: Half sizes of the fuselage and wing boxes, m (body FRD): an F-16's 15 m by 9.5 m.
_FUSELAGE_HALF_M = (7.5, 0.7, 0.8)
_WING_HALF_M = (2.0, 4.75, 0.1)

Channel = tuple[str, np.ndarray, str]


def _deg(values: np.ndarray) -> np.ndarray:
    return np.degrees(np.asarray(values, dtype=float))


def _group(prefix: str, names: tuple[str, ...], values: np.ndarray, unit: str) -> list[Channel]:
    return [(f"{prefix}/{name}", values[:, i], unit) for i, name in enumerate(names)]


def scalar_channels(series: FlightSeries) -> list[Channel]:
    """Every scalar channel of the recording.

    Parameters
    ----------
    series : FlightSeries
        The run's time series (SI, rad).

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in display units, unit text.
    """
    truth = np.asarray(series.truth, dtype=float)
    display = np.column_stack([_deg(truth[:, :8]), truth[:, 8:10]])
    estimate = _deg(series.estimate)
    st = series.status
    channels = [(f"/state/{name}", display[:, i], unit) for i, (name, unit) in enumerate(_STATE)]
    channels += [
        (f"/estimate/{name}", estimate[:, i], unit) for i, (name, unit) in enumerate(_STATE[:8])
    ]
    channels += _group("/command/target", AXES, _deg(series.target_rad), "deg")
    channels += _group("/command/y_c", AXES, _deg(series.y_c_rad), "deg")
    channels += _group("/error/e1", AXES, _deg(series.e1_rad), "deg")
    channels += _group("/controller/s", RATES, _deg(st["s"]), "deg/s")
    channels += _group("/controller/m1_hat", AXES, _deg(st["m1_hat"]), "deg/s")
    channels += _group("/controller/m2_hat", RATES, _deg(st["m2_hat"]), "deg/s^2")
    channels += _group("/controller/u1", SURFACES, _deg(st["u1_rad"]), "deg")
    channels += _group("/controller/u2", SURFACES, _deg(st["u2_rad"]), "deg")
    channels += _group("/surface/command", SURFACES, _deg(series.command_rad), "deg")
    channels += _group("/surface/actual", SURFACES, _deg(series.surface_rad), "deg")
    channels.append(("/status/mode", np.asarray(series.mode, dtype=float), "mode"))
    return channels


def quaternion_xyzw_from_euler(
    phi_rad: np.ndarray, theta_rad: np.ndarray, psi_rad: np.ndarray
) -> np.ndarray:
    """Body-to-NED quaternions from 3-2-1 Euler angles, in Rerun's (x, y, z, w) order.

    Parameters
    ----------
    phi_rad, theta_rad, psi_rad : numpy.ndarray
        (n,) roll, pitch and yaw, rad.

    Returns
    -------
    numpy.ndarray
        (n, 4) unit quaternions x, y, z, w of the yaw-pitch-roll (z-y-x) rotation.
    """
    cr, sr = np.cos(phi_rad / 2), np.sin(phi_rad / 2)
    cp, sp = np.cos(theta_rad / 2), np.sin(theta_rad / 2)
    cy, sy = np.cos(psi_rad / 2), np.sin(psi_rad / 2)
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def read_positions_ned_m(run_dir: Path | str, time_s: np.ndarray) -> np.ndarray | None:
    """True NED positions from a run folder's ``plant_link.tlog`` at the series' times.

    Parameters
    ----------
    run_dir : Path or str
        The run folder.
    time_s : numpy.ndarray
        (n,) sample times of the series, s.

    Returns
    -------
    numpy.ndarray or None
        (n, 3) north, east, down, m, about the first truth message's latitude and
        longitude (down = -altitude MSL); ``None`` if the log is missing or holds no
        ``HIL_STATE_QUATERNION`` at one of the times.
    """
    path = Path(run_dir) / "plant_link.tlog"
    if not path.exists():
        return None
    home, positions = None, {}
    for _, msg in read_tlog(path, codec.load_dialect()):
        if msg.get_type() != "HIL_STATE_QUATERNION":
            continue
        if home is None:
            home = codec.GeoOrigin(lat_deg=msg.lat * 1e-7, lon_deg=msg.lon * 1e-7)
        positions[int(msg.time_usec)] = codec.decode_truth(msg, home).position_ned_m
    stamps = np.rint(np.asarray(time_s) * 1e6).astype(np.int64)
    if not all(int(t) in positions for t in stamps):
        return None
    return np.array([positions[int(t)] for t in stamps])


def _log_aircraft(
    rec: rr.RecordingStream,
    series: FlightSeries,
    time_col: rr.TimeColumn,
    position_ned_m: np.ndarray,
) -> None:
    truth = np.asarray(series.truth, dtype=float)
    quat = quaternion_xyzw_from_euler(truth[:, 2], truth[:, 3], truth[:, 4])
    rec.log("/", rr.ViewCoordinates.FRD, static=True)
    rec.log(
        "/aircraft/body",
        rr.Boxes3D(
            half_sizes=[_FUSELAGE_HALF_M, _WING_HALF_M],
            colors=[(150, 160, 170), (110, 120, 130)],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        "/aircraft/axes",
        rr.Arrows3D(
            vectors=[(12.0, 0, 0), (0, 7.0, 0), (0, 0, 5.0)],
            colors=[(230, 60, 60), (60, 200, 60), (60, 100, 230)],
            labels=["x (nose)", "y (right wing)", "z (down)"],
        ),
        static=True,
    )
    rec.log("/trajectory", rr.LineStrips3D([position_ned_m], colors=[(255, 170, 0)]), static=True)
    rec.send_columns(
        "/aircraft",
        indexes=[time_col],
        columns=rr.Transform3D.columns(translation=position_ned_m, quaternion=quat),
    )


def write_rrd(
    series: FlightSeries,
    path: Path | str,
    recording_name: str,
    position_ned_m: np.ndarray | None = None,
) -> Path:
    """Write a run's series as a Rerun recording file.

    Parameters
    ----------
    series : FlightSeries
        The run's time series (SI, rad); ``time_s`` becomes the ``sim_time`` timeline.
    path : Path or str
        The ``.rrd`` file to write (its folder is created if missing).
    recording_name : str
        Name the viewer shows; also seeds the recording id, so a run keeps its id.
    position_ned_m : numpy.ndarray, optional
        (n, 3) north, east, down position, m (e.g. from :func:`read_positions_ned_m`).
        Without it the aircraft sits at north = east = 0, down = -altitude.

    Returns
    -------
    Path
        The file written (complete when this returns).

    Raises
    ------
    RuntimeError
        If Rerun logging is switched off in this process (``RERUN=off``).
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(
        APPLICATION_ID,
        make_default=False,
        make_thread_default=False,
        recording_id=uuid.uuid5(uuid.NAMESPACE_URL, recording_name),
    )
    if not rec.is_enabled():
        raise RuntimeError("Rerun logging is disabled in this process (RERUN=off)")
    rec.save(out)
    rec.send_recording_name(recording_name)
    time_col = rr.TimeColumn(TIMELINE, duration=np.asarray(series.time_s, dtype=float))
    for entity, values, unit in scalar_channels(series):
        leaf = entity.rsplit("/", 1)[-1]
        rec.log(entity, rr.SeriesLines(names=f"{leaf} ({unit})"), static=True)
        rec.send_columns(entity, indexes=[time_col], columns=rr.Scalars.columns(scalars=values))
    if position_ned_m is None:
        altitude_m = np.asarray(series.truth, dtype=float)[:, 9]
        position_ned_m = np.column_stack(
            [np.zeros_like(altitude_m), np.zeros_like(altitude_m), -altitude_m]
        )
    _log_aircraft(rec, series, time_col, np.asarray(position_ned_m, dtype=float))
    rec.disconnect()
    return out
