"""Architecture rules: cores stay pure; autopilot and plant share only MAVLink and simlink.

``simlink`` is the one narrow package both processes share (endpoint, loop timing, wire
conventions, the strict config reader); it imports none of the three packages, and the
import graph of all four has no cycle.
"""

import ast
import sys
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
PACKAGES = ("simlink", "autopilot", "sitl_plant", "gcs_tools")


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
    for package in PACKAGES:
        for path in modules(package):
            assert "../shared" not in path.read_text(), path


#: Process shells gcs_tools must never drive directly: it talks to the processes over
#: MAVLink, and uses only their cores, codecs and config loaders in process.
PROCESS_SHELLS = (
    "autopilot.runtime",
    "autopilot.__main__",
    "sitl_plant.runtime.server",
    "sitl_plant.__main__",
)


@pytest.mark.parametrize("path", list(modules("gcs_tools")), ids=lambda p: str(p.relative_to(ROOT)))
def test_gcs_tools_never_imports_a_process_shell(path):
    bad = [n for n in imported_names(path) if n.startswith(PROCESS_SHELLS)]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


# ------------------------------------------------------------------ the shared package
SIMLINK_FILES = list(modules("simlink"))
#: What simlink may import besides the standard library: numpy (types only), nothing else.
SIMLINK_THIRD_PARTY = {"numpy"}
#: The simlink modules that compile: the MAVLink pack and parse of the frame's messages on
#: byte arrays (both processes' frame steps speak MAVLink through it: headers, checksums,
#: field layouts, no physics), the borrowed views both frame steps read their records
#: through (no arithmetic), and the wire conventions both frame steps compute with (the
#: geodesy of positions on the wire); numba and nothing else more.
SIMLINK_COMPILED = {
    "frame_codec.py": {"numba"},
    "borrowed.py": {"numba"},
    "wire.py": {"numba"},
}


def test_simlink_exists_with_its_four_concerns():
    names = {p.stem for p in SIMLINK_FILES}
    assert {"endpoint", "timing", "wire", "config"} <= names


@pytest.mark.parametrize("path", SIMLINK_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_simlink_imports_none_of_the_three_packages_and_no_physics(path):
    names = [n.split(".")[0] for n in imported_names(path)]
    bad = [n for n in names if n in ("autopilot", "sitl_plant", "gcs_tools")]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad}"
    # no cores, no numerics libraries: only the standard library, numpy, itself
    allowed = SIMLINK_THIRD_PARTY | SIMLINK_COMPILED.get(path.name, set())
    other = {n for n in names if n not in sys.stdlib_module_names and n not in allowed}
    assert other <= {"simlink"}, f"{path.relative_to(ROOT)} imports {other}"
    text = path.read_text()
    # kernel_cache names numba's cache folder (both processes' kernels must cache by their
    # sources) but imports it no more than any other simlink module (checked above)
    compiled = () if path.name in ("kernel_cache.py", *SIMLINK_COMPILED) else ("numba",)
    for physics in (*compiled, "scipy", "np.linalg", "np.sin", "np.cos"):
        assert physics not in text, f"{path.relative_to(ROOT)} uses {physics}"


def _definitions(kind, name):
    """(file, line) of every ``class name`` / ``def name`` at module level of the packages."""
    found = []
    for package in PACKAGES:
        for path in modules(package):
            tree = ast.parse(path.read_text(), filename=str(path))
            for node in tree.body:
                if isinstance(node, kind) and node.name == name:
                    found.append(str(path.relative_to(ROOT)))
    return found


@pytest.mark.parametrize(
    ("kind", "name", "home"),
    [
        (ast.ClassDef, "ConfigError", "simlink/config.py"),
        (ast.ClassDef, "MavlinkEndpoint", "simlink/endpoint.py"),
        (ast.ClassDef, "LinkCounters", "simlink/endpoint.py"),
        (ast.ClassDef, "LoopTiming", "simlink/timing.py"),
        (ast.ClassDef, "GeoOrigin", "simlink/wire.py"),
        (ast.FunctionDef, "earth_radii_m", "simlink/wire.py"),
        (ast.FunctionDef, "clip_int", "simlink/wire.py"),
        (ast.FunctionDef, "apply_overrides", "simlink/config.py"),
        (ast.FunctionDef, "parse_overrides", "simlink/config.py"),
        (ast.FunctionDef, "default_config_path", "simlink/config.py"),
        (ast.FunctionDef, "show_value", "simlink/config.py"),
    ],
)
def test_what_both_sides_share_is_defined_once_in_simlink(kind, name, home):
    assert _definitions(kind, name) == [home]


