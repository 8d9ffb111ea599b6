"""MAVLink 2 signing of a link: signed round trips, every refusal counted, keys, MAVProxy.

Frames are packed and parsed by pymavlink's stock ``ardupilotmega`` module. The verifier's
clock is fixed (``NOW_UNIX_S``) except in the MAVProxy test, which runs on the wall clock
because MAVProxy signs with it.
"""

from __future__ import annotations

import hashlib
import os
import queue
import re
import shutil
import socket
import stat
import subprocess
import sys
import threading
import time
from datetime import UTC, datetime
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from simlink.signing import (
    KEY_BYTES,
    KeyFileError,
    Refusal,
    SignatureVerifier,
    advance_timestamp,
    enable_signing,
    frame_signature,
    generate_key,
    key_from_passphrase,
    read_key,
    signing_timestamp,
    write_key,
)

NOW_UNIX_S = 1_700_000_000.0  #: 2023-11-14 22:13:20 UTC, the fixed clock of the unit tests
KEY = bytes(range(KEY_BYTES))
OTHER_KEY = bytes(range(100, 100 + KEY_BYTES))
TICKS_PER_S = 100_000  #: MAVLink signing timestamps count 10 us ticks
LINK_ID = 2


def _clock() -> float:
    return NOW_UNIX_S


def _now_ticks() -> int:
    epoch_2015 = datetime(2015, 1, 1, tzinfo=UTC).timestamp()
    return round((NOW_UNIX_S - epoch_2015) * TICKS_PER_S)


def _signed_tx(key: bytes = KEY, link_id: int = LINK_ID, system: int = 255, component: int = 190):
    tx = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    enable_signing(tx, key, link_id, NOW_UNIX_S)
    return tx


def _command(n: int = 0) -> mavlink.MAVLink_command_long_message:
    return mavlink.MAVLink_command_long_message(1, 1, 31010, 0, 8.0 + n, 0, 20.0, 0, 0, 0, 0)


def _pack(tx, msg=None, **kwargs) -> bytes:
    frame = bytes((msg or _command()).pack(tx, **kwargs))
    tx.seq = (tx.seq + 1) % 256
    return frame


def _timestamp_of(frame: bytes) -> int:
    return int.from_bytes(frame[-12:-6], "little")


def _with_timestamp(frame: bytes, timestamp: int, signature: bytes) -> bytes:
    """``frame`` with its signing timestamp and signature bytes replaced (a forgery)."""
    return frame[:-12] + timestamp.to_bytes(6, "little") + signature


# --- timestamps and the signature itself ---------------------------------------------------


def test_signing_timestamp_counts_10_us_ticks_since_2015():
    # GIVEN the signing epoch from the calendar (2015-01-01 UTC)
    epoch = datetime(2015, 1, 1, tzinfo=UTC).timestamp()
    # THEN it is tick 0, 1.5 s later is 150 000 ticks, and a clock never set counts as 0
    assert signing_timestamp(epoch) == 0
    assert signing_timestamp(epoch + 1.5) == 150_000
    assert signing_timestamp(0.0) == 0
    assert signing_timestamp(NOW_UNIX_S) == _now_ticks()


def test_pymavlink_signs_as_the_spec_says_and_the_verifier_checks_the_same_bytes():
    # GIVEN a frame pymavlink signed with our setup
    tx = _signed_tx()
    frame = _pack(tx)
    # THEN it is flagged signed, carries our link id and the clock's timestamp, and its
    # signature is sha256(key + everything before the signature)[:6] (MAVLink 2 spec)
    assert frame[0] == 0xFD and frame[2] & 0x01
    assert frame[-13] == LINK_ID
    assert _timestamp_of(frame) == _now_ticks()
    assert frame[-6:] == hashlib.sha256(KEY + frame[:-6]).digest()[:6]
    assert frame_signature(KEY, frame[:-6]) == frame[-6:]


# --- round trip ---------------------------------------------------------------------------


