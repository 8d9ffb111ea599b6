"""MAVLink 2 message signing of one link: keys, signed outgoing frames, checked incoming ones.

A signed MAVLink 2 frame carries a 13-byte trailer: the sender's link id (1 byte), a 48-bit
timestamp in 10 µs units since 2015-01-01 00:00:00 UTC, and the first 6 bytes of
``sha256(secret_key + header + payload + crc + link_id + timestamp)`` (the header from its
magic byte on). A receiver accepts a frame only if that signature matches and its timestamp
is newer than the last one accepted from the same (system, component, link id) stream.

Sending
    :func:`enable_signing` sets up a pymavlink ``MAVLink`` object that only packs (the
    endpoint's transmit side), and :func:`advance_timestamp` before each datagram keeps its
    timestamp at least the wall clock. pymavlink then signs every frame ``msg.pack(mav)``
    writes, adding one to the timestamp per frame, so timestamps strictly increase.
Receiving
    :class:`SignatureVerifier` checks whole datagrams *before* they are parsed
    (:meth:`SignatureVerifier.filter_datagram`) and passes on only the frames it accepts;
    the parsing ``MAVLink`` object is given no key (so its messages say ``get_signed()``
    False: the verifier, not the parser, vouched for them). It is not done inside pymavlink's parser
    because pymavlink 2.4.50's ``MAVLink.check_signature`` records a frame's timestamp
    *before* it compares the signature: one forged frame with a far-future timestamp and any
    signature makes every later genuine frame of that stream "old", locking the real sender
    out. Here no timestamp state changes until the signature has been verified, and a
    timestamp more than :attr:`SignatureVerifier.max_ahead_s` ahead of the local clock is
    refused even when signed. Every refused frame is counted under its :class:`Refusal`.

Keys
    32 random bytes (:func:`generate_key`). A key file (:func:`write_key`,
    :func:`read_key`) holds the key as 64 hexadecimal digits and one newline, mode 0600.
    MAVProxy's ``signing`` module takes a passphrase instead and uses its SHA-256 digest as
    the key: :func:`key_from_passphrase` gives the same key, so a vehicle started with that
    key file and MAVProxy typing ``signing key PASSPHRASE`` share a link.

References
----------
MAVLink message signing, https://mavlink.io/en/guide/message_signing.html
"""

from __future__ import annotations

import enum
import hashlib
import hmac
import os
import secrets
import stat
import struct
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

KEY_BYTES = 32  #: length of a MAVLink 2 secret key
SIGNING_EPOCH_UNIX_S = 1_420_070_400  #: 2015-01-01 00:00:00 UTC, the signing timestamps' zero
TICKS_PER_S = 100_000  #: signing timestamps count 10 µs ticks
MAX_TIMESTAMP = (1 << 48) - 1  #: the timestamp field is 48 bits wide

_MAGIC_V1, _MAGIC_V2 = 0xFE, 0xFD
_HEADER_V1, _HEADER_V2 = 6, 10  #: header bytes, magic included
_CRC_BYTES = 2
_SIGNATURE_BLOCK = 13  #: link id (1) + timestamp (6) + signature (6)
_SIGNATURE_BYTES = 6
_IFLAG_SIGNED = 0x01  #: the only incompatibility flag MAVLink 2 defines


class KeyFileError(Exception):
    """A signing key file that cannot be used; the message is one line naming the file."""


class Refusal(enum.Enum):
    """Why an incoming frame was refused; each value names a :class:`SigningCounters` field."""

    UNSIGNED = "unsigned"  #: a MAVLink 2 frame without a signature
    MAVLINK1 = "mavlink1"  #: a MAVLink 1 frame (it cannot carry a signature)
    BAD_SIGNATURE = "bad_signature"  #: signed with another key, or altered
    REPLAYED = "replayed"  #: timestamp not newer than the stream's last accepted one
    STALE = "stale"  #: the first frame of a stream, timestamp too far behind the clock
    FUTURE = "future"  #: timestamp implausibly far ahead of the local clock
    MALFORMED = "malformed"  #: not a whole frame (unknown magic, flags or length)


@dataclass(slots=True)
class SigningCounters:
    """Frames a :class:`SignatureVerifier` has accepted, and refused by reason."""

    accepted: int = 0  #: frames with a good signature and a fresh timestamp
    unsigned: int = 0  #: MAVLink 2 frames without a signature
    mavlink1: int = 0  #: MAVLink 1 frames
    bad_signature: int = 0  #: frames whose signature does not match the key
    replayed: int = 0  #: timestamp not newer than the last accepted one of its stream
    stale: int = 0  #: a new stream's first timestamp too far behind the clock
    future: int = 0  #: timestamp too far ahead of the clock
    malformed: int = 0  #: datagram tails that are not whole frames

    @property
    def refused(self) -> int:
        """Frames refused for any reason."""
        counts: list[int] = [getattr(self, f.name) for f in fields(self)]
        return sum(counts) - self.accepted


