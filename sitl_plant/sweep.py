"""A multisine injected at one actuator input: the excitation of a frequency-response test.

The plant adds :func:`sweep_rad` to the flight computer's command of one surface before its
servo, as a flight-test engineer's excitation box would at the actuator input; the flight
computer never sees it, so the loop stays closed and the logs hold both sides of the
break point (the command sent, and the command plus the injection the servo received).

The signal is a sum of sines at harmonics of one window (:data:`WINDOW_S`, so a discrete
Fourier transform over whole windows has no leakage), log-spaced from about 0.5 to 40 rad/s,
with Schroeder phases (a low crest factor), the slow ones raised (:func:`amplitudes_rad`).
It starts at ``start_s`` and runs to the end of the flight; :func:`analysis_window` names
the whole windows after one window's settling that an analysis should use.

    elevator                               # 1 deg RMS from 2 s
    rudder,amplitude_deg=1.0,start_s=3     # the same, named
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SURFACES = ("elevator", "aileron", "rudder")
WINDOW_S = 12.8  #: one period of the multisine, s (3200 frames at 250 Hz)
HARMONICS = (1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 17, 20, 24, 28, 33, 39, 46, 54, 64, 76, 81)
#: (harmonic k is k * 2 pi / WINDOW_S rad/s: 0.49 .. 39.8 rad/s; more of them above would
#: take the excitation from the slow ones, where the closed loop leaves the least of it)
BOOST_BELOW_RAD_S = 4.0  #: sines below this frequency are raised (:func:`amplitudes_rad`)
CUT_ABOVE_RAD_S = 40.0  #: sines above it are lowered (their rate stays that of 40 rad/s)


class SweepSpecError(ValueError):
    """A sweep spec that cannot be used; the message names the part at fault."""


@dataclass(frozen=True, slots=True)
class ActuatorSweep:
    """Which surface is excited, how hard, from when."""

    surface: str  #: one of :data:`SURFACES`
    amplitude_deg: float = 1.0  #: the whole signal's RMS, deg
    start_s: float = 2.0  #: simulated time it starts at, s

    @property
    def index(self) -> int:
        """The surface's position in the command (elevator 0, aileron 1, rudder 2)."""
        return SURFACES.index(self.surface)

    def to_spec(self) -> str:
        """The spec string that parses back to this sweep."""
        return f"{self.surface},amplitude_deg={self.amplitude_deg!r},start_s={self.start_s!r}"


def omegas_rad_s() -> np.ndarray:
    """The multisine's frequencies, rad/s."""
    return 2.0 * math.pi * np.array(HARMONICS) / WINDOW_S


def amplitudes_rad(sweep: ActuatorSweep) -> np.ndarray:
    """Each sine's amplitude, rad: ``amplitude_deg`` RMS in all, the slow ones raised.

    Below the loops' crossover the closed loop cancels most of an injection (the servo's
    input is ``d / (1 + L)``), so each sine there is raised by ``BOOST_BELOW_RAD_S / w``
    to keep the servo's input measurable; above :data:`CUT_ABOVE_RAD_S` each is lowered by
    ``CUT_ABOVE_RAD_S / w`` so that no sine asks the servo for more rate than one at 40 rad/s
    (the rate limits stay far); the overall RMS is then ``amplitude_deg``.
    """
    w = omegas_rad_s()
    shape = np.maximum(1.0, BOOST_BELOW_RAD_S / w) * np.minimum(1.0, CUT_ABOVE_RAD_S / w)
    rms = math.sqrt(float((shape**2).sum()) / 2.0)
    return math.radians(sweep.amplitude_deg) * shape / rms


def _phases() -> np.ndarray:
    n = len(HARMONICS)
    k = np.arange(1, n + 1)
    return -math.pi * k * (k - 1) / n  # Schroeder's phases


def sweep_rad(sweep: ActuatorSweep, time_s: float | np.ndarray) -> float | np.ndarray:
    """The injection at ``time_s`` (0 before the start), rad.

    Parameters
    ----------
    sweep : ActuatorSweep
        The sweep.
    time_s : float or numpy.ndarray
        Simulated time, s.

    Returns
    -------
    float or numpy.ndarray
        The injected deflection, rad (an array for an array of times).
    """
    t = np.asarray(time_s, dtype=float) - sweep.start_s
    value = (amplitudes_rad(sweep) * np.sin(np.multiply.outer(t, omegas_rad_s()) + _phases())).sum(
        axis=-1
    )
    value = np.where(t >= 0.0, value, 0.0)
    return float(value) if np.ndim(value) == 0 else value


def analysis_window(sweep: ActuatorSweep, end_s: float) -> tuple[float, float]:
    """The whole windows after one window of settling that end by ``end_s``: (from, to), s.

    Raises
    ------
    SweepSpecError
        If the flight ends before one window of settling and one of data.
    """
    first = sweep.start_s + WINDOW_S
    windows = math.floor((end_s - first) / WINDOW_S + 1e-9)
    if windows < 1:
        raise SweepSpecError(
            f"a sweep from {sweep.start_s:g} s needs the flight to last at least "
            f"{first + WINDOW_S:g} s (one window of {WINDOW_S:g} s to settle, one to analyse); "
            f"it ends at {end_s:g} s"
        )
    return first, first + windows * WINDOW_S


def parse_sweep(text: str) -> ActuatorSweep:
    """An :class:`ActuatorSweep` of ``SURFACE[,amplitude_deg=A][,start_s=S]``.

    Raises
    ------
    SweepSpecError
        Naming the part at fault.
    """
    surface, *parts = [p.strip() for p in text.split(",")]
    if surface not in SURFACES:
        raise SweepSpecError(f"sweep {text!r}: the surface must be one of {', '.join(SURFACES)}")
    values = {"amplitude_deg": 1.0, "start_s": 2.0}
    for part in parts:
        key, sep, value = part.partition("=")
        if not sep or key not in values:
            raise SweepSpecError(f"sweep {text!r}: {part!r} is not amplitude_deg=DEG or start_s=S")
        try:
            values[key] = float(value)
        except ValueError:
            raise SweepSpecError(f"sweep {text!r}: {key} must be a number, not {value!r}") from None
    if not 0.0 < values["amplitude_deg"] <= 5.0:
        raise SweepSpecError(f"sweep {text!r}: amplitude_deg must be in (0, 5] deg")
    if not (values["start_s"] >= 0.0 and math.isfinite(values["start_s"])):
        raise SweepSpecError(f"sweep {text!r}: start_s must be >= 0")
    return ActuatorSweep(surface, values["amplitude_deg"], values["start_s"])
