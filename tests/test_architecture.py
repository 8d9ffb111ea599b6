"""Architecture rules: cores stay pure; autopilot and plant share only MAVLink."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE_DIRS = {
    "sitl_plant": [
        "aero",
        "atmosphere",
        "engine",
        "actuators",
        "dynamics",
        "sensors",
        "trim",
        "simulation",
    ],
    "autopilot": ["estimation", "control", "flight"],
}
BANNED = {
    "socket",
    "time",
    "pymavlink",
    "logging",
    "random",
    "os",
    "subprocess",
    "threading",
    "asyncio",
    "select",
    "selectors",
}
OTHER = {"sitl_plant": "autopilot", "autopilot": "sitl_plant"}


def modules(package, subdirs=None):
    base = ROOT / package
    dirs = [base / d for d in subdirs] if subdirs else [base]
    for d in dirs:
        yield from sorted(d.rglob("*.py")) if d.is_dir() else []


def imported_names(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


CORE_FILES = [p for pkg, subs in CORE_DIRS.items() for p in modules(pkg, subs)]


@pytest.mark.parametrize("path", CORE_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_cores_import_no_io_clock_or_randomness(path):
    bad = [n for n in imported_names(path) if n.split(".")[0] in BANNED]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"
    text = path.read_text()
    for forbidden in (
        "os.environ",
        "np.random.seed",
        "numpy.random.seed",
        "perf_counter",
        "time.time(",
        "open(",
    ):
        assert forbidden not in text, f"{path.relative_to(ROOT)} uses {forbidden}"


@pytest.mark.parametrize("package", ["sitl_plant", "autopilot"])
def test_autopilot_and_plant_never_import_each_other(package):
    for path in modules(package):
        names = list(imported_names(path))
        assert not [n for n in names if n.split(".")[0] == OTHER[package]], path
        assert not [n for n in names if n.split(".")[0] == "gcs_tools"], path


def test_there_are_core_modules_to_check():
    assert len(CORE_FILES) >= 8


def test_no_code_reads_the_shared_folder():
    for package in ("sitl_plant", "autopilot", "gcs_tools"):
        for path in modules(package):
            assert "../shared" not in path.read_text(), path


#: Process shells gcs_tools must never drive directly: it talks to the processes over
#: MAVLink, and uses only their cores, codecs and config loaders in process.
PROCESS_SHELLS = (
    "autopilot.runtime",
    "autopilot.mavlink.endpoint",
    "autopilot.__main__",
    "sitl_plant.runtime.server",
    "sitl_plant.mavlink.endpoint",
    "sitl_plant.__main__",
)


@pytest.mark.parametrize("path", list(modules("gcs_tools")), ids=lambda p: str(p.relative_to(ROOT)))
def test_gcs_tools_never_imports_a_process_shell(path):
    bad = [n for n in imported_names(path) if n.startswith(PROCESS_SHELLS)]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"