def test_signed_frames_round_trip_between_two_pymavlink_objects():
    # GIVEN a signing transmitter and a verifier with the same key in front of a plain parser
    tx = _signed_tx()
    verifier = SignatureVerifier(KEY, _clock)
    rx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    # WHEN five commands go through, two of them in one datagram
    frames = [_pack(tx, _command(n)) for n in range(5)]
    datagrams = [frames[0], frames[1] + frames[2], frames[3], frames[4]]
    msgs = []
    for datagram in datagrams:
        passed = verifier.filter_datagram(datagram)
        assert passed == datagram
        msgs.extend(rx.parse_buffer(passed) or [])
    # THEN all five arrive intact, signed, with strictly increasing timestamps
    assert [m.param1 for m in msgs] == [8.0, 9.0, 10.0, 11.0, 12.0]
    # (a parser given no key reports get_signed() False; the frame bytes carry the trailer)
    assert all(m.get_msgbuf()[2] & 0x01 and m.get_msgbuf()[-13] == LINK_ID for m in msgs)
    stamps = [_timestamp_of(f) for f in frames]
    assert stamps == list(range(_now_ticks(), _now_ticks() + 5))
    assert verifier.counters.accepted == 5 and verifier.counters.refused == 0
    assert verifier.last_timestamp(255, 190, LINK_ID) == stamps[-1]


def test_advance_timestamp_follows_the_clock_and_never_goes_back():
    # GIVEN a transmitter set up at NOW that has sent 3 frames
    tx = _signed_tx()
    for _ in range(3):
        _pack(tx)
    assert tx.signing.timestamp == _now_ticks() + 3
    # WHEN the clock is 2 s later, THEN the next timestamp is the clock's
    advance_timestamp(tx, NOW_UNIX_S + 2.0)
    assert tx.signing.timestamp == _now_ticks() + 2 * TICKS_PER_S
    # WHEN the clock steps back 10 s, THEN nothing changes
    advance_timestamp(tx, NOW_UNIX_S - 10.0)
    assert tx.signing.timestamp == _now_ticks() + 2 * TICKS_PER_S


# --- every refusal, counted ---------------------------------------------------------------


def _unsigned_v2() -> bytes:
    return _pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190))


def _mavlink1() -> bytes:
    return _pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190), force_mavlink1=True)


def _wrong_key() -> bytes:
    return _pack(_signed_tx(OTHER_KEY))


def _future() -> bytes:
    tx = _signed_tx()
    tx.signing.timestamp = _now_ticks() + 60 * TICKS_PER_S + 1
    return _pack(tx)


def _stale() -> bytes:
    tx = _signed_tx()
    tx.signing.timestamp = _now_ticks() - 60 * TICKS_PER_S - 1
    return _pack(tx)


@pytest.mark.parametrize(
    ("make_frame", "reason"),
    [
        (_unsigned_v2, Refusal.UNSIGNED),
        (_mavlink1, Refusal.MAVLINK1),
        (_wrong_key, Refusal.BAD_SIGNATURE),
        (_future, Refusal.FUTURE),
        (_stale, Refusal.STALE),
        (lambda: _pack(_signed_tx())[:-1], Refusal.MALFORMED),
    ],
    ids=lambda v: v.value if isinstance(v, Refusal) else "",
)
def test_a_frame_is_refused_and_counted_under_its_reason(make_frame, reason):
    # GIVEN a fresh verifier and one frame of the kind
    verifier = SignatureVerifier(KEY, _clock)
    frame = make_frame()
    # WHEN it arrives as a datagram
    passed = verifier.filter_datagram(frame)
    # THEN nothing passes, one refusal is counted under its reason and nowhere else
    assert passed == b""
    counts = {r: getattr(verifier.counters, r.value) for r in Refusal}
    assert counts == {r: int(r is reason) for r in Refusal}
    assert verifier.counters.accepted == 0
    # AND no stream state was created by it
    assert verifier.last_timestamp(255, 190, LINK_ID) is None


def test_a_replay_of_an_identical_frame_is_refused():
    # GIVEN a verifier that accepted one signed frame
    verifier = SignatureVerifier(KEY, _clock)
    frame = _pack(_signed_tx())
    assert verifier.check_frame(frame) is None
    # WHEN the very same bytes arrive again
    # THEN they are refused as replayed, counted once
    assert verifier.check_frame(frame) is Refusal.REPLAYED
    assert (verifier.counters.accepted, verifier.counters.replayed) == (1, 1)


def test_an_older_timestamp_on_the_same_stream_is_refused_but_other_streams_are_independent():
    # GIVEN a verifier that accepted a frame stamped NOW + 100 ticks on link 2
    verifier = SignatureVerifier(KEY, _clock)
    tx = _signed_tx()
    tx.signing.timestamp = _now_ticks() + 100
    assert verifier.check_frame(_pack(tx)) is None
    # WHEN a genuine frame stamped NOW + 50 ticks arrives on the same stream
    tx.signing.timestamp = _now_ticks() + 50
    # THEN it is refused as replayed
    assert verifier.check_frame(_pack(tx)) is Refusal.REPLAYED
    # AND the same timestamp on another link id or from another component is accepted
    assert verifier.check_frame(_pack(_signed_tx(link_id=3))) is None
    assert verifier.check_frame(_pack(_signed_tx(component=191))) is None
    assert (verifier.counters.accepted, verifier.counters.replayed) == (3, 1)


