"""The vehicle's MAVLink dialect: ``f16_tsmc.xml`` generated with pymavlink's mavgen, cached.

``load_dialect()`` returns the generated pymavlink module (Python, MAVLink 2). The code is
generated from ``f16_tsmc.xml`` (which includes the stock ``ardupilotmega.xml`` shipped inside
pymavlink, so everything stock decodes too) the first time it is needed, and kept in a
per-user cache keyed by a hash of the XML files and the pymavlink version. Nothing here uses
the network, and the generated code is never edited by hand.

Cache
-----
``$XDG_CACHE_HOME/f16-tsmc-sitl/mavlink/`` (``~/.cache/...`` without ``XDG_CACHE_HOME``), or, if
that cannot be written, ``<tempdir>/f16-tsmc-sitl-<uid>/mavlink/``. The code is generated in a
private build folder beside the cache file and moved into place with one atomic
``os.replace``, so two processes starting together both end up importing a complete file
(the loser's rename just replaces an identical file). A cache folder owned by another user or
writable by everyone is never imported from.

MAVLink 2 with a generated module (what an endpoint must do)
------------------------------------------------------------
* Framing is fixed by the module, not by the environment. The generated module and the stock
  ``pymavlink.dialects.v20.ardupilotmega`` both have ``WIRE_PROTOCOL_VERSION == "2.0"``, so
  ``msg.pack(mav)`` and ``mav.send(msg)`` write MAVLink 2 frames (first byte ``0xFD``) unless
  ``force_mavlink1=True`` is passed. The parser accepts v1 and v2 frames alike.
* ``MAVLINK20=1`` is *not* needed and is not set anywhere: it only tells ``pymavlink.mavutil``
  which package (``dialects.v10`` or ``dialects.v20``) to import a dialect from by name, and
  mavutil cannot load this generated module anyway. Endpoints therefore do not use
  ``mavutil``; they own a UDP socket and one ``MAVLink`` object per direction::

      mav = load_dialect()                 # autopilot, GCS tools
      # or: from pymavlink.dialects.v20 import ardupilotmega as mav   (the plant)
      tx = mav.MAVLink(None, srcSystem=1, srcComponent=mav.MAV_COMP_ID_AUTOPILOT1,
                       use_native=False)
      frame = msg.pack(tx); tx.seq = (tx.seq + 1) % 256; sock.sendto(frame, peer)
      rx = mav.MAVLink(None, srcSystem=1, srcComponent=mav.MAV_COMP_ID_AUTOPILOT1,
                       use_native=False)
      rx.robust_parsing = True             # bad bytes -> BAD_DATA messages, not MAVError
      for msg in rx.parse_buffer(datagram) or []:
          if msg.get_type() != "BAD_DATA": ...

  ``file=None`` is fine when frames are packed with ``msg.pack(tx)`` (``pack`` does not advance
  ``tx.seq``; ``send`` does, and needs a ``file`` with ``write``). ``use_native`` is accepted
  and ignored by the generated Python of pymavlink 2.4.x. Without ``robust_parsing`` a bad
  prefix or a bad checksum raises ``MAVError``. A frame whose message id the module does not
  know is returned, unchecked (its checksum cannot be verified without ``crc_extra``), as
  ``MAVLink_unknown`` with ``get_type() == "UNKNOWN_<id>"``; drop those.
* Identities: autopilot ``srcSystem=1, srcComponent=MAV_COMP_ID_AUTOPILOT1`` (1); plant (the
  vehicle's simulated hardware, a different component of system 1; its server defaults to
  component 51); ground station ``srcSystem=255, srcComponent=MAV_COMP_ID_MISSIONPLANNER``
  (190), as MAVProxy and QGroundControl do. Ground stations address the vehicle with
  ``target_system=1, target_component=1``.
* The plant, which parses with the stock ``ardupilotmega`` module, and the autopilot, which
  parses with this dialect, interoperate on every stock message: both come from the same
  XML, so message ids, field orders and ``crc_extra`` agree. A message only this dialect has
  (``F16_CONTROLLER_STATUS``, id 52500) comes out of a stock parser as ``UNKNOWN_52500``.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import io
import os
import shutil
import stat
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

import pymavlink
from pymavlink.generator import mavgen, mavparse

DIALECT_NAME = "f16_tsmc"
DIALECT_XML = Path(__file__).with_name(f"{DIALECT_NAME}.xml")
_CACHE_FOLDER = "f16-tsmc-sitl"
_STOCK_ROOT_XML = "ardupilotmega.xml"


class DialectError(RuntimeError):
    """The dialect could not be generated or imported; the message says why."""


def stock_definitions_dir() -> Path:
    """Folder of the stock message definitions that ship inside the installed pymavlink.

    Returns
    -------
    Path
        The folder holding ``ardupilotmega.xml`` and the files it includes
        (``pymavlink/dialects/v20/`` in released wheels, ``message_definitions/v1.0/`` in
        other layouts).

    Raises
    ------
    DialectError
        If the installed pymavlink carries no ``ardupilotmega.xml``.
    """
    package = Path(pymavlink.__file__).resolve().parent
    for folder in (
        package / "dialects" / "v20",
        package / "message_definitions" / "v1.0",
        package.parent / "message_definitions" / "v1.0",
    ):
        if (folder / _STOCK_ROOT_XML).is_file():
            return folder
    raise DialectError(f"no {_STOCK_ROOT_XML} inside the installed pymavlink ({package})")


def definition_files(xml_path: Path = DIALECT_XML, stock_dir: Path | None = None) -> list[Path]:
    """The dialect XML followed by every stock XML it includes, directly or not.

    Parameters
    ----------
    xml_path : Path
        The dialect's XML.
    stock_dir : Path, optional
        Folder the includes are resolved in; default :func:`stock_definitions_dir`.

    Returns
    -------
    list of Path
        ``xml_path`` first, then the included files in breadth-first order, each once.
    """
    stock = stock_definitions_dir() if stock_dir is None else stock_dir
    files = [xml_path]
    index = 0
    while index < len(files):
        for node in ET.parse(files[index]).getroot().iter("include"):
            path = stock / (node.text or "").strip()
            if not path.is_file():
                raise DialectError(f"{files[index].name} includes {path.name}, not in {stock}")
            if path not in files:
                files.append(path)
        index += 1
    return files


def dialect_key(xml_path: Path = DIALECT_XML, stock_dir: Path | None = None) -> str:
    """Cache key: a hash of every definition file and of the pymavlink version.

    Parameters
    ----------
    xml_path : Path
        The dialect's XML.
    stock_dir : Path, optional
        Folder of the stock definitions; default :func:`stock_definitions_dir`.

    Returns
    -------
    str
        16 hex digits; changes when any XML or the generator changes.
    """
    digest = hashlib.sha256(f"pymavlink {pymavlink.__version__}\n".encode())
    for path in definition_files(xml_path, stock_dir):
        digest.update(f"{path.name}\n".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def default_cache_dirs() -> list[Path]:
    """Where the generated code is cached, in order of preference.

    Returns
    -------
    list of Path
        The per-user cache (``$XDG_CACHE_HOME`` or ``~/.cache``), then a per-user folder in
        the system's temporary directory.
    """
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    user_cache = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    user_tag = str(os.getuid()) if hasattr(os, "getuid") else "user"
    temp_cache = Path(tempfile.gettempdir()) / f"{_CACHE_FOLDER}-{user_tag}"
    return [user_cache / _CACHE_FOLDER / "mavlink", temp_cache / "mavlink"]


def generate_dialect(xml_path: Path, stock_dir: Path, output_py: Path) -> None:
    """Run mavgen (Python, MAVLink 2, schema-validated) on ``xml_path``; no caching.

    The XML and the stock files it includes are copied into ``output_py``'s folder first,
    because mavgen resolves includes next to the including file.

    Parameters
    ----------
    xml_path : Path
        The dialect's XML.
    stock_dir : Path
        Folder of the stock definitions.
    output_py : Path
        File to write; its folder must exist and should be private to this build.

    Raises
    ------
    DialectError
        If mavgen rejects the definitions; the message carries mavgen's output.
    """
    build = output_py.parent
    sources = definition_files(xml_path, stock_dir)
    for path in sources:
        shutil.copyfile(path, build / path.name)
    opts = mavgen.Opts(
        str(output_py), wire_protocol=mavparse.PROTOCOL_2_0, language="Python3", validate=True
    )
    log = io.StringIO()
    try:
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            ok = mavgen.mavgen(opts, [str(build / xml_path.name)])
    except SystemExit:
        ok = False
    if not ok or not output_py.is_file():
        raise DialectError(f"mavgen failed on {xml_path.name}:\n{log.getvalue()[-4000:]}")


def _is_safe_folder(folder: Path) -> bool:
    """True if code in ``folder`` can only have been written by us."""
    if not hasattr(os, "getuid"):
        return True
    info = folder.lstat()
    return (
        stat.S_ISDIR(info.st_mode)
        and info.st_uid == os.getuid()
        and not info.st_mode & stat.S_IWOTH
    )


def _ensure_private_folder(folder: Path) -> None:
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    # The parent matters too: whoever may rename entries in it can swap the folder.
    parent_sticky = bool(folder.parent.stat().st_mode & stat.S_ISVTX)
    if not _is_safe_folder(folder) or not (parent_sticky or _is_safe_folder(folder.parent)):
        raise PermissionError(f"{folder} is not private to this user")


def cached_dialect_path(cache_dirs: Sequence[Path] | None = None) -> Path:
    """Path of the generated module, generating it if no cache holds the current version.

    Parameters
    ----------
    cache_dirs : sequence of Path, optional
        Folders to use, in order of preference; a folder that cannot be created, written or
        trusted is skipped. Default :func:`default_cache_dirs`.

    Returns
    -------
    Path
        ``<cache>/f16_tsmc_<key>.py``, complete (written atomically).

    Raises
    ------
    DialectError
        If generation fails, or no folder can be used.
    """
    stock = stock_definitions_dir()
    name = f"{DIALECT_NAME}_{dialect_key(DIALECT_XML, stock)}.py"
    problems = []
    for folder in default_cache_dirs() if cache_dirs is None else cache_dirs:
        target = Path(folder) / name
        try:
            _ensure_private_folder(target.parent)
            if target.is_file():
                return target
            build = Path(tempfile.mkdtemp(prefix=".build-", dir=target.parent))
            try:
                generate_dialect(DIALECT_XML, stock, build / f"{DIALECT_NAME}.py")
                os.replace(build / f"{DIALECT_NAME}.py", target)
            finally:
                shutil.rmtree(build, ignore_errors=True)
            return target
        except OSError as exc:
            problems.append(f"{folder}: {exc}")
    raise DialectError("no usable cache folder for the generated dialect: " + "; ".join(problems))


def import_dialect(path: Path) -> ModuleType:
    """Import a generated dialect module from ``path`` (no caching of its own).

    Parameters
    ----------
    path : Path
        A file written by :func:`cached_dialect_path`.

    Returns
    -------
    ModuleType
        The pymavlink module (``MAVLink`` class, ``MAVLink_*_message`` classes, enums).
    """
    module_name = f"_{path.stem}_mavlink"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise DialectError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if float(module.WIRE_PROTOCOL_VERSION) != 2.0:
        raise DialectError(f"{path} is not a MAVLink 2 module")
    return sys.modules.setdefault(module_name, module)


@functools.cache
def load_dialect() -> ModuleType:
    """The vehicle's generated MAVLink 2 dialect module, memoised like an import.

    Returns
    -------
    ModuleType
        The pymavlink module generated from ``f16_tsmc.xml``: the stock ``ardupilotmega``
        messages plus ``F16_CONTROLLER_STATUS`` (id 52500) and ``MAV_CMD_F16_ATTITUDE_TARGET``
        (52100). ``WIRE_PROTOCOL_VERSION == "2.0"``.

    Raises
    ------
    DialectError
        If the dialect cannot be generated or imported.
    """
    return import_dialect(cached_dialect_path())