def generate_key() -> bytes:
    """A new random secret key.

    Returns
    -------
    bytes
        :data:`KEY_BYTES` bytes from the operating system's secure generator.
    """
    return secrets.token_bytes(KEY_BYTES)


def key_from_passphrase(passphrase: str) -> bytes:
    """The key MAVProxy's ``signing setup`` / ``signing key`` derive from a passphrase.

    MAVProxy (``MAVProxy/modules/mavproxy_signing.py``, ``passphrase_to_key``) encodes the
    passphrase as ASCII and uses its SHA-256 digest as the key. Its command line splits on
    whitespace and keeps the first word only, so a passphrase it can use is non-empty
    printable ASCII without spaces; anything else is refused here rather than silently
    giving a key MAVProxy would never derive.

    Parameters
    ----------
    passphrase : str
        Printable ASCII, no whitespace.

    Returns
    -------
    bytes
        ``sha256(passphrase.encode("ascii"))``, 32 bytes.

    Raises
    ------
    ValueError
        If the passphrase is empty, not printable ASCII, or holds whitespace.
    """
    if not passphrase or not all("!" <= c <= "~" for c in passphrase):
        raise ValueError(
            "a signing passphrase must be non-empty printable ASCII without spaces "
            "(MAVProxy's 'signing key' takes one such word)"
        )
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def write_key(path: str | os.PathLike[str], key: bytes, *, overwrite: bool = False) -> None:
    """Write ``key`` to a new file readable by its owner only (mode 0600), as hex digits.

    Parameters
    ----------
    path : path-like
        The key file; it must not exist unless ``overwrite``.
    key : bytes
        :data:`KEY_BYTES` bytes.
    overwrite : bool
        Replace an existing file (its mode is reset to 0600).

    Raises
    ------
    KeyFileError
        If the key has the wrong length, the file exists (without ``overwrite``) or
        cannot be written.
    """
    path = Path(path)
    if len(key) != KEY_BYTES:
        raise KeyFileError(f"{path}: a signing key is {KEY_BYTES} bytes, not {len(key)}")
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        fd = os.open(path, flags, 0o600)
    except FileExistsError:
        raise KeyFileError(f"{path}: exists; refusing to overwrite a signing key") from None
    except OSError as e:
        raise KeyFileError(f"{path}: cannot write signing key: {e.strerror}") from None
    with os.fdopen(fd, "w", encoding="ascii") as f:
        # The mode given to open() is only used for a new file and is masked by umask.
        os.fchmod(f.fileno(), 0o600)
        f.write(key.hex() + "\n")


def read_key(path: str | os.PathLike[str]) -> bytes:
    """Read a key file written by :func:`write_key`.

    Parameters
    ----------
    path : path-like
        A file holding exactly 64 hexadecimal digits (surrounding whitespace allowed),
        accessible by its owner only.

    Returns
    -------
    bytes
        The :data:`KEY_BYTES`-byte key.

    Raises
    ------
    KeyFileError
        If the file is missing or unreadable, readable or writable by group or others, or
        does not hold a 32-byte key in hex; the message is one line naming the file.
    """
    path = Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise KeyFileError(f"{path}: no such signing key file") from None
    except UnicodeDecodeError:
        raise KeyFileError(f"{path}: not a signing key (expected 64 hex digits)") from None
    except OSError as e:
        raise KeyFileError(f"{path}: cannot read signing key: {e.strerror}") from None
    if os.name == "posix" and mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(
            f"{path}: signing key is accessible by others (mode {stat.S_IMODE(mode):04o}); "
            f"chmod 600 {path}"
        )
    digits = text.strip()
    try:
        key = bytes.fromhex(digits)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES or len(digits) != 2 * KEY_BYTES:
        raise KeyFileError(
            f"{path}: not a signing key (expected {2 * KEY_BYTES} hex digits, "
            f"found {len(digits)} characters)"
        )
    return key


def signing_timestamp(unix_time_s: float) -> int:
    """A signing timestamp: 10 µs ticks since 2015-01-01 00:00:00 UTC.

    Parameters
    ----------
    unix_time_s : float
        Seconds since 1970-01-01 00:00:00 UTC (``time.time()``); earlier than 2015 counts
        as 2015 (a clock that was never set).

    Returns
    -------
    int
        The timestamp, in [0, :data:`MAX_TIMESTAMP`]. MAVProxy and pymavlink's
        ``mavfile.setup_signing`` compute theirs the same way.
    """
    ticks = int((max(unix_time_s, SIGNING_EPOCH_UNIX_S) - SIGNING_EPOCH_UNIX_S) * TICKS_PER_S)
    return min(ticks, MAX_TIMESTAMP)


