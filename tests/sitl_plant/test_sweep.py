"""The actuator sweep's multisine, held to Fourier analysis and its own spec.

References outside the code: Parseval (a sum of sines of amplitudes a_k has RMS
sqrt(sum a_k^2 / 2) over whole periods) and the orthogonality of harmonics over a window
(the discrete Fourier transform at each harmonic returns that sine alone).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl_plant.sweep import (
    HARMONICS,
    WINDOW_S,
    ActuatorSweep,
    SweepSpecError,
    amplitudes_rad,
    analysis_window,
    omegas_rad_s,
    parse_sweep,
    sweep_rad,
)

FRAME_S = 0.004


def _window(sweep: ActuatorSweep) -> np.ndarray:
    return sweep.start_s + np.arange(int(round(WINDOW_S / FRAME_S))) * FRAME_S


def test_the_signal_has_the_asked_rms_over_a_window_and_is_zero_before_its_start():
    sweep = ActuatorSweep("rudder", amplitude_deg=0.8, start_s=3.0)
    values = sweep_rad(sweep, _window(sweep))
    assert math.degrees(float(np.sqrt(np.mean(values**2)))) == pytest.approx(0.8, rel=1e-9)
    assert np.all(sweep_rad(sweep, np.linspace(0.0, 2.996, 50)) == 0.0)
    # Parseval on the amplitudes themselves
    a = amplitudes_rad(sweep)
    assert math.degrees(math.sqrt(float((a**2).sum()) / 2)) == pytest.approx(0.8, rel=1e-12)


def test_each_harmonic_is_recovered_alone_by_a_dft_over_the_window():
    # GIVEN one window of the signal WHEN its DFT is taken at each harmonic THEN the
    # magnitude is that sine's amplitude (harmonics of the window are orthogonal), and
    # the slow sines are the raised ones
    sweep = ActuatorSweep("elevator")
    t = _window(sweep)
    v = sweep_rad(sweep, t)
    w = omegas_rad_s()
    coeff = np.exp(-1j * np.multiply.outer(w, t - sweep.start_s)) @ v * (2 / len(t))
    np.testing.assert_allclose(np.abs(coeff), amplitudes_rad(sweep), rtol=1e-9, atol=1e-12)
    assert w[0] == pytest.approx(2 * math.pi / WINDOW_S) and len(w) == len(HARMONICS)
    a = amplitudes_rad(sweep)
    assert a[0] > 4 * a[-1] and np.all(np.diff(a) <= 1e-15)


def test_the_analysis_window_is_whole_windows_after_one_of_settling():
    sweep = ActuatorSweep("aileron", start_s=2.0)
    assert analysis_window(sweep, 2.0 + 3.5 * WINDOW_S) == pytest.approx(
        (2.0 + WINDOW_S, 2.0 + 3 * WINDOW_S)
    )
    with pytest.raises(SweepSpecError, match="at least 27.6 s"):
        analysis_window(sweep, 2.0 + 1.9 * WINDOW_S)


def test_a_spec_parses_back_to_itself_and_a_bad_part_is_named():
    sweep = parse_sweep("rudder,amplitude_deg=0.7,start_s=3")
    assert sweep == ActuatorSweep("rudder", 0.7, 3.0)
    assert parse_sweep(sweep.to_spec()) == sweep
    assert parse_sweep("elevator") == ActuatorSweep("elevator", 1.0, 2.0)
    for text, part in [
        ("canard", "surface must be one of"),
        ("elevator,gain=2", "'gain=2' is not"),
        ("elevator,amplitude_deg=x", "amplitude_deg must be a number"),
        ("elevator,amplitude_deg=9", r"amplitude_deg must be in \(0, 5\]"),
        ("elevator,start_s=-1", "start_s must be >= 0"),
    ]:
        with pytest.raises(SweepSpecError, match=part):
            parse_sweep(text)
