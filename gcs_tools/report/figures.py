"""The paper's nine figures from run time series, as matplotlib ``Figure`` objects.

Figs. 1-3: time response of alpha, beta and phi without uncertainties (target, filtered
command and the TSMC response). Figs. 4-6: tracking error e1 of alpha, beta and phi with
uncertainties, TSMC (1) and the backstepping baseline (2) overlaid. Figs. 7-9: elevator,
aileron and rudder deflections with uncertainties, both controllers overlaid.
Beside them, :func:`command_spectrum_figure` (key :data:`SPECTRUM_KEY`): the Welch power
spectral density of each surface command, every run overlaid, one axes per surface.

Each of Figs. 1-9 has one axes; every curve is a ``Line2D`` with a label, time (s) on x and
degrees on y, so a test can read the plotted data back with ``ax.get_lines()``. Figures are
built on the Agg canvas without pyplot: nothing is shown and no global figure state is kept.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import signal

from gcs_tools.replay.flight_series import FlightSeries

#: Run roles: TSMC without uncertainties, and both controllers with uncertainties.
ROLE_NOMINAL, ROLE_TSMC, ROLE_BASELINE = "nominal", "tsmc", "baseline"
ROLES = (ROLE_NOMINAL, ROLE_TSMC, ROLE_BASELINE)
#: Curve labels a report gives each role unless the caller names the run otherwise.
DEFAULT_LABELS = {ROLE_NOMINAL: "TSMC", ROLE_TSMC: "TSMC (1)", ROLE_BASELINE: "baseline (2)"}
TARGET_LABEL = "target $y_d$"  #: Figs. 1-3: the scenario's target
FILTERED_LABEL = "filtered command $y_c$"  #: Figs. 1-3: the command filter's output

_AXES = (("alpha", r"\alpha"), ("beta", r"\beta"), ("phi", r"\phi"))
_SURFACES = (("elevator", r"\delta_e"), ("aileron", r"\delta_a"), ("rudder", r"\delta_r"))
#: Figure keys in the paper's order.
FIGURE_KEYS = (
    *(f"fig{i + 1}_{name}" for i, (name, _) in enumerate(_AXES)),
    *(f"fig{i + 4}_{name}" for i, (name, _) in enumerate(_AXES)),
    *(f"fig{i + 7}_{name}" for i, (name, _) in enumerate(_SURFACES)),
)
#: Key of the command power-spectrum figure (drawn beside Figs. 1-9).
SPECTRUM_KEY = "fig10_command_psd"
#: Welch segment length of the spectrum, s (0.1 Hz resolution over a 20-s run's segments)
SPECTRUM_SEGMENT_S = 4.0
_FIG_SIZE_IN = (6.4, 3.6)
_DPI = 120


@dataclass(frozen=True, slots=True)
class LabelledRun:
    """One run's series, the name its curves carry and what it stands for in the paper."""

    series: FlightSeries  #: the run's time series (SI, rad)
    label: str  #: curve label, e.g. "TSMC (1)"
    role: str  #: one of :data:`ROLES`, or anything else for a run no figure uses