def enable_signing(mav: Any, key: bytes, link_id: int, unix_time_s: float) -> None:
    """Make ``mav`` (a pymavlink ``MAVLink`` that packs frames) sign every frame it packs.

    Give the key only to a ``MAVLink`` object used to pack: one that also parses would check
    incoming signatures with pymavlink's ``check_signature`` (see the module docstring).

    Parameters
    ----------
    mav : pymavlink MAVLink
        The transmit side of a link.
    key : bytes
        :data:`KEY_BYTES`-byte secret key.
    link_id : int
        This link's id in [0, 255]; with the source system and component it names the
        stream a receiver tracks timestamps for.
    unix_time_s : float
        Wall-clock time now, seconds since 1970 (the first timestamp).
    """
    if len(key) != KEY_BYTES:
        raise ValueError(f"a signing key is {KEY_BYTES} bytes, not {len(key)}")
    if not 0 <= link_id <= 255:
        raise ValueError(f"link id {link_id} is not in [0, 255]")
    mav.signing.secret_key = bytes(key)
    mav.signing.link_id = link_id
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = None
    mav.signing.timestamp = signing_timestamp(unix_time_s)


def advance_timestamp(mav: Any, unix_time_s: float) -> None:
    """Bring the next signing timestamp of ``mav`` up to the wall clock, never back.

    pymavlink adds one tick per signed frame, so a link that sends little falls behind the
    clock, and a receiver seeing it anew would take it for a stale stream; calling this
    before each datagram keeps it current. A clock stepped back changes nothing.

    Parameters
    ----------
    mav : pymavlink MAVLink
        A transmit side set up by :func:`enable_signing`.
    unix_time_s : float
        Wall-clock time now, seconds since 1970.
    """
    mav.signing.timestamp = max(mav.signing.timestamp, signing_timestamp(unix_time_s))


def frame_length(data: bytes, offset: int = 0) -> int | None:
    """Length of the MAVLink frame starting at ``data[offset]``, from its header alone.

    Parameters
    ----------
    data : bytes
        Frames back to back (a datagram).
    offset : int
        Where the frame starts.

    Returns
    -------
    int or None
        Bytes in the frame, signature included; None if no MAVLink 1 or 2 header starts
        there (unknown magic, an incompatibility flag MAVLink 2 does not define, or too few
        bytes for a header). The frame may still run past the end of ``data``.
    """
    if offset >= len(data):
        return None
    magic = data[offset]
    if magic == _MAGIC_V1 and offset + 1 < len(data):
        return _HEADER_V1 + data[offset + 1] + _CRC_BYTES
    if magic != _MAGIC_V2 or offset + _HEADER_V2 > len(data):
        return None
    flags = data[offset + 2]
    if flags & ~_IFLAG_SIGNED:
        return None
    trailer = _SIGNATURE_BLOCK if flags & _IFLAG_SIGNED else 0
    return _HEADER_V2 + data[offset + 1] + _CRC_BYTES + trailer


def frame_signature(key: bytes, signed_part: bytes) -> bytes:
    """The 6-byte MAVLink 2 signature of a frame.

    Parameters
    ----------
    key : bytes
        The secret key.
    signed_part : bytes
        The frame up to its signature: header (from the magic byte), payload, CRC, link id
        and the 6-byte little-endian timestamp.

    Returns
    -------
    bytes
        The first 6 bytes of ``sha256(key + signed_part)``.
    """
    return hashlib.sha256(key + signed_part).digest()[:_SIGNATURE_BYTES]


def sign_packed(signing: Any, frame: bytes) -> bytes:
    """A frame packed with the signed flag, its signature appended as pymavlink appends it.

    Parameters
    ----------
    signing : pymavlink MAVLinkSigning
        The transmit side's signing state (``mav.signing`` of :func:`enable_signing`): its
        key, link id and next timestamp, which advances by one.
    frame : bytes
        One MAVLink 2 frame, header to checksum, its incompatibility flags 1 (the checksum
        covers them).

    Returns
    -------
    bytes
        The frame, the link id, the 6-byte timestamp and the 6-byte signature.
    """
    signed_part = frame + struct.pack("<BQ", signing.link_id, signing.timestamp)[:7]
    signing.timestamp += 1
    return signed_part + frame_signature(signing.secret_key, signed_part)


