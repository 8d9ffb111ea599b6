"""The compiled-kernel cache follows the sources: a changed callee is never served stale."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from simlink.kernel_cache import KEEP, STALE_S, cache_base, configure, prune, source_digest


def _tree(root: Path) -> Path:
    pkg = root / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "kernel.py").write_text("import numba\n\nX = 1\n")
    (pkg / "shell.py").write_text("Y = 1\n")
    (pkg / "table.csv").write_text("1,2\n")
    return pkg


def test_the_digest_follows_the_kernels_sources_and_nothing_else(tmp_path):
    # GIVEN a package with a kernel module, a module without kernels and a data file
    pkg = _tree(tmp_path)
    d0 = source_digest(tmp_path, ["pkg"])
    # WHEN the data file or the module without kernels changes, or the kernel is touched
    (pkg / "table.csv").write_text("1,2,3\n")
    (pkg / "shell.py").write_text("Y = 2  # edited\n")
    kernel = pkg / "sub" / "kernel.py"
    st = kernel.stat()
    os.utime(kernel, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    # THEN the digest does not change
    assert source_digest(tmp_path, ["pkg"]) == d0
    # WHEN the kernel's module is edited, or a kernel module is added
    kernel.write_text("import numba\n\nX = 2\n")
    d1 = source_digest(tmp_path, ["pkg"])
    (pkg / "other_kernel.py").write_text("import numba\n")
    d2 = source_digest(tmp_path, ["pkg"])
    # THEN each gives a new digest
    assert len({d0, d1, d2}) == 3
    # and a missing package counts as empty (the digest of nothing is stable)
    assert source_digest(tmp_path, ["absent"]) == source_digest(tmp_path, [])


def test_the_folder_sits_under_the_users_numba_cache_dir_and_a_child_does_not_nest(tmp_path):
    # GIVEN a user's NUMBA_CACHE_DIR
    _tree(tmp_path)
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "user")}
    # WHEN configured
    folder = configure(tmp_path, ["pkg"], env)
    # THEN the digest folder is inside it, and the environment points numba there
    assert folder == tmp_path / "user" / source_digest(tmp_path, ["pkg"])
    assert folder.is_dir() and env["NUMBA_CACHE_DIR"] == str(folder)
    # AND a child process inheriting that environment uses the same folder
    child = dict(env)
    assert configure(tmp_path, ["pkg"], child) == folder
    assert child["NUMBA_CACHE_DIR"] == str(folder)
    # AND without a user setting it goes under the cache home
    assert cache_base({"XDG_CACHE_HOME": str(tmp_path / "xdg")}) == (
        tmp_path / "xdg" / "f16-tsmc-sitl" / "numba"
    )


def test_old_digest_folders_beyond_the_newest_are_removed_and_the_one_in_use_never(tmp_path):
    # GIVEN the folder in use (old itself) and others of these ages
    base = tmp_path / "numba"
    now = 10 * STALE_S
    ages_s = {"m1": 60.0, "m2": 120.0, "m3": 180.0, "half_day": STALE_S / 2}
    ages_s |= {"two_days": 2 * STALE_S, "three_days": 3 * STALE_S}
    for name, age_s in {**ages_s, "current": 100 * STALE_S}.items():
        (base / name).mkdir(parents=True)
        os.utime(base / name, (now - age_s, now - age_s))
    # WHEN pruned
    removed = prune(base, base / "current", now_s=now)
    # THEN the newest KEEP - 1 others stay, and of the rest those under a day old; the
    # folder in use stays however old
    assert KEEP == 4
    assert sorted(p.name for p in removed) == ["three_days", "two_days"]
    assert sorted(p.name for p in base.iterdir()) == ["current", "half_day", "m1", "m2", "m3"]


_DEMO = """
import sys
sys.path.insert(0, {root!r})
from simlink.kernel_cache import configure
configure(__import__("pathlib").Path({root!r}), ["kc_demo"])
from kc_demo.caller import f
print(f())
"""


def _run(root: Path, home: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",)}
    env.pop("F16_SITL_NUMBA_BASE", None)
    env["XDG_CACHE_HOME"] = str(home)
    out = subprocess.run(
        [sys.executable, "-c", _DEMO.format(root=str(root))],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=True,
    )
    return out.stdout.strip()


def test_a_cached_kernel_runs_its_callees_current_source(tmp_path):
    # GIVEN a cached kernel that calls a cached kernel of another module
    pkg = tmp_path / "src" / "kc_demo"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    callee = pkg / "callee.py"
    callee.write_text("import numba\n\n@numba.njit(cache=True)\ndef g():\n    return 1.0\n")
    (pkg / "caller.py").write_text(
        textwrap.dedent(
            """
            import numba
            from kc_demo.callee import g

            @numba.njit(cache=True)
            def f():
                return g() + 0.5
            """
        )
    )
    home = tmp_path / "cache"
    # WHEN it runs in a fresh process, twice (the second from the cache)
    assert _run(tmp_path / "src", home) == "1.5"
    assert _run(tmp_path / "src", home) == "1.5"
    # AND the callee alone is edited (numba keys the caller's cache on the caller's file:
    # without the digest folder, stock numba 0.68 prints 1.5 here, the stale callee)
    callee.write_text("import numba\n\n@numba.njit(cache=True)\ndef g():\n    return 2.0\n")
    st = callee.stat()
    os.utime(callee, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    # THEN the next process runs the edited callee through the caller
    assert _run(tmp_path / "src", home) == "2.5"
    # AND each source state had its own folder
    assert len(list((home / "f16-tsmc-sitl" / "numba").iterdir())) == 2