@pytest.mark.parametrize(
    "constant", ["6378137", "6.69437999014e-3", "9.80665", "273.15", "THROTTLE_CHANNEL ="]
)
def test_wire_constants_are_written_only_in_simlink(constant):
    # In the codecs; the onboard and plant models keep their own physics (they cross-check).
    for package in ("autopilot", "sitl_plant"):
        for path in modules(package, ["mavlink"]):
            code = [
                line
                for line in path.read_text().splitlines()
                if not line.lstrip().startswith("#") and constant in line
            ]
            assert not code, f"{path.relative_to(ROOT)} writes {constant}: {code}"


def test_no_config_reader_is_private_to_another_module():
    # The circle sitl_plant.config <-> sensor_config imported a private reader across.
    for package in PACKAGES:
        for path in modules(package):
            tree = ast.parse(path.read_text(), filename=str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.ImportFrom) and node.module:
                    private = [a.name for a in node.names if a.name.startswith("_")]
                    assert not private, f"{path.relative_to(ROOT)} imports {private}"


# ------------------------------------------------------------------ the import graph
def _module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph():
    """Module -> the modules of the four packages it imports (anywhere in the file)."""
    files = {_module_name(p): p for pkg in PACKAGES for p in modules(pkg)}
    graph = {}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        edges = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = name.split(".")
                    anchor = anchor if is_package else anchor[:-1]
                    anchor = anchor[: len(anchor) - (node.level - 1)]
                    base = ".".join(anchor + ([base] if base else []))
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.append(sub if sub in files else base)
            edges |= {t for t in targets if t in files and t != name}
        graph[name] = edges
    return graph


def _cycles(graph):
    """Every strongly connected component of more than one module (Tarjan), sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(tuple(sorted(component)))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_the_cycle_finder_finds_a_planted_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(graph) == [("a", "b", "c")]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_the_import_graph_sees_relative_and_lazy_imports():
    graph = _import_graph()
    assert "simlink.config" in graph["sitl_plant.config"]
    assert "autopilot.mavlink.codec.wire" in graph["autopilot.mavlink.codec.plant_link"]


def test_the_import_graph_of_the_four_packages_has_no_cycle():
    cycles = _cycles(_import_graph())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


# --- Compiled kernels take named records, not long positional lists --------------------
MAX_KERNEL_PARAMETERS = 8  #: more than this and the kernel takes a record (or NamedTuple)
MAX_RETURNED_TUPLE = 4  #: a bare tuple longer than this is a NamedTuple instead
COMPILERS = {"njit", "jit", "vectorize", "guvectorize"}


def _compiled(fn):
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in COMPILERS:
            return True
    return False


def _kernel_faults(source, name="<source>"):
    """(where, what) of every compiled function breaking the two limits."""
    faults = []
    for fn in ast.walk(ast.parse(source)):
        if not (isinstance(fn, ast.FunctionDef) and _compiled(fn)):
            continue
        where = f"{name}:{fn.lineno} {fn.name}"
        n = len(fn.args.posonlyargs) + len(fn.args.args) + len(fn.args.kwonlyargs)
        if n > MAX_KERNEL_PARAMETERS:
            faults.append((where, f"{n} parameters"))
        for r in ast.walk(fn):
            if isinstance(r, ast.Return) and isinstance(r.value, ast.Tuple):
                if len(r.value.elts) > MAX_RETURNED_TUPLE:
                    faults.append((where, f"returns a {len(r.value.elts)}-tuple"))
    return faults


def test_the_kernel_rule_finds_planted_faults():
    planted = (
        "import numba\n"
        "@numba.njit(cache=True)\n"
        "def wide(a, b, c, d, e, f, g, h, i):\n    return a, b, c, d, e\n"
        "@numba.njit\n"
        "def fine(a, b):\n    return a, b\n"
        "def python(a, b, c, d, e, f, g, h, i):\n    return a, b, c, d, e\n"
    )
    assert _kernel_faults(planted) == [
        ("<source>:3 wide", "9 parameters"),
        ("<source>:3 wide", "returns a 5-tuple"),
    ]


def test_no_compiled_function_takes_a_long_argument_list_or_returns_a_long_tuple():
    faults = [
        f"{where}: {what}"
        for pkg in PACKAGES
        for path in modules(pkg)
        for where, what in _kernel_faults(path.read_text(), str(path.relative_to(ROOT)))
    ]
    assert not faults, "\n".join(faults)


def test_there_are_compiled_functions_to_check():
    n = sum(
        1
        for pkg in PACKAGES
        for path in modules(pkg)
        for fn in ast.walk(ast.parse(path.read_text()))
        if isinstance(fn, ast.FunctionDef) and _compiled(fn)
    )
    assert n > 100


def test_no_argument_count_or_complexity_check_is_suppressed():
    suppressed = [
        f"{path.relative_to(ROOT)}:{i}"
        for pkg in PACKAGES
        for path in modules(pkg)
        for i, line in enumerate(path.read_text().splitlines(), 1)
        if "noqa: PLR09" in line
    ]
    assert not suppressed, suppressed
