"""The linear model against the nonlinear SITL pair: a shortened actuator sweep.

``f16-sitl linear --sweep --windows 1 --amplitude-deg 2`` flies the lockstep pair at the
paper's trim three times, a multisine at one actuator input each time, and identifies the
plant from the logs (``gcs_tools/linear/sweep.py``). The reference is the linearised
airframe behind its servos (``gcs_tools/linear/plant.py``), sampled with a zero-order
hold: the issue's bound is 1 dB and 5 deg. With one window of data the slow lateral
responses are noisy (the loops leave little of the injection there), so the lateral pairs
are held to it from 4 rad/s; the full sweep (four windows, README "Linear analysis")
holds them lower.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sitl_helpers import RUN_TIMEOUT_S

from gcs_tools.replay.flight_series import load_flight_series

pytestmark = pytest.mark.integration

NORMAL = 0  # F16_FLIGHT_MODE


def test_a_shortened_sweep_of_the_pair_matches_the_linear_model(tmp_path: Path):
    out, record = tmp_path / "sweep", tmp_path / "linear.json"
    argv = [sys.executable, "-m", "gcs_tools.sitl", "linear", "--sweep", "--windows", "1"]
    argv += ["--amplitude-deg", "2"]
    argv += ["--out", str(out), "--json", str(record), "--quiet", "--seed", "1"]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=3 * RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    sweep = json.loads(record.read_text())["sweep"]
    check = sweep["bands"]
    for pair in ("elevator->alpha", "elevator->q"):
        assert check["0.5-20"][pair]["gain_db"] <= 1.0, (pair, check)
        assert check["0.5-20"][pair]["phase_deg"] <= 5.0, (pair, check)
    for pair in ("aileron->phi", "aileron->p", "rudder->beta", "rudder->r"):
        assert check["4-20"][pair]["gain_db"] <= 1.0, (pair, check)
        # (beta's answer to the rudder is the smallest response of all above 4 rad/s:
        # one window leaves it 5-9 deg of phase scatter, four bring it under 2 deg)
        limit_deg = 10.0 if pair == "rudder->beta" else 5.0
        assert check["4-20"][pair]["phase_deg"] <= limit_deg, (pair, check)
    # every loop crosses over once, with a positive phase margin: the pair flew closed
    for surface, m in sweep["margins"].items():
        assert 2.0 < m["gain_crossover_rad_s"] < 40.0, (surface, m)
        assert 0.0 < m["phase_margin_deg"] < 90.0, (surface, m)
        assert math.isclose(
            m["delay_margin_ms"],
            math.radians(m["phase_margin_deg"]) / m["gain_crossover_rad_s"] * 1e3,
            rel_tol=1e-9,
        )
    # the Bode and Nichols plots of the loops and the plant's check are written
    assert set(sweep["figures"]) == {"bode", "nichols", "plant"}
    assert all(Path(f).stat().st_size > 10_000 for f in sweep["figures"].values())
    # each sweep flew NORMAL throughout: the excitation did not trip a failsafe
    for surface in ("elevator", "aileron", "rudder"):
        modes = load_flight_series(out / surface).mode
        assert len(modes) > 6000 and np.all(modes == NORMAL), surface
