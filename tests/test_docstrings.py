"""Every public function of the cores and of simlink documents every parameter (STYLE §7).

Each module is parsed with ``ast`` (nothing is imported). A public module-level function, or
a public method of a public class, that takes at least one parameter besides ``self``/``cls``
needs a numpydoc docstring whose ``Parameters`` section names every parameter (``x, y : float``
documents two at once), each with a type after `` : `` and an indented description; a
parameter documented but absent from the signature is an error too. A function that returns
something (its annotation is not ``None``) needs a ``Returns`` or ``Yields`` section.

Ruff's D417 checks the names only where a ``Parameters`` section already exists; this test
also catches a function with no section at all. Units cannot be checked by a parser: the
description of a physical quantity whose name carries no unit suffix states it by hand.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED_DIRS = (
    "sitl_plant/aero",
    "sitl_plant/engine",
    "sitl_plant/atmosphere",
    "sitl_plant/actuators",
    "sitl_plant/dynamics",
    "sitl_plant/sensors",
    "sitl_plant/trim",
    "sitl_plant/simulation",
    "autopilot/estimation",
    "autopilot/control",
    "autopilot/flight",
    "simlink",
)
# TEMPORARY allow-list: these files were being rewritten elsewhere while the docstrings
# were added, so their failures are reported as xfail instead of failing. Empty this set
# once that work is merged (and document whatever the test then reports).
PENDING: set[str] = set()

SECTION_RULE = re.compile(r"^-{3,}\s*$")
PARAMETER_SECTIONS = ("Parameters", "Other Parameters")
RETURN_SECTIONS = ("Returns", "Yields")
NO_RETURN = {"None", "NoReturn", "Never"}
SKIPPED_DECORATORS = {"overload", "property", "setter", "deleter", "cached_property"}


def checked_files():
    for d in CHECKED_DIRS:
        yield from sorted((ROOT / d).rglob("*.py"))


def sections(doc):
    """Split a docstring into ``{title: [lines]}`` at numpydoc section headers."""
    lines = doc.splitlines()
    found, title = {}, None
    for i, line in enumerate(lines):
        underlined = i + 1 < len(lines) and SECTION_RULE.match(lines[i + 1].strip())
        if underlined and line.strip() and not line.startswith(" "):
            title = line.strip()
            found[title] = []
        elif title is not None and not SECTION_RULE.match(line.strip()):
            found[title].append(line)
    return found


def documented_parameters(lines):
    """Yield ``(name, type, description)`` for each entry of a Parameters section."""
    entry = None
    for line in lines:
        if line.strip() and not line.startswith(" "):
            if entry is not None:
                yield entry
            names, _, kind = line.partition(" : ")
            entry = ([n.strip() for n in names.split(",")], kind.strip(), [])
        elif entry is not None and line.strip():
            entry[2].append(line.strip())
    if entry is not None:
        yield entry


def parameter_names(fn, is_method):
    args = fn.args
    positional = [a.arg for a in args.posonlyargs + args.args]
    if is_method and positional and not is_static(fn):
        positional = positional[1:]
    names = positional + [a.arg for a in args.kwonlyargs]
    if args.vararg:
        names.append("*" + args.vararg.arg)
    if args.kwarg:
        names.append("**" + args.kwarg.arg)
    return names


def decorator_names(fn):
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if isinstance(target, ast.Attribute):
            yield target.attr
        elif isinstance(target, ast.Name):
            yield target.id


def is_static(fn):
    return "staticmethod" in set(decorator_names(fn))


def returns_value(fn):
    if fn.returns is not None:
        return ast.unparse(fn.returns) not in NO_RETURN
    own = [n for n in ast.walk(fn) if isinstance(n, ast.Return | ast.Yield | ast.YieldFrom)]
    return any(not isinstance(n, ast.Return) or n.value is not None for n in own)


def public_functions(tree):
    """Yield ``(qualified name, node, is_method)`` for every public function in scope."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            if not node.name.startswith("_"):
                yield node.name, node, False
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
                    if not item.name.startswith("_"):
                        yield f"{node.name}.{item.name}", item, True