def test_the_future_limit_is_60_s_ahead_of_the_clock_to_the_tick():
    # GIVEN frames stamped exactly 60 s ahead, then one tick more (on another stream)
    verifier = SignatureVerifier(KEY, _clock)
    at_limit = _signed_tx()
    at_limit.signing.timestamp = _now_ticks() + 60 * TICKS_PER_S
    beyond = _signed_tx(link_id=9)
    beyond.signing.timestamp = _now_ticks() + 60 * TICKS_PER_S + 1
    # THEN the first is accepted and the second refused
    assert verifier.check_frame(_pack(at_limit)) is None
    assert verifier.check_frame(_pack(beyond)) is Refusal.FUTURE


def test_a_refused_frame_in_a_datagram_does_not_take_its_neighbours_with_it():
    # GIVEN a datagram: good, wrong key, good, unsigned, good, then three stray bytes
    tx = _signed_tx()
    good = [_pack(tx, _command(n)) for n in range(3)]
    datagram = good[0] + _wrong_key() + good[1] + _unsigned_v2() + good[2] + b"\xfd\x05\x00"
    verifier = SignatureVerifier(KEY, _clock)
    # WHEN it is filtered
    passed = verifier.filter_datagram(datagram)
    # THEN the three good frames pass in order and each refusal is counted
    assert passed == b"".join(good)
    c = verifier.counters
    assert (c.accepted, c.bad_signature, c.unsigned, c.malformed, c.refused) == (3, 1, 1, 1, 3)


# --- the forged far-future frame ----------------------------------------------------------


def _forged_far_future(genuine: bytes) -> bytes:
    """``genuine`` restamped at the largest 48-bit timestamp with a made-up signature."""
    return _with_timestamp(genuine, (1 << 48) - 1, b"\x00\x11\x22\x33\x44\x55")


def test_a_forged_far_future_frame_does_not_lock_out_the_key_holder():
    # GIVEN a verifier that accepted a first genuine frame
    tx = _signed_tx()
    verifier = SignatureVerifier(KEY, _clock)
    first = _pack(tx)
    assert verifier.check_frame(first) is None
    # WHEN a forgery of the next frame, stamped in the far future, arrives first
    genuine = _pack(tx)
    assert verifier.check_frame(_forged_far_future(genuine)) is Refusal.BAD_SIGNATURE
    # THEN the stream's timestamp did not move, and the genuine frame is still accepted
    assert verifier.last_timestamp(255, 190, LINK_ID) == _timestamp_of(first)
    assert verifier.check_frame(genuine) is None
    # AND a forgery as the very first frame of a stream opens nothing either
    fresh = SignatureVerifier(KEY, _clock)
    assert fresh.check_frame(_forged_far_future(first)) is Refusal.BAD_SIGNATURE
    assert fresh.last_timestamp(255, 190, LINK_ID) is None
    assert fresh.check_frame(first) is None


def test_the_same_forgery_locks_out_pymavlinks_own_signature_check():
    """Why the verifier exists: pymavlink records the timestamp before checking the signature.

    If a future pymavlink verifies first, this test skips and the verifier is merely
    redundant with it.
    """
    # GIVEN pymavlink's own receive-side signing, and a first genuine frame it accepted
    tx = _signed_tx()
    rx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    rx.signing.secret_key = KEY
    rx.robust_parsing = True
    first, genuine = _pack(tx), _pack(tx)
    assert [m.get_type() for m in rx.parse_buffer(first)] == ["COMMAND_LONG"]
    # WHEN the forgery arrives, then the genuine frame
    rx.parse_buffer(_forged_far_future(genuine))
    after = [m.get_type() for m in rx.parse_buffer(genuine) or []]
    if after == ["COMMAND_LONG"]:
        pytest.skip("this pymavlink checks the signature before recording the timestamp")
    # THEN pymavlink refuses the genuine frame: the real sender is locked out
    assert after == ["BAD_DATA"]


# --- keys ---------------------------------------------------------------------------------


