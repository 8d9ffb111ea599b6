"""A stock ground station, MAVProxy, flies the vehicle: parameters and MAV_CMD_USER_1.

MAVProxy runs headless, driven through its standard input (its shell reads commands from
a pipe as from a terminal), with only the ``param``, ``cmdlong`` and ``signing`` modules,
its state and logs under ``tmp_path`` and ``HOME`` pointed there too (no start-up scripts
of the user's), connected to the flight computer on loopback with ``udpout``.

The ground-station link is signed. MAVProxy is given the passphrase the README way: a line
``127.0.0.1:PORT PASSPHRASE`` in ``~/.mavproxy/signing.keys`` (so its first frame is
already signed) and ``set allow_unsigned 0``; the flight computer's key file holds
sha256(passphrase), as ``f16-gcs keygen FILE --passphrase WORD`` writes it. Without the
key MAVProxy is refused, and told so.
"""

from __future__ import annotations

import os
import queue
import re
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from sitl_helpers import LINK_TIMEOUT_S, TelemetryWatch, from_vehicle, wait_sim_time, watch

from autopilot.flight.parameters import PARAMS
from autopilot.mavlink.dialect import load_dialect
from gcs_tools import commands
from gcs_tools.link import float32
from gcs_tools.replay.log_reader import read_tlog
from simlink.signing import key_from_passphrase

pytestmark = pytest.mark.integration

pytest.importorskip("MAVProxy", reason="MAVProxy is not installed (pip install -e '.[test]')")

MAVPROXY_SYSTEM_ID = 254  #: MAVProxy's source system here (ours is 255)
PASSPHRASE = "f16-sitl-mavproxy-test"  #: MAVProxy's key is sha256 of it
REFUSED_NOTICE = "signed link: unsigned frames refused"  #: the vehicle's answer to no key
TARGET = (8.0, 0.0, 20.0)  #: alpha, beta, phi commanded through MAVProxy, deg
SETTLE_SIM_S = 8.0  #: simulated seconds the target may take to arrive
ALPHA_TOLERANCE_DEG, PHI_TOLERANCE_DEG = 0.5, 2.0


def _mavproxy_script() -> str:
    script = shutil.which("mavproxy.py") or str(Path(sys.executable).parent / "mavproxy.py")
    assert Path(script).exists(), "mavproxy.py is not installed beside the interpreter"
    return script


STARTUP_TIMEOUT_S = 120.0  #: a guard on MAVProxy finding the vehicle (only hit on failure)


