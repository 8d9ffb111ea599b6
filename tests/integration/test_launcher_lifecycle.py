"""``f16-sitl run`` owns its children: they die with it, and it never overwrites a run.

The launcher is run as its console command would run it (``python -m gcs_tools.sitl``).
Process exits are waited on as events (``pidfd``), never with a fixed sleep.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_tools.sitl import main as sitl_main

pytestmark = pytest.mark.integration

LINUX = sys.platform.startswith("linux")


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    try:
        return [int(p) for p in path.read_text().split()]
    except OSError:
        return []


def _wait_exit(pid: int, timeout_s: float) -> bool:
    """True once ``pid`` has exited (zombie or gone), waiting on its pidfd."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return True
    try:
        ready, _, _ = select.select([fd], [], [], timeout_s)
        return bool(ready)
    finally:
        os.close(fd)


def _wait_for(predicate, timeout_s: float, what: str):
    """Poll a /proc condition (no event exists for 'a child was forked') with a deadline."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        select.select([], [], [], 0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_an_existing_run_folder_is_refused_before_anything_starts(tmp_path, capsys):
    # GIVEN a run folder that already holds a run
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.json").write_text("{}")
    # WHEN f16-sitl run is pointed at it
    code = sitl_main(["run", "--out", str(out), "--quiet"])
    # THEN it refuses in one line naming the folder and nothing in it changed
    err = capsys.readouterr().err
    assert code == 2 and str(out) in err and "never overwritten" in err
    assert [p.name for p in out.iterdir()] == ["run.json"]


@pytest.mark.skipif(not LINUX, reason="PR_SET_PDEATHSIG and /proc are Linux")
def test_children_die_when_the_launcher_is_killed(tmp_path):
    # GIVEN a lockstep run in flight (both children started and the flight computer logging)
    out = tmp_path / "run"
    launcher = subprocess.Popen(
        [sys.executable, "-m", "gcs_tools.sitl", "run", "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=tmp_path,
    )
    try:
        kids = _wait_for(
            lambda: len(_children(launcher.pid)) == 2 and _children(launcher.pid),
            300,
            "two children",
        )
        _wait_for(lambda: (out / "plant_link.tlog").exists(), 300, "the flight computer's log")
        # WHEN the launcher is killed with SIGKILL (it can run no clean-up of its own)
        launcher.send_signal(signal.SIGKILL)
        launcher.wait(10)
        # THEN both children exit by themselves within seconds
        for pid in kids:
            assert _wait_exit(pid, 20.0), f"child {pid} outlived the launcher"
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
