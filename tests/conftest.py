"""Shared fixtures: small, fast cases and one result directory per test session."""

from __future__ import annotations

import os

import pytest

from hipdyn.gait import iso14242_1
from hipdyn.params import Case

# pytest-xdist's workers already keep every core busy: a run's force tables and solve
# chains on threads beside them only contend (the suite took 21 % more CPU).  The tests
# of the threaded paths set HIPDYN_THREADS themselves.
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("HIPDYN_THREADS", "1")


@pytest.fixture(scope="session")
def iso_gait():
    return iso14242_1()


@pytest.fixture(scope="session")
def small_case() -> Case:
    """Founding case, frictionless, coarse wear mesh, two fixed geometry updates (fast).

    The Hertz-patch mode: the result-directory tests count its updates; the solved
    mode (the default) has its own runs in tests/test_running_in.py and test_worn_table.py.
    """
    return Case().replace(friction={"law": "none"},
                          wear={"mesh_level": 5, "horizon_Mc": 0.5, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})


@pytest.fixture(scope="session")
def small_result_dir(tmp_path_factory, small_case, iso_gait):
    """A complete result directory of ``small_case`` (wear fields, time series, summary)."""
    from hipdyn.runner import run_case

    out = tmp_path_factory.mktemp("result") / "small"
    run_case(small_case, iso_gait, out)
    return out


#: a test not marked slow that takes longer than this is listed at the end of the run
UNMARKED_SLOW_S = 5.0
_unmarked_slow: list[tuple[str, float]] = []


def pytest_runtest_logreport(report):
    """Collect tests over :data:`UNMARKED_SLOW_S` that the fast lane would still run."""
    if report.when == "call" and report.duration > UNMARKED_SLOW_S \
            and "slow" not in report.keywords:
        _unmarked_slow.append((report.nodeid, report.duration))


def pytest_terminal_summary(terminalreporter):
    """Name them, so that ``pytest -m "not slow"`` stays the quick inner loop."""
    if _unmarked_slow:
        terminalreporter.write_sep("-", f"tests over {UNMARKED_SLOW_S:g} s without "
                                        "@pytest.mark.slow (docs/development.md)")
        for nodeid, seconds in sorted(_unmarked_slow, key=lambda x: -x[1]):
            terminalreporter.write_line(f"{seconds:6.1f}s {nodeid}")
