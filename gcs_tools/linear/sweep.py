"""Frequency responses of the SITL pair from actuator sweeps: margins, and the plant checked.

One lockstep SITL run per surface holds the trim while the plant adds a multisine
(:mod:`sitl_plant.sweep`) to that surface's command before its servo. Over whole windows
of the multisine, at each of its frequencies, the discrete Fourier transforms of the logged
series give (the flight computer's command ``u_c``, the servo's input ``u_p = u_c + d``):

* **the broken loop at that actuator**, the others closed: ``L(jw) = -U_c / U_p``
  (negative feedback: ``u_c = -L u_p``), whose gain, phase and delay margins
  ``control.stability_margins`` reads off the measured response (``control.frd``);
* **the plant itself**, from the three runs together: the outputs' transforms ``Y`` (true
  alpha, beta, phi, p, q, r) and the servo inputs' ``U_p`` (3 x 3, one column per run) give
  ``P = Y U_p^-1`` at each frequency, whatever the controller did with the other surfaces;
  it is compared with the linearised airframe behind its servos, sampled with a zero-order
  hold at the frame period (:func:`model_response`).

Nothing here fits a model: every number is a ratio of two transforms of logged data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from gcs_tools.replay.flight_series import load_flight_series
from sitl_plant.sweep import SURFACES, ActuatorSweep, analysis_window, omegas_rad_s, sweep_rad

#: the plant outputs compared, and their columns of ``FlightSeries.truth``
OUTPUTS = ("alpha", "beta", "phi", "p", "q", "r")
_TRUTH_COLUMNS = (0, 1, 2, 5, 6, 7)
#: each surface's primary responses (checked against the model)
PRIMARY = {"elevator": ("alpha", "q"), "aileron": ("phi", "p"), "rudder": ("beta", "r")}


@dataclass(frozen=True, slots=True)
class SweepData:
    """One sweep run's transforms at the multisine's frequencies."""

    sweep: ActuatorSweep
    omega_rad_s: np.ndarray  #: (m,) frequencies
    u_c: np.ndarray  #: (m, 3) the flight computer's commands, complex
    u_p: np.ndarray  #: (m, 3) the servos' inputs, complex
    y: np.ndarray  #: (m, 6) the outputs :data:`OUTPUTS`, complex
    frame_s: float  #: the frame period, s

    @property
    def broken_loop(self) -> np.ndarray:
        """(m,) L(jw) at the swept actuator: -U_c / U_p."""
        i = self.sweep.index
        return -self.u_c[:, i] / self.u_p[:, i]


@dataclass(frozen=True, slots=True)
class Margins:
    """Loop-at-a-time stability margins read off a measured broken-loop response.

    The gain margin is the factor by which the loop gain may grow before a phase crossover
    (-180 deg) with ``|L| < 1`` reaches 1; a loop with high gain at low frequency may also
    cross -180 deg with ``|L| > 1`` (conditionally stable), and the factor by which its gain
    may shrink there is :attr:`gain_reduction_margin_db`.
    """

    gain_margin_db: float  #: gain increase margin, dB (inf: no such crossover in the band)
    gain_reduction_margin_db: float  #: gain decrease margin, dB (inf: none in the band)
    phase_margin_deg: float  #: the smallest at any gain crossover (inf: none in the band)
    delay_margin_ms: float  #: the smallest phase margin / crossover over the crossovers
    gain_crossover_rad_s: float  #: of the smallest phase margin (nan: none)
    phase_crossover_rad_s: float  #: of the gain margin (nan: none)


def _dft(values: np.ndarray, time_s: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Fourier coefficients of ``values`` (n,) or (n, k) at ``omega`` over whole periods."""
    basis = np.exp(-1j * np.multiply.outer(omega, time_s))  # (m, n)
    return basis @ values * (2.0 / len(time_s))


def read_sweep(run_dir: Path | str, sweep: ActuatorSweep) -> SweepData:
    """The transforms of one sweep run's logs over its analysis window.

    Raises
    ------
    ValueError
        If the run is too short for one analysis window, or a frame in it is missing.
    """
    series = load_flight_series(run_dir)
    t = series.time_s
    frame_s = float(np.median(np.diff(t)))
    first, last = analysis_window(sweep, float(t[-1]) + frame_s)
    rows = (t >= first - 1e-9) & (t < last - 1e-9)
    n_expected = int(round((last - first) / frame_s))
    if int(rows.sum()) != n_expected:
        raise ValueError(
            f"{run_dir}: {int(rows.sum())} frames logged in the analysis window "
            f"{first:g}..{last:g} s, expected {n_expected} (a gap in the logs)"
        )
    tw = t[rows]
    u_c = series.command_rad[rows]
    u_p = u_c.copy()
    u_p[:, sweep.index] += sweep_rad(sweep, tw)
    y = series.truth[rows][:, _TRUTH_COLUMNS]
    omega = omegas_rad_s()
    return SweepData(sweep, omega, _dft(u_c, tw, omega), _dft(u_p, tw, omega), _dft(y, tw, omega),
                     frame_s)  # fmt: skip