def test_generated_keys_are_32_random_bytes():
    a, b = generate_key(), generate_key()
    assert len(a) == len(b) == 32 and a != b


def test_the_passphrase_key_is_the_sha256_of_the_passphrase_as_mavproxy_derives_it():
    # GIVEN the digest computed here with hashlib (MAVProxy's passphrase_to_key does the same)
    expected = hashlib.sha256(b"correct-horse-battery-staple").digest()
    # THEN the derived key is that digest
    assert key_from_passphrase("correct-horse-battery-staple") == expected
    # AND passphrases MAVProxy's command line could not pass whole are refused
    for bad in ("", "two words", "tab\there", "caf\u00e9"):
        with pytest.raises(ValueError, match="printable ASCII"):
            key_from_passphrase(bad)


def test_a_key_file_round_trips_as_hex_with_mode_0600_whatever_the_umask(tmp_path):
    # GIVEN a permissive umask
    path = tmp_path / "link.key"
    old = os.umask(0)
    try:
        # WHEN a key is written
        write_key(path, KEY)
    finally:
        os.umask(old)
    # THEN the file is 64 hex digits and a newline, owner read/write only, and reads back
    assert path.read_text() == KEY.hex() + "\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert read_key(path) == KEY


def test_an_existing_key_file_is_not_overwritten_unless_asked(tmp_path):
    path = tmp_path / "link.key"
    write_key(path, KEY)
    with pytest.raises(KeyFileError, match=rf"^{re.escape(str(path))}: exists"):
        write_key(path, OTHER_KEY)
    assert read_key(path) == KEY
    # an overwritten file that others could read becomes private again
    path.chmod(0o644)
    write_key(path, OTHER_KEY, overwrite=True)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert read_key(path) == OTHER_KEY


def _write_private(path: Path, text: str) -> Path:
    path.write_text(text)
    path.chmod(0o600)
    return path


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("ab" * 31 + "\n", "expected 64 hex digits, found 62 characters"),
        ("ab" * 33, "expected 64 hex digits, found 66 characters"),
        ("zz" * 32, "expected 64 hex digits"),
        ("", "expected 64 hex digits, found 0 characters"),
    ],
    ids=["31-bytes", "33-bytes", "not-hex", "empty"],
)
def test_a_key_file_without_a_32_byte_hex_key_is_refused_in_one_line(tmp_path, content, expected):
    path = _write_private(tmp_path / "bad.key", content)
    with pytest.raises(KeyFileError) as err:
        read_key(path)
    message = str(err.value)
    assert message.startswith(f"{path}: not a signing key") and expected in message
    assert "\n" not in message


def test_a_missing_key_file_is_named_in_one_line(tmp_path):
    path = tmp_path / "absent.key"
    with pytest.raises(KeyFileError) as err:
        read_key(path)
    assert str(err.value) == f"{path}: no such signing key file"


@pytest.mark.skipif(os.name != "posix", reason="file modes are POSIX")
def test_a_key_file_others_can_read_is_refused(tmp_path):
    path = tmp_path / "shared.key"
    write_key(path, KEY)
    path.chmod(0o644)
    with pytest.raises(KeyFileError, match=r"accessible by others \(mode 0644\); chmod 600"):
        read_key(path)


def test_an_unreadable_key_file_is_named_in_one_line(tmp_path):
    # GIVEN a path that cannot be read as a file (a folder: unreadable even for root)
    path = tmp_path / "folder.key"
    path.mkdir()
    with pytest.raises(KeyFileError) as err:
        read_key(path)
    assert str(err.value).startswith(f"{path}: cannot read signing key: ")
    assert "\n" not in str(err.value)


def test_a_wrong_length_key_is_refused_everywhere(tmp_path):
    with pytest.raises(KeyFileError, match="32 bytes, not 16"):
        write_key(tmp_path / "short.key", bytes(16))
    with pytest.raises(ValueError, match="32 bytes"):
        SignatureVerifier(bytes(16), _clock)
    with pytest.raises(ValueError, match="32 bytes"):
        enable_signing(mavlink.MAVLink(None), bytes(16), 0, NOW_UNIX_S)


# --- MAVProxy, headless -------------------------------------------------------------------

PASSPHRASE = "f16-sitl-test-passphrase"
MAVPROXY_SYSTEM_ID = 254
WAIT_S = 30.0  #: wall-clock guard on anything awaited from MAVProxy (only hit on failure)


