"""Fixtures of the integration tests: plant + flight-computer pairs, always stopped.

The helpers live in ``sitl_helpers`` beside this file (importable by the test modules).
When a test fails, the tails of the standard error of every child still running are
added to its report.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sitl_helpers import ACTIVE, SitlPair, launch_pair  # noqa: E402


@pytest.fixture
def sitl_pair(tmp_path: Path) -> Iterator[Callable[..., SitlPair]]:
    """A factory of plant + flight-computer pairs (see :func:`launch_pair`), stopped at teardown.

    ``start(**kwargs)`` runs in ``tmp_path / "run"`` (``name=`` for another sub-folder).
    """
    pairs: list[SitlPair] = []

    def start(name: str = "run", **kwargs: Any) -> SitlPair:
        pair = launch_pair(tmp_path / name, **kwargs)
        pairs.append(pair)
        return pair

    yield start
    for pair in pairs:
        pair.stop()


@pytest.fixture
def lockstep_pair(sitl_pair: Callable[..., SitlPair]) -> SitlPair:
    """A lockstep pair flying (no --wait-arm) for an hour of simulated time, with a link."""
    return sitl_pair()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    """On failure, add the standard error of every running child to the report."""
    outcome = yield
    report = outcome.get_result()
    if report.failed:
        for pair in list(ACTIVE):
            for title, text in pair.stderr_tails():
                report.sections.append((title, text or "(empty)"))