def docstring_failures(path, root=ROOT):
    rel = path.relative_to(root).as_posix()
    tree = ast.parse(path.read_text(), filename=rel)
    for name, fn, is_method in public_functions(tree):
        if SKIPPED_DECORATORS & set(decorator_names(fn)):
            continue
        params = parameter_names(fn, is_method)
        if not params:
            continue
        where = f"{rel}:{fn.lineno} {name}"
        doc = ast.get_docstring(fn)
        if not doc:
            yield f"{where}: no docstring"
            continue
        found = sections(doc)
        entries = [e for t in PARAMETER_SECTIONS for e in documented_parameters(found.get(t, []))]
        if not entries:
            yield f"{where}: no Parameters section"
        documented = set()
        for names, kind, description in entries:
            for p in names:
                documented.add(p)
                if p not in params:
                    yield f"{where}: documents parameter '{p}' that is not in the signature"
                if not kind:
                    yield f"{where}: parameter '{p}' has no type"
                if not description:
                    yield f"{where}: parameter '{p}' has no description"
        for p in params:
            if p not in documented:
                yield f"{where}: parameter '{p}' not documented"
        if returns_value(fn) and not any(t in found for t in RETURN_SECTIONS):
            yield f"{where}: no Returns section"


FILES = list(checked_files())


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_parameter_is_documented(path):
    # GIVEN a core or simlink module, WHEN its public functions are parsed
    rel = path.relative_to(ROOT).as_posix()
    failures = list(docstring_failures(path))
    # THEN each documents every parameter (a PENDING file's failures are only reported)
    if rel in PENDING and failures:
        pytest.xfail(f"{len(failures)} docstring failures pending:\n" + "\n".join(failures))
    assert not failures, "\n" + "\n".join(failures)


def test_the_checked_set_is_not_empty_and_pending_files_exist():
    # GIVEN the checked folders WHEN listed THEN they hold modules and every PENDING file
    rel = {p.relative_to(ROOT).as_posix() for p in FILES}
    assert len(rel) > 50
    assert PENDING <= rel, f"PENDING names missing files: {sorted(PENDING - rel)}"


def test_the_checker_reports_a_missing_section_a_missing_name_and_a_missing_return(tmp_path):
    # GIVEN a module with one function lacking its section and one with a gap in its doc
    probe = tmp_path / "probe.py"
    source = '''
def bare(x_m: float) -> float:
    """Do a thing."""
    return x_m


def partial(a_m: float, b_m: float, *, c: int = 0) -> float:
    """Do a thing.

    Parameters
    ----------
    a_m, b_m : float
        Lengths, m.
    d : int
        Stale.
    """
    return a_m


class Thing:
    def method(self, v_m_s) -> None:
        """Do a thing.

        Parameters
        ----------
        v_m_s
            Speed, m/s.
        """

    def _hidden(self, x) -> int:
        return x


def documented(q: float) -> None:
    """Do a thing.

    Parameters
    ----------
    q : float
        Dynamic pressure, Pa.
    """
'''
    probe.write_text(source)
    # WHEN it is checked
    failures = list(docstring_failures(probe, root=tmp_path))
    # THEN exactly the gaps are reported, in the path:line function: message format
    assert failures == [
        "probe.py:2 bare: no Parameters section",
        "probe.py:2 bare: parameter 'x_m' not documented",
        "probe.py:2 bare: no Returns section",
        "probe.py:7 partial: documents parameter 'd' that is not in the signature",
        "probe.py:7 partial: parameter 'c' not documented",
        "probe.py:7 partial: no Returns section",
        "probe.py:21 Thing.method: parameter 'v_m_s' has no type",
    ]
