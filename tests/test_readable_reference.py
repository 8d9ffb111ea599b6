"""The readable reference of the compiled frame steps is their own source, run as Python.

With ``NUMBA_DISABLE_JIT=1`` every ``@numba.njit`` function is the plain Python it is
written in; the frame steps' own tests run that way here, in a child process (the switch
is read when numba is first imported), so the source a reviewer reads is the one the tests
pass with. The numbers of a run without the JIT differ from the compiled ones in the last
bits (the same IEEE operations in another order or precision in places), so these are the
tests that assert behaviour (decisions, bounds, refusals, analytic values), not recorded
numbers.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the tests of the two frame steps and of what they call, run without the JIT
FRAME_STEP_TESTS = (
    "tests/autopilot/flight/test_step.py",
    "tests/autopilot/flight/test_frame_step.py",
    "tests/autopilot/mavlink/test_field_bounds.py",
    "tests/autopilot/mavlink/test_codec.py",
    "tests/simlink/test_frame_codec.py",
    "tests/sitl_plant/simulation/test_period.py",
)


@pytest.mark.slow
def test_the_frame_steps_tests_pass_as_python(tmp_path):
    # GIVEN the frame steps' tests WHEN run with the JIT disabled (a child interpreter)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "CI": "1", "RERUN_TELEMETRY_ENABLED": "0"}
    paths = [str(ROOT / p) for p in FRAME_STEP_TESTS if (ROOT / p).exists()]
    assert len(paths) >= 4, paths
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", str(ROOT)]
        + ["-c", str(ROOT / "pyproject.toml"), *paths],
        cwd=tmp_path,  # (not the sources' folder: the interpreter imports what is installed)
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    # THEN they pass, as they do compiled
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert " passed" in result.stdout
