"""Where both processes keep their compiled kernels: a cache that matches the source exactly.

numba's ``cache=True`` keys a kernel's cached machine code on the source file that defines
it, not on the files of the kernels it calls. A kernel that calls a kernel of another module
(the plant's RK4 calling the aerodynamics, the compiled loops calling both processes' steps)
keeps running the old callee after that callee's source changed, without a word: a
development tree, or an editable install after a pull, can fly numbers no source gives.

So each package of the project, when imported, points numba at a cache folder named by a
digest of the sources of every module of the four packages that uses numba (path and
bytes): any edit to any kernel's module gives a new, empty folder, and every kernel is
compiled afresh once; edits elsewhere (shells, reports, tests) keep the folder. The
folder is ``$NUMBA_CACHE_DIR/<digest>`` if the user set ``NUMBA_CACHE_DIR``, else
``~/.cache/f16-tsmc-sitl/numba/<digest>`` (``$XDG_CACHE_HOME`` if set); folders of other
digests older than a day, beyond the newest few, are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from collections.abc import Iterable, MutableMapping
from pathlib import Path

#: the project's packages whose sources make the digest
PACKAGES = ("autopilot", "sitl_plant", "gcs_tools", "simlink")
#: what the cache folder is called under the user's cache home
CACHE_NAME = Path("f16-tsmc-sitl") / "numba"
KEEP = 4  #: digest folders always kept, newest first
STALE_S = 86400.0  #: a digest folder older than this (and not among the kept) is removed, s
_BASE_VAR = "F16_SITL_NUMBA_BASE"  #: the user's own NUMBA_CACHE_DIR, remembered for children
_configured: dict[tuple[Path, tuple[str, ...]], Path] = {}  #: this process's, by (root, packages)


def source_digest(root: Path, packages: Iterable[str] = PACKAGES) -> str:
    """A digest of the compiled kernels' sources: every ``.py`` file that uses numba.

    Parameters
    ----------
    root : Path
        The folder that holds the packages (the repository or ``site-packages``).
    packages : iterable of str
        Package folder names under ``root``; a missing one counts as empty.

    Returns
    -------
    str
        16 hex digits of the SHA-256 of each such file's path and bytes: an edit to a
        kernel's module, or a kernel module added or removed, changes it; an edit to a
        module without kernels (a shell, a report) or a touch does not.
    """
    h = hashlib.sha256()
    for name in packages:
        top = root / name
        if not top.is_dir():
            continue
        for path in sorted(top.rglob("*.py")):
            data = path.read_bytes()
            if b"numba" in data:
                h.update(path.relative_to(root).as_posix().encode() + b"\0")
                h.update(hashlib.sha256(data).digest())
    return h.hexdigest()[:16]


def cache_base(environ: MutableMapping[str, str]) -> Path:
    """The folder the digest folders go in (see the module docstring).

    Parameters
    ----------
    environ : mapping
        The process environment.

    Returns
    -------
    Path
        The user's ``NUMBA_CACHE_DIR`` (as it was before :func:`configure`), or the
        project's folder under ``$XDG_CACHE_HOME`` or ``~/.cache``.
    """
    if environ.get(_BASE_VAR):
        return Path(environ[_BASE_VAR])
    if environ.get("NUMBA_CACHE_DIR"):
        return Path(environ["NUMBA_CACHE_DIR"])
    home = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(home) / CACHE_NAME


def prune(base: Path, keep: Path, now_s: float | None = None) -> list[Path]:
    """Remove digest folders of ``base`` other than ``keep`` that are old and not recent.

    Parameters
    ----------
    base : Path
        The folder of the digest folders.
    keep : Path
        The folder in use (never removed).
    now_s : float, optional
        The time to judge ages at (default: now), s since the epoch.

    Returns
    -------
    list of Path
        The folders removed.
    """
    now_s = time.time() if now_s is None else now_s
    try:
        folders = [p for p in base.iterdir() if p.is_dir() and p != keep]
    except OSError:
        return []
    folders.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    removed = []
    for old in folders[KEEP - 1 :]:
        if now_s - old.stat().st_mtime > STALE_S:
            shutil.rmtree(old, ignore_errors=True)
            removed.append(old)
    return removed


def configure(
    root: Path | None = None,
    packages: Iterable[str] = PACKAGES,
    environ: MutableMapping[str, str] | None = None,
) -> Path:
    """Point numba's kernel cache at the folder of the current sources (idempotent).

    Sets ``NUMBA_CACHE_DIR`` (inherited by child processes) and, if numba is already
    imported, ``numba.config.CACHE_DIR``; kernels decorated after this call cache there.

    Parameters
    ----------
    root : Path, optional
        The folder holding the packages (default: this package's parent folder).
    packages : iterable of str
        The packages whose sources make the digest.
    environ : mapping, optional
        The environment to read and set (default: ``os.environ``).

    Returns
    -------
    Path
        The cache folder in use.
    """
    env = os.environ if environ is None else environ
    top = Path(__file__).resolve().parent.parent if root is None else root
    key = (top, tuple(packages))
    if environ is None and key in _configured:  # each package's import asks once
        return _configured[key]
    base = cache_base(env)
    folder = base / source_digest(top, key[1])
    if env.get("NUMBA_CACHE_DIR") != str(folder):
        env.setdefault(_BASE_VAR, str(base))
        env["NUMBA_CACHE_DIR"] = str(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            prune(base, folder)
        except OSError:
            pass  # a read-only home: numba then falls back to no caching, and says so
    numba = sys.modules.get("numba")
    if environ is None:
        _configured[key] = folder
        if numba is not None:
            numba.config.CACHE_DIR = str(folder)
    return folder