class MavProxy:
    """MAVProxy as a child process: lines in through stdin, output lines read by a thread."""

    def __init__(
        self, gcs_port: int, state_dir: Path, home: Path, passphrase: str | None = None
    ) -> None:
        state_dir.mkdir(parents=True, exist_ok=True)
        (home / ".mavproxy").mkdir(parents=True, exist_ok=True)
        if passphrase is not None:
            keys = home / ".mavproxy" / "signing.keys"
            keys.write_text(f"127.0.0.1:{gcs_port} {passphrase}\n")
        self.argv = [
            sys.executable,
            _mavproxy_script(),
            f"--master=udpout:127.0.0.1:{gcs_port}",
            f"--state-basedir={state_dir}",
            "--default-modules=param,cmdlong,signing",
            f"--source-system={MAVPROXY_SYSTEM_ID}",
            "--mav20",
        ]
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "HOME": str(home), "DISPLAY": ""}
        self.proc = subprocess.Popen(
            self.argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
            cwd=state_dir,
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.seen: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def send(self, command: str) -> None:
        """Type one command line."""
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(
        self, pattern: str, timeout_s: float = LINK_TIMEOUT_S, seen_too: bool = False
    ) -> re.Match:
        """The first output line from now on matching ``pattern``.

        With ``seen_too`` a line already read (by an earlier ``expect``) counts too:
        MAVProxy prints its connection lines whenever the vehicle answers, before or after
        the lines of the commands typed at its start.
        """
        regex = re.compile(pattern)
        if seen_too:
            for line in self.seen:
                if match := regex.search(line):
                    return match
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            try:
                line = self.lines.get(timeout=remaining)
            except queue.Empty:
                break
            if line is None:
                raise AssertionError(
                    f"MAVProxy exited (code {self.proc.wait()}) before "
                    f"{pattern!r}:\n" + "\n".join(self.seen[-40:])
                )
            self.seen.append(line)
            match = regex.search(line)
            if match:
                return match
        raise AssertionError(
            f"MAVProxy printed nothing matching {pattern!r} in "
            f"{timeout_s:g} s:\n" + "\n".join(self.seen[-40:])
        )

    def close(self) -> None:
        """Type ``exit`` and close stdin; kill it if it does not end."""
        try:
            if self.proc.poll() is None and self.proc.stdin is not None:
                self.send("exit")
                self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(10.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(5.0)


@pytest.fixture
def signed_pair(sitl_pair):
    """A lockstep pair flying, its ground-station link signed with the passphrase's key."""
    return sitl_pair(key=key_from_passphrase(PASSPHRASE))


@pytest.fixture
def mavproxy(signed_pair, tmp_path):
    """MAVProxy with the passphrase, refusing unsigned frames from the vehicle."""
    mp = MavProxy(signed_pair.gcs_address[1], tmp_path / "mavproxy", tmp_path / "home", PASSPHRASE)
    try:
        mp.send("set allow_unsigned 0")
        mp.send("set allow_unsigned")
        mp.expect(r"allow_unsigned\s+False")
        yield mp
    finally:
        mp.close()


@pytest.fixture
def mavproxy_without_key(signed_pair, tmp_path):
    mp = MavProxy(signed_pair.gcs_address[1], tmp_path / "mavproxy", tmp_path / "home")
    try:
        yield mp
    finally:
        mp.close()


def _param_show(mp: MavProxy, name: str) -> float:
    mp.send(f"param show {name}")
    return float(mp.expect(rf"\b{name}\s+(-?[\d.]+(?:e[-+]?\d+)?)\b").group(1))


def _served_param_lists(gcs_log: Path) -> tuple[int, int]:
    """(PARAM_REQUEST_LIST from MAVProxy, PARAM_VALUE sent after the first) in gcs_link.tlog."""
    requests, values = 0, 0
    for _, msg in read_tlog(gcs_log, load_dialect()):
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST" and msg.get_srcSystem() == MAVPROXY_SYSTEM_ID:
            requests += 1
        elif kind == "PARAM_VALUE" and requests and from_vehicle(msg):
            values += 1
    return requests, values


def test_mavproxy_fetches_sets_parameters_and_commands_a_target(signed_pair, mavproxy):
    pair, mp = signed_pair, mavproxy
    link = pair.link
    tele = TelemetryWatch()
    wait_sim_time(link, tele, 0.5)
    # GIVEN MAVProxy connected to the flying flight computer over the signed link (its
    # connection lines may have come before the fixture's "allow_unsigned False", which
    # read them: the flake of 3 in 6 CI runs under pytest-xdist)
    mp.expect(r"Detected vehicle 1:1|online system 1", STARTUP_TIMEOUT_S, seen_too=True)
    # WHEN it fetches the parameters
    mp.send("param fetch")
    count = int(mp.expect(r"Received (\d+) parameters").group(1))
    # THEN it got the whole table, and the flight computer served its request
    assert count == len(PARAMS)
    # (the flight computer logs each value just after sending it: wait for the record)
    deadline = time.monotonic() + LINK_TIMEOUT_S
    requests, values = _served_param_lists(pair.run_dir / "gcs_link.tlog")
    while values < len(PARAMS) and time.monotonic() < deadline:
        select.select([], [], [], 0.1)
        requests, values = _served_param_lists(pair.run_dir / "gcs_link.tlog")
    assert requests >= 1 and values >= len(PARAMS), (requests, values)
    assert _param_show(mp, "CTL_K2_Q") == 5.0

    # WHEN it sets a gain
    mp.send("param set CTL_K2_Q 6")

    # THEN the vehicle echoes the new value to MAVProxy (the one that asked), MAVProxy
    # shows it, and a read of our own gives it too
    deadline = time.monotonic() + LINK_TIMEOUT_S
    while _param_show(mp, "CTL_K2_Q") != 6.0:  # MAVProxy takes the echo on its own thread
        assert time.monotonic() < deadline, "MAVProxy never showed CTL_K2_Q = 6"
        link.poll(0.1)
    assert commands.get_param(link, "CTL_K2_Q").value == float32(6.0)

    # WHEN it sends the stock MAV_CMD_USER_1 with alpha 8, beta 0, phi 20 deg
    watch(link, lambda m: m.get_type() == "F16_CONTROLLER_STATUS", on_message=tele)
    mp.send("long MAV_CMD_USER_1 {:g} {:g} {:g}".format(*TARGET))
    # THEN the command is ACCEPTED and the aircraft flies to it, settling within
    # SETTLE_SIM_S of simulated time from the first frame flown with the new target (in
    # lockstep the simulation runs on while MAVProxy sends, so the time it takes MAVProxy
    # is not the aircraft's)
    mp.expect(r"COMMAND_ACK.*USER_1.*ACCEPTED")

    def targeted(msg) -> bool:
        target = tele.now.target_deg
        return target is not None and target[2] == pytest.approx(20.0)

    watch(link, targeted, on_message=tele)
    t_sent = tele.sim_time_s()

    def arrived(msg) -> bool:
        now = tele.now
        return (
            now.alpha_deg is not None
            and now.phi_deg is not None
            and now.target_deg is not None
            and now.target_deg[2] == pytest.approx(20.0)
            and abs(now.alpha_deg - TARGET[0]) < ALPHA_TOLERANCE_DEG
            and abs(now.phi_deg - TARGET[2]) < PHI_TOLERANCE_DEG
        )

    watch(link, arrived, on_message=tele)
    assert tele.now.target_deg == pytest.approx(TARGET)
    took = tele.sim_time_s() - t_sent
    assert took < SETTLE_SIM_S, f"the target took {took:.2f} simulated s to arrive"
    assert mp.proc.poll() is None, "MAVProxy died"


def test_mavproxy_without_the_key_is_refused_and_told_why(signed_pair, mavproxy_without_key):
    pair, mp = signed_pair, mavproxy_without_key
    # GIVEN MAVProxy started without the key against the signed link
    # WHEN it sends (its heartbeats, a parameter fetch and a target)
    mp.send("param fetch")
    mp.send("long MAV_CMD_USER_1 12 0 40")
    # THEN the vehicle tells it, in clear, that unsigned frames are refused
    mp.expect(rf"AP: {REFUSED_NOTICE}")
    # AND nothing it sent reached the flight computer: none of it is in the vehicle's log
    tele = TelemetryWatch()
    wait_sim_time(pair.link, tele, tele.sim_time_s() + 0.5 if tele.now.sim_time_s else 1.0)
    assert tele.now.target_deg is None or tele.now.target_deg[2] != pytest.approx(40.0)
    got = [m for _, m in read_tlog(pair.run_dir / "gcs_link.tlog", load_dialect())]
    assert not [m for m in got if m.get_srcSystem() == MAVPROXY_SYSTEM_ID]
    assert mp.proc.poll() is None, "MAVProxy died"