class SignatureVerifier:
    """Accept only signed MAVLink 2 frames with fresh timestamps; count the rest.

    One verifier serves one receiving socket. It keeps the last accepted timestamp of every
    (system, component, link id) stream it has accepted a frame from; only a frame with a
    good signature creates or moves that state.

    Parameters
    ----------
    key : bytes
        :data:`KEY_BYTES`-byte secret key.
    clock : callable
        Wall-clock time now, seconds since 1970 (``time.time``); tests pass a fixed clock.
    max_ahead_s : float
        A timestamp further ahead of the clock than this is refused (:attr:`Refusal.FUTURE`),
        so that not even a key holder can push a stream into the far future.
    max_behind_s : float
        The first frame of a stream may be this far behind the clock
        (:attr:`Refusal.STALE` beyond), which keeps frames recorded in an earlier session
        with the same key from opening a stream. 60 s is the MAVLink recommendation.
    """

    def __init__(
        self,
        key: bytes,
        clock: Callable[[], float],
        max_ahead_s: float = 60.0,
        max_behind_s: float = 60.0,
    ) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"a signing key is {KEY_BYTES} bytes, not {len(key)}")
        if not (max_ahead_s >= 0.0 and max_behind_s >= 0.0):
            raise ValueError("max_ahead_s and max_behind_s must be >= 0")
        self._key = bytes(key)
        self._clock = clock
        self.max_ahead_s = max_ahead_s
        self.max_behind_s = max_behind_s
        self._last: dict[tuple[int, int, int], int] = {}
        self.counters = SigningCounters()

    def last_timestamp(self, system: int, component: int, link_id: int) -> int | None:
        """The last accepted timestamp of a stream, or None if none was accepted.

        Parameters
        ----------
        system, component : int
            The sender's MAVLink system and component id.
        link_id : int
            The signing link id of the stream.

        Returns
        -------
        int or None
            The timestamp, in 10 us ticks since 2015-01-01 UTC.
        """
        return self._last.get((system, component, link_id))

    def filter_datagram(self, datagram: bytes) -> bytes:
        """The frames of ``datagram`` that pass :meth:`check_frame`, back to back.

        A datagram holds whole frames; from the first byte that does not start one (or a
        frame that runs past the end) the rest is refused as one :attr:`Refusal.MALFORMED`.

        Parameters
        ----------
        datagram : bytes
            One UDP datagram, as received.

        Returns
        -------
        bytes
            The accepted frames, unchanged and in order, ready for the parser (empty if
            none).
        """
        accepted = []
        offset, end = 0, len(datagram)
        while offset < end:
            length = frame_length(datagram, offset)
            if length is None or offset + length > end:
                self.counters.malformed += 1
                break
            frame = datagram[offset : offset + length]
            if self.check_frame(frame) is None:
                accepted.append(frame)
            offset += length
        return b"".join(accepted)

    def check_frame(self, frame: bytes) -> Refusal | None:
        """Check one whole frame and count the verdict.

        Can also be given a parsed message's ``get_msgbuf()`` when a link parses first.

        Parameters
        ----------
        frame : bytes
            Exactly one MAVLink frame.

        Returns
        -------
        Refusal or None
            None if accepted (its timestamp becomes the stream's last), else the reason.
        """
        refusal = self._verdict(bytes(frame))
        if refusal is None:
            self.counters.accepted += 1
        else:
            name = refusal.value
            setattr(self.counters, name, getattr(self.counters, name) + 1)
        return refusal

    def _verdict(self, frame: bytes) -> Refusal | None:
        length = frame_length(frame)
        if length is None or length != len(frame):
            return Refusal.MALFORMED
        if frame[0] == _MAGIC_V1:
            return Refusal.MAVLINK1
        if not frame[2] & _IFLAG_SIGNED:
            return Refusal.UNSIGNED
        expected = frame_signature(self._key, frame[:-_SIGNATURE_BYTES])
        if not hmac.compare_digest(expected, frame[-_SIGNATURE_BYTES:]):
            return Refusal.BAD_SIGNATURE
        # Only now, with the signature verified, may the frame's timestamp be trusted.
        link_id = frame[-_SIGNATURE_BLOCK]
        timestamp = int.from_bytes(frame[-_SIGNATURE_BLOCK + 1 : -_SIGNATURE_BYTES], "little")
        now = signing_timestamp(self._clock())
        if timestamp > now + int(self.max_ahead_s * TICKS_PER_S):
            return Refusal.FUTURE
        stream = (frame[5], frame[6], link_id)
        last = self._last.get(stream)
        if last is None:
            if timestamp < now - int(self.max_behind_s * TICKS_PER_S):
                return Refusal.STALE
        elif timestamp <= last:
            return Refusal.REPLAYED
        self._last[stream] = timestamp
        return None