class _MavProxy:
    """MAVProxy as a child: lines typed into stdin, output lines collected by a thread."""

    def __init__(self, argv: list[str], env: dict[str, str], cwd: Path) -> None:
        self.proc = subprocess.Popen(
            argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
            cwd=cwd,
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str) -> None:
        regex, deadline = re.compile(pattern), time.monotonic() + WAIT_S
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                line = self.lines.get(timeout=remaining)
            except queue.Empty:
                break
            if line is None:
                break
            self.seen.append(line)
            if regex.search(line):
                return
        raise AssertionError(f"no MAVProxy line matched {pattern!r}:\n" + "\n".join(self.seen))

    def close(self) -> None:
        try:
            if self.proc.stdin is not None:
                self.proc.stdin.close()  # end of input ends MAVProxy's shell
        except OSError:
            pass
        try:
            self.proc.wait(10.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def vehicle_socket():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(WAIT_S)
    yield sock
    sock.close()


@pytest.fixture
def mavproxy_with_passphrase(vehicle_socket, tmp_path):
    """MAVProxy given the passphrase the README way (``~/.mavproxy/signing.keys``)."""
    pytest.importorskip("MAVProxy", reason="MAVProxy is not installed (pip install -e '.[test]')")
    script = shutil.which("mavproxy.py") or str(Path(sys.executable).parent / "mavproxy.py")
    assert Path(script).exists(), "mavproxy.py is not installed beside the interpreter"
    port = vehicle_socket.getsockname()[1]
    home, state = tmp_path / "home", tmp_path / "mavproxy"
    (home / ".mavproxy").mkdir(parents=True)
    state.mkdir()
    (home / ".mavproxy" / "signing.keys").write_text(f"127.0.0.1:{port} {PASSPHRASE}\n")
    argv = [
        sys.executable,
        script,
        f"--master=udpout:127.0.0.1:{port}",
        f"--state-basedir={state}",
        "--default-modules=signing",
        f"--source-system={MAVPROXY_SYSTEM_ID}",
        "--mav20",
    ]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "HOME": str(home), "DISPLAY": ""}
    mp = _MavProxy(argv, env, state)
    try:
        yield mp
    finally:
        mp.close()


@pytest.mark.integration
def test_mavproxy_with_the_passphrase_and_the_key_file_share_a_signed_link(
    mavproxy_with_passphrase, vehicle_socket, tmp_path
):
    mp = mavproxy_with_passphrase
    # GIVEN the vehicle's key file written from the same passphrase, and MAVProxy told to
    # refuse unsigned frames (its default accepts them)
    key_file = tmp_path / "vehicle.key"
    write_key(key_file, key_from_passphrase(PASSPHRASE))
    key = read_key(key_file)
    mp.send("set allow_unsigned 0")
    mp.send("set allow_unsigned")
    mp.expect(r"allow_unsigned\s+False")
    # WHEN MAVProxy's heartbeats arrive at the vehicle's socket
    verifier = SignatureVerifier(key, time.time)
    frames = b""
    while verifier.counters.accepted < 2:
        datagram, mavproxy_address = vehicle_socket.recvfrom(65535)
        frames += verifier.filter_datagram(datagram)
    # THEN they are signed with that key and accepted, and none was refused
    assert verifier.counters.refused == 0
    rx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msgs = rx.parse_buffer(frames) or []
    assert {m.get_type() for m in msgs} == {"HEARTBEAT"}
    assert {m.get_srcSystem() for m in msgs} == {MAVPROXY_SYSTEM_ID}

    # WHEN the vehicle sends a signed heartbeat, an unsigned text, a text signed with
    # another key (on another link id, so as not to trip pymavlink's own lockout), and a
    # signed text, in that order
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    enable_signing(tx, key, 0, time.time())
    stranger = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    enable_signing(stranger, generate_key(), 7, time.time())
    plain = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    heartbeat = mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_GENERIC, 0, 0, 4, 3
    )
    for sender, msg in [
        (tx, heartbeat),
        (plain, mavlink.MAVLink_statustext_message(4, b"unsigned-text-refused")),
        (stranger, mavlink.MAVLink_statustext_message(4, b"stranger-text-refused")),
        (tx, mavlink.MAVLink_statustext_message(4, b"signed-text-accepted")),
    ]:
        vehicle_socket.sendto(_pack(sender, msg), mavproxy_address)
    # THEN MAVProxy shows the signed text, and neither refused one came before it
    mp.expect(r"AP: signed-text-accepted")
    assert not [line for line in mp.seen if "refused" in line]