def margins(data: SweepData) -> Margins:
    """The swept actuator's loop-at-a-time margins (``control.stability_margins`` on FRD)."""
    frd = control.frd(data.broken_loop, data.omega_rad_s)
    gms, pms, _sms, wpcs, wgcs, _wms = control.stability_margins(frd, returnall=True)
    up = [(float(g), float(w)) for g, w in zip(gms, wpcs, strict=True) if g > 1.0]
    down = [float(g) for g in gms if 0.0 < g < 1.0]
    gm, wpc = min(up) if up else (math.inf, math.nan)
    crossings = [(float(p), float(w)) for p, w in zip(pms, wgcs, strict=True) if w > 0]
    pm, wgc = min(crossings) if crossings else (math.inf, math.nan)
    delays = [math.radians(p) / w * 1e3 for p, w in crossings]
    return Margins(
        20.0 * math.log10(gm),
        -20.0 * math.log10(max(down)) if down else math.inf,
        pm,
        min(delays) if delays else math.inf,
        wgc,
        wpc,
    )


def identified_plant(runs: dict[str, SweepData]) -> np.ndarray:
    """(m, 6, 3) P(jw) = Y U_p^-1 from one sweep run per surface (columns: SURFACES)."""
    order = [runs[s] for s in SURFACES]
    u = np.stack([r.u_p for r in order], axis=-1)  # (m, 3 inputs, 3 runs)
    y = np.stack([r.y for r in order], axis=-1)  # (m, 6 outputs, 3 runs)
    return y @ np.linalg.inv(u)


def model_response(
    airframe: control.StateSpace, servo: control.StateSpace, frame_s: float, omega: np.ndarray
) -> np.ndarray:
    """(m, 6, 3) the linear model's response from the servo inputs to :data:`OUTPUTS`.

    The servos feed the airframe's surface inputs (throttle held); the series is sampled
    with a zero-order hold at ``frame_s`` (the plant holds a command over a frame) and
    evaluated on the unit circle, as the logged frames see it.
    """
    surfaces = control.ss(
        airframe.A,
        airframe.B[:, :3],
        airframe.C,
        airframe.D[:, :3],
        states=list(airframe.state_labels),
        inputs=list(SURFACES),
        outputs=list(airframe.output_labels),
    )
    chain = control.series(servo, surfaces)
    picks = [list(airframe.output_labels).index(o) for o in OUTPUTS]
    sampled = control.sample_system(chain, frame_s, method="zoh")
    resp = sampled.frequency_response(omega)
    full = np.moveaxis(np.asarray(resp.complex), -1, 0)  # (m, outputs, inputs)
    return full[:, picks, :]


def compare(measured: np.ndarray, model: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gain (dB) and phase (deg, wrapped to +-180) of measured against model, per entry."""
    ratio = measured / model
    return 20.0 * np.log10(np.abs(ratio)), np.degrees(np.angle(ratio))


def write_figures(
    runs: dict[str, SweepData], measured: np.ndarray, model: np.ndarray, out: Path
) -> dict[str, Path]:
    """Bode (margins marked) and Nichols plots of each measured loop, and the plant's check.

    Parameters
    ----------
    runs : dict
        One :class:`SweepData` per surface.
    measured, model : numpy.ndarray
        (m, 6, 3) the identified plant and the linear model (:func:`identified_plant`,
        :func:`model_response`).
    out : Path
        The folder the PNG files go to.

    Returns
    -------
    dict
        Figure name -> file.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files: dict[str, Path] = {}
    loops = {s: control.frd(d.broken_loop, d.omega_rad_s, name=s) for s, d in runs.items()}
    plt.figure(figsize=(8, 6))
    control.bode_plot(list(loops.values()), display_margins=True, title="broken loops, measured")
    files["bode"] = out / "loops_bode.png"
    plt.savefig(files["bode"], dpi=90)
    plt.close("all")
    plt.figure(figsize=(7, 6))
    control.nichols_plot(list(loops.values()), title="broken loops, measured (Nichols)")
    files["nichols"] = out / "loops_nichols.png"
    plt.savefig(files["nichols"], dpi=90)
    plt.close("all")
    omega = next(iter(runs.values())).omega_rad_s
    fig, axes = plt.subplots(2, 6, figsize=(16, 6), sharex=True)
    for col, (j, name) in enumerate((SURFACES.index(s), o) for s in SURFACES for o in PRIMARY[s]):
        i = OUTPUTS.index(name)
        for data, style, label in ((measured, "o", "SITL pair"), (model, "-", "linear model")):
            axes[0][col].semilogx(omega, 20 * np.log10(np.abs(data[:, i, j])), style, label=label)
            axes[1][col].semilogx(omega, np.degrees(np.angle(data[:, i, j])), style)
        axes[0][col].set_title(f"{SURFACES[j]} -> {name}", fontsize=9)
        axes[1][col].set_xlabel("rad/s")
    axes[0][0].set_ylabel("gain (dB)")
    axes[1][0].set_ylabel("phase (deg)")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    files["plant"] = out / "plant_vs_model.png"
    fig.savefig(files["plant"], dpi=90)
    plt.close(fig)
    return files
