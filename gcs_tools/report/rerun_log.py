"""A run's time series as a Rerun recording (``.rrd``), for browsing in the Rerun viewer.

Everything sits on the duration timeline ``sim_time`` (simulated seconds) and is sent in
column batches, one ``send_columns`` call per channel. The stream has only a file sink: no
viewer is spawned or connected and nothing leaves the machine. The live view
(:mod:`gcs_tools.report.live_view`) sends the ground-station link's messages through the
same per-message-kind functions, so both have the same entity paths.

Scalar channels (angles in degrees for the plots, as in the paper's figures):

- ``/state/<alpha|beta|phi|theta|psi>`` deg, ``/state/<p|q|r>`` deg/s,
  ``/state/airspeed`` m/s, ``/state/altitude`` m: the true state.
- ``/estimate/<alpha ... r>``: the flight computer's estimate (NaN while not healthy).
- ``/command/target/<axis>``, ``/command/y_c/<axis>`` deg: target y_d and filtered command.
- ``/error/e1/<axis>`` deg: e1 = x1 - y_c from the true state.
- ``/controller/e1/<axis>`` deg: the controller's own e1 (from its estimate).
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
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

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
#: the aircraft's shapes in body axes (FRD, m; an F-16 is 15 m long, 9.5 m in span), drawn
#: three times their size so the aircraft reads at the camera's distance: fuselage, wing,
#: horizontal tail, fin (up: -z), and the nose in red
_SHAPES_SCALE = 3.0
_SHAPES = (  # (centre, half size, colour)
    ((0.0, 0.0, 0.0), (7.5, 0.7, 0.8), (150, 160, 170)),
    ((0.5, 0.0, 0.0), (2.0, 4.75, 0.1), (110, 120, 130)),
    ((-6.0, 0.0, 0.0), (1.0, 2.8, 0.08), (110, 120, 130)),
    ((-6.0, 0.0, -1.9), (1.1, 0.08, 1.2), (120, 130, 140)),
    ((7.9, 0.0, 0.0), (0.6, 0.5, 0.5), (220, 40, 40)),
)
TRAIL_EVERY = 10  #: steps between two points of the 3-D trail (25 Hz at the 250-Hz frame)
_GRID_SPACING_M = 500.0  #: the ground grid (the terrain at sea level: down = 0)

Channel = tuple[str, np.ndarray, str]


def _deg(values: np.ndarray) -> np.ndarray:
    return np.degrees(np.asarray(values, dtype=float))


def _group(prefix: str, names: tuple[str, ...], values: np.ndarray, unit: str) -> list[Channel]:
    return [(f"{prefix}/{name}", values[:, i], unit) for i, name in enumerate(names)]


# One function per message kind: each owns the entity paths of what that message carries,
# so the recording (from the logs) and the live view (from the ground-station link) log a
# message's values under the same paths.


def truth_channels(truth: np.ndarray) -> list[Channel]:
    """``/state/*``: the true state (``HIL_STATE_QUATERNION``, plant link only).

    Parameters
    ----------
    truth : numpy.ndarray
        (n, 10) alpha, beta, phi, theta, psi (rad), p, q, r (rad/s), airspeed (m/s),
        altitude (m).

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in display units (deg, deg/s, m/s, m), unit text.
    """
    truth = np.asarray(truth, dtype=float)
    display = np.column_stack([_deg(truth[:, :8]), truth[:, 8:10]])
    return [(f"/state/{name}", display[:, i], unit) for i, (name, unit) in enumerate(_STATE)]


def aoa_ssa_channels(alpha_beta_rad: np.ndarray) -> list[Channel]:
    """``/estimate/alpha``, ``/estimate/beta``: the estimated flow angles (``AOA_SSA``).

    Parameters
    ----------
    alpha_beta_rad : numpy.ndarray
        (n, 2) estimated angle of attack and sideslip, rad.

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in deg, unit text.
    """
    values = _deg(alpha_beta_rad)
    return [(f"/estimate/{name}", values[:, i], unit) for i, (name, unit) in enumerate(_STATE[:2])]


def attitude_channels(attitude: np.ndarray) -> list[Channel]:
    """``/estimate/<phi|theta|psi|p|q|r>``: the estimated attitude and rates (``ATTITUDE``).

    Parameters
    ----------
    attitude : numpy.ndarray
        (n, 6) roll, pitch, yaw (rad) and body rates p, q, r (rad/s).

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in deg and deg/s, unit text.
    """
    values = _deg(attitude)
    return [(f"/estimate/{name}", values[:, i], unit) for i, (name, unit) in enumerate(_STATE[2:8])]


def controller_status_channels(status: Mapping[str, np.ndarray], mode: np.ndarray) -> list[Channel]:
    """The controller's signals and the flight mode (``F16_CONTROLLER_STATUS``).

    ``/command/target/<axis>``, ``/command/y_c/<axis>``, ``/controller/e1/<axis>`` (the
    controller's e1, from its estimate), ``/controller/s/<rate>``,
    ``/controller/m1_hat/<axis>``, ``/controller/m2_hat/<rate>``,
    ``/controller/u1/<surface>``, ``/controller/u2/<surface>`` and ``/status/mode``.

    Parameters
    ----------
    status : mapping of str to numpy.ndarray
        (n, 3) arrays under the keys ``target_rad``, ``y_c_rad``, ``e1_rad``, ``s``,
        ``m1_hat``, ``m2_hat``, ``u1_rad``, ``u2_rad`` (rad, rad/s, rad/s^2).
    mode : numpy.ndarray
        (n,) flight mode numbers.

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in display units, unit text.
    """
    channels = _group("/command/target", AXES, _deg(status["target_rad"]), "deg")
    channels += _group("/command/y_c", AXES, _deg(status["y_c_rad"]), "deg")
    channels += _group("/controller/e1", AXES, _deg(status["e1_rad"]), "deg")
    channels += _group("/controller/s", RATES, _deg(status["s"]), "deg/s")
    channels += _group("/controller/m1_hat", AXES, _deg(status["m1_hat"]), "deg/s")
    channels += _group("/controller/m2_hat", RATES, _deg(status["m2_hat"]), "deg/s^2")
    channels += _group("/controller/u1", SURFACES, _deg(status["u1_rad"]), "deg")
    channels += _group("/controller/u2", SURFACES, _deg(status["u2_rad"]), "deg")
    channels.append(("/status/mode", np.asarray(mode, dtype=float), "mode"))
    return channels


def surface_command_channels(command_rad: np.ndarray) -> list[Channel]:
    """``/surface/command/<surface>``: the surface commands.

    From ``HIL_ACTUATOR_CONTROLS`` in the recording, from the controller status's
    ``surface_cmd`` on the ground-station link (the same command before the plant link's
    scaling).

    Parameters
    ----------
    command_rad : numpy.ndarray
        (n, 3) elevator, aileron, rudder commands, rad.

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in deg, unit text.
    """
    return _group("/surface/command", SURFACES, _deg(command_rad), "deg")


def surface_actual_channels(surface_rad: np.ndarray) -> list[Channel]:
    """``/surface/actual/<surface>``: the actual surfaces (``ACTUATOR_OUTPUT_STATUS``).

    Parameters
    ----------
    surface_rad : numpy.ndarray
        (n, 3) elevator, aileron, rudder positions, rad.

    Returns
    -------
    list of (str, numpy.ndarray, str)
        Entity path, (n,) values in deg, unit text.
    """
    return _group("/surface/actual", SURFACES, _deg(surface_rad), "deg")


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
    estimate = np.asarray(series.estimate, dtype=float)
    status = {"target_rad": series.target_rad, "y_c_rad": series.y_c_rad, **series.status}
    return [
        *truth_channels(series.truth),
        *aoa_ssa_channels(estimate[:, :2]),
        *attitude_channels(estimate[:, 2:8]),
        *_group("/error/e1", AXES, _deg(series.e1_rad), "deg"),
        *controller_status_channels(status, series.mode),
        *surface_command_channels(series.command_rad),
        *surface_actual_channels(series.surface_rad),
    ]


#: The role of each channel family in a plot, and its fixed colour (RGB): a plot that
#: overlays target, y_c, truth and EKF names and colours each line by what it is.
ROLES: dict[str, tuple[str, tuple[int, int, int]]] = {
    "/command/target": ("target", (140, 140, 140)),
    "/command/y_c": ("y_c", (255, 150, 0)),
    "/state": ("truth", (30, 110, 250)),
    "/estimate": ("EKF", (20, 170, 70)),
    "/error/e1": ("e1", (170, 60, 200)),
    "/controller/e1": ("e1 (EKF)", (120, 60, 160)),
    "/surface/command": ("command", (225, 50, 50)),
    "/surface/actual": ("actual", (30, 110, 250)),
}


def series_style(entity: str, unit: str) -> tuple[str, tuple[int, int, int] | None]:
    """A channel's line name ``<role> <leaf> (<unit>)`` and its role's colour (None: none)."""
    family, leaf = entity.rsplit("/", 1)
    role = ROLES.get(family)
    if role is None:
        return f"{family.rsplit('/', 1)[-1]} {leaf} ({unit})".strip(), None
    return f"{role[0]} {leaf} ({unit})", role[1]


def log_channel_styles(rec: rr.RecordingStream, channels: Iterable[Channel]) -> None:
    """Name and colour each channel's plot line by its role (static, once per entity).

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    channels : iterable of (str, numpy.ndarray, str)
        Entity path, values (unused), unit text.
    """
    for entity, _, unit in channels:
        name, colour = series_style(entity, unit)
        style = (
            rr.SeriesLines(names=name)
            if colour is None
            else rr.SeriesLines(names=name, colors=[colour])
        )
        rec.log(entity, style, static=True)


def aircraft_view() -> rrb.Spatial3DView:
    """The 3-D view: the camera follows the aircraft over a ground grid; the trail to now."""
    return rrb.Spatial3DView(
        name="aircraft",
        origin="/",
        eye_controls=rrb.archetypes.EyeControls3D(tracking_entity="/aircraft"),
        line_grid=rrb.archetypes.LineGrid3D(
            visible=True, spacing=_GRID_SPACING_M, plane=rr.components.Plane3D((0.0, 0.0, 1.0), 0.0)
        ),
        time_ranges=rrb.VisibleTimeRange(
            TIMELINE,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        ),
    )


def flight_blueprint() -> rrb.Blueprint:
    """The layout every recording and the live view carry.

    Left, one plot per axis with the target, y_c, truth and EKF; middle, each surface's
    command against its actual deflection, the errors e1 and the flight mode; right, the
    aircraft in 3-D over its flown path.
    """
    axes = [
        rrb.TimeSeriesView(
            name=f"{axis} (deg)",
            origin="/",
            contents=[
                f"/command/target/{axis}",
                f"/command/y_c/{axis}",
                f"/state/{axis}",
                f"/estimate/{axis}",
            ],
        )  # fmt: skip
        for axis in AXES
    ]
    surfaces = [
        rrb.TimeSeriesView(
            name=f"{surface} (deg)",
            origin="/",
            contents=[f"/surface/command/{surface}", f"/surface/actual/{surface}"],
        )
        for surface in SURFACES
    ]
    errors = rrb.TimeSeriesView(name="e1 (deg)", origin="/error/e1")
    mode = rrb.TimeSeriesView(
        name="flight mode (0 NORMAL, 1 HOLD, 2 WINGS_LEVEL)", origin="/status"
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*axes, name="tracking"),
            rrb.Vertical(*surfaces, errors, mode, name="surfaces, errors, mode"),
            aircraft_view(),
            column_shares=[2, 2, 1],
        ),
        collapse_panels=True,
    )


def send_channels(rec: rr.RecordingStream, time_s: np.ndarray, channels: Iterable[Channel]) -> None:
    """Send channels as column batches on the ``sim_time`` timeline, one call per channel.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    time_s : numpy.ndarray
        (n,) simulated times of the rows, s.
    channels : iterable of (str, numpy.ndarray, str)
        Entity path, (n,) values, unit text.
    """
    time_col = rr.TimeColumn(TIMELINE, duration=np.asarray(time_s, dtype=float))
    for entity, values, _ in channels:
        rec.send_columns(entity, indexes=[time_col], columns=rr.Scalars.columns(scalars=values))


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
    k = _SHAPES_SCALE
    rec.log(
        "/aircraft/body",
        rr.Boxes3D(
            centers=[tuple(k * c for c in centre) for centre, _, _ in _SHAPES],
            half_sizes=[tuple(k * h for h in half) for _, half, _ in _SHAPES],
            colors=[colour for _, _, colour in _SHAPES],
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
    # the trail: a point every TRAIL_EVERY steps on the timeline; the 3-D view shows those
    # up to the cursor, so it grows with time
    trail = position_ned_m[::TRAIL_EVERY]
    rec.send_columns(
        "/trail",
        indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(series.time_s, float)[::TRAIL_EVERY])],
        columns=rr.Points3D.columns(positions=trail).partition([1] * len(trail)),
    )
    rec.log("/trail", rr.Points3D.from_fields(colors=[(255, 170, 0)], radii=[1.5]), static=True)
    rec.send_columns(
        "/aircraft",
        indexes=[time_col],
        columns=rr.Transform3D.columns(translation=position_ned_m, quaternion=quat),
    )


def recording_id(recording_name: str) -> str:
    """The recording id a run's recording name gives (a UUID 5 of it).

    A run's live stream (``--rerun``) and its ``.rrd`` share it, so the viewer shows them as
    one recording.
    """
    return str(uuid.uuid5(uuid.NAMESPACE_URL, recording_name))


def new_recording(recording_name: str) -> rr.RecordingStream:
    """A recording of the project named ``recording_name``, with the id that name gives."""
    return rr.RecordingStream(
        APPLICATION_ID,
        make_default=False,
        make_thread_default=False,
        recording_id=recording_id(recording_name),
    )


def _file_recording(
    path: Path, recording_name: str, blueprint: rrb.Blueprint
) -> rr.RecordingStream:
    """:func:`new_recording` saved to ``path`` (its folder made), its name and layout sent."""
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = new_recording(recording_name)
    if not rec.is_enabled():
        raise RuntimeError("Rerun logging is disabled in this process (RERUN=off)")
    rec.save(path)
    rec.send_recording_name(recording_name)
    rec.send_blueprint(blueprint)
    return rec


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
    rec = _file_recording(out, recording_name, flight_blueprint())
    channels = scalar_channels(series)
    log_channel_styles(rec, channels)
    send_channels(rec, series.time_s, channels)
    time_col = rr.TimeColumn(TIMELINE, duration=np.asarray(series.time_s, dtype=float))
    if position_ned_m is None:
        altitude_m = np.asarray(series.truth, dtype=float)[:, 9]
        position_ned_m = np.column_stack(
            [np.zeros_like(altitude_m), np.zeros_like(altitude_m), -altitude_m]
        )
    _log_aircraft(rec, series, time_col, np.asarray(position_ned_m, dtype=float))
    rec.disconnect()
    return out


#: a fixed colour per run of a comparison, in the order the runs are given
COMPARE_COLOURS = ((31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189), (255, 127, 14))


def compare_blueprint(names: list[str]) -> rrb.Blueprint:
    """The layout of a comparison: the runs overlaid, and side by side.

    The first tab overlays the runs' true alpha, beta, phi (with the first run's target),
    their surfaces and their errors e1, one plot each; the second puts each run's own
    layout (:func:`flight_blueprint`'s tracking column) side by side.
    """
    overlay = [
        rrb.TimeSeriesView(
            name=f"{axis} (deg)",
            origin="/",
            contents=[f"/{names[0]}/command/target/{axis}", *(f"/{n}/state/{axis}" for n in names)],
        )
        for axis in AXES
    ]
    overlay += [
        rrb.TimeSeriesView(
            name=f"{surface} (deg)",
            origin="/",
            contents=[f"/{n}/surface/actual/{surface}" for n in names],
        )
        for surface in SURFACES
    ]
    overlay += [
        rrb.TimeSeriesView(
            name=f"e1 {axis} (deg)", origin="/", contents=[f"/{n}/error/e1/{axis}" for n in names]
        )
        for axis in AXES
    ]
    side = [
        rrb.Vertical(
            *(
                rrb.TimeSeriesView(
                    name=f"{n}: {axis} (deg)",
                    origin="/",
                    contents=[
                        f"/{n}/command/target/{axis}",
                        f"/{n}/command/y_c/{axis}",
                        f"/{n}/state/{axis}",
                        f"/{n}/estimate/{axis}",
                    ],
                )
                for axis in AXES
            ),
            name=n,
        )
        for n in names
    ]
    return rrb.Blueprint(
        rrb.Tabs(
            rrb.Grid(*overlay, grid_columns=3, name="overlaid"),
            rrb.Horizontal(*side, name="side by side"),
        ),
        collapse_panels=True,
    )


def write_compare_rrd(
    runs: list[tuple[str, str, FlightSeries]], path: Path | str, recording_name: str
) -> Path:
    """One ``.rrd`` of several runs: each under ``/<name>``, overlaid and side by side.

    Parameters
    ----------
    runs : list of (str, str, FlightSeries)
        Each run's entity prefix (its folder name), its label for the lines, its series.
    path : Path or str
        The file to write.
    recording_name : str
        The name the viewer shows (it seeds the recording id).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    RuntimeError
        If Rerun logging is switched off in this process (``RERUN=off``).
    """
    out = Path(path)
    rec = _file_recording(out, recording_name, compare_blueprint([name for name, _, _ in runs]))
    for k, (name, label, series) in enumerate(runs):
        colour = COMPARE_COLOURS[k % len(COMPARE_COLOURS)]
        channels = [(f"/{name}{entity}", v, unit) for entity, v, unit in scalar_channels(series)]
        for entity, _, unit in channels:
            line = series_style(entity.removeprefix(f"/{name}"), unit)[0]
            rec.log(entity, rr.SeriesLines(names=f"{label}: {line}", colors=[colour]), static=True)
        send_channels(rec, series.time_s, channels)
    rec.disconnect()
    return out