def _new_figure(title: str, ylabel: str) -> tuple[Figure, Axes]:
    fig = Figure(figsize=_FIG_SIZE_IN, dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_title(title)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _of_role(runs: Sequence[LabelledRun], role: str) -> list[LabelledRun]:
    return [run for run in runs if run.role == role]


def _response_figures(nominal: list[LabelledRun]) -> dict[str, Figure]:
    figs = {}
    first = nominal[0].series
    for i, (name, symbol) in enumerate(_AXES):
        fig, ax = _new_figure(
            f"Fig. {i + 1}  Time response of ${symbol}$ (without uncertainties)",
            f"${symbol}$ (deg)",
        )
        ax.plot(first.time_s, np.degrees(first.target_rad[:, i]), "k--", lw=1.0, label=TARGET_LABEL)
        ax.plot(
            first.time_s,
            np.degrees(first.y_c_rad[:, i]),
            color="tab:gray",
            lw=1.0,
            label=FILTERED_LABEL,
        )
        for run in nominal:
            ax.plot(run.series.time_s, np.degrees(run.series.truth[:, i]), lw=1.4, label=run.label)
        ax.legend(loc="best")
        figs[f"fig{i + 1}_{name}"] = fig
    return figs


def _overlay(
    runs: list[LabelledRun], key_base: int, names: tuple[tuple[str, str], ...], pick: str
) -> dict[str, Figure]:
    figs = {}
    for i, (name, symbol) in enumerate(names):
        number = key_base + i
        if pick == "e1":
            title = f"Fig. {number}  Tracking error $e_1$ of ${symbol}$ (with uncertainties)"
            ylabel = f"$e_1$ of ${symbol}$ (deg)"
        else:
            title = f"Fig. {number}  Deflection ${symbol}$ (with uncertainties)"
            ylabel = f"${symbol}$ (deg)"
        fig, ax = _new_figure(title, ylabel)
        for run in runs:
            data = run.series.e1_rad if pick == "e1" else run.series.surface_rad
            ax.plot(run.series.time_s, np.degrees(data[:, i]), lw=1.2, label=run.label)
        ax.legend(loc="best")
        figs[f"fig{number}_{name}"] = fig
    return figs


def skipped_figures(runs: Sequence[LabelledRun]) -> dict[str, str]:
    """The figures :func:`paper_figures` cannot make from these runs, and why.

    Parameters
    ----------
    runs : sequence of LabelledRun
        The runs and their roles.

    Returns
    -------
    dict of str to str
        Figure key (as in :data:`FIGURE_KEYS`) to the reason it is left out.
    """
    have = {run.role for run in runs}
    skipped = {}
    if ROLE_NOMINAL not in have:
        skipped.update({k: "no TSMC run without uncertainties" for k in FIGURE_KEYS[:3]})
    missing = [r for r in (ROLE_TSMC, ROLE_BASELINE) if r not in have]
    if len(missing) == 2:
        skipped.update({k: "no run with uncertainties" for k in FIGURE_KEYS[3:]})
    return skipped


def paper_figures(runs: Sequence[LabelledRun]) -> dict[str, Figure]:
    """Build the paper's Figs. 1-9 from the runs that exist.

    Figs. 1-3 need a run of role ``"nominal"``; Figs. 4-9 are drawn when at least one run
    of role ``"tsmc"`` or ``"baseline"`` exists (TSMC curves first). Figures that cannot be
    made are left out; :func:`skipped_figures` says which and why.

    Parameters
    ----------
    runs : sequence of LabelledRun
        The runs, each with its curve label and role; several runs of a role are overlaid.

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Keyed ``"fig1_alpha"`` ... ``"fig9_rudder"`` (see :data:`FIGURE_KEYS`), in order.
        Lines carry degrees against time in seconds.
    """
    figs: dict[str, Figure] = {}
    nominal = _of_role(runs, ROLE_NOMINAL)
    if nominal:
        figs.update(_response_figures(nominal))
    uncertain = _of_role(runs, ROLE_TSMC) + _of_role(runs, ROLE_BASELINE)
    if uncertain:
        figs.update(_overlay(uncertain, 4, _AXES, "e1"))
        figs.update(_overlay(uncertain, 7, _SURFACES, "surface"))
    return {k: figs[k] for k in FIGURE_KEYS if k in figs}


def command_psd(
    time_s: np.ndarray, command_rad: np.ndarray, segment_s: float = SPECTRUM_SEGMENT_S
) -> tuple[np.ndarray, np.ndarray]:
    """Welch power spectral density of each surface command.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) evenly spaced sample times, s.
    command_rad : numpy.ndarray
        (n, 3) elevator, aileron, rudder commands, rad (non-finite rows are dropped).
    segment_s : float, optional
        Welch segment length, s (Hann window, half overlap, linear detrend).

    Returns
    -------
    freq_hz, psd_deg2_hz : numpy.ndarray
        (m,) frequencies, Hz, and (m, 3) one-sided PSD, deg^2/Hz.
    """
    keep = np.isfinite(command_rad).all(axis=1)
    t, u = time_s[keep], np.degrees(command_rad[keep])
    fs = 1.0 / float(np.median(np.diff(t)))
    nper = min(len(t), max(int(round(segment_s * fs)), 8))
    freq, psd = signal.welch(u, fs=fs, nperseg=nper, detrend="linear", axis=0)
    return freq, psd


def command_spectrum_figure(runs: Sequence[LabelledRun]) -> Figure:
    """The power spectrum of the surface commands of every run, one axes per surface.

    Parameters
    ----------
    runs : sequence of LabelledRun
        The runs (each run's curve carries its label).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes (elevator, aileron, rudder), PSD in deg^2/Hz against Hz, log-log.
    """
    fig = Figure(figsize=(_FIG_SIZE_IN[0], 2.2 * _FIG_SIZE_IN[1]), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    fig.suptitle("Power spectral density of the surface commands (Welch)")
    spectra = [(run.label, *command_psd(run.series.time_s, run.series.command_rad)) for run in runs]
    for i, (ax, (_, symbol)) in enumerate(zip(axes, _SURFACES, strict=True)):
        for label, freq, psd in spectra:
            ax.loglog(freq[1:], psd[1:, i], lw=1.0, label=label)
        ax.set_ylabel(f"${symbol}$ (deg$^2$/Hz)")
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("frequency (Hz)")
    axes[0].legend(loc="best")
    return fig


def save_figures(figs: Mapping[str, Figure], out_dir: Path | str) -> dict[str, Path]:
    """Write each figure as ``<key>.png``.

    Parameters
    ----------
    figs : mapping of str to matplotlib.figure.Figure
        Figures by key, e.g. from :func:`paper_figures`.
    out_dir : Path or str
        Folder for the PNG files (created if missing).

    Returns
    -------
    dict of str to Path
        The file written for each key.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    for key, fig in figs.items():
        path = out / f"{key}.png"
        fig.savefig(path, format="png")
        written[key] = path
    return written
