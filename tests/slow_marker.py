"""Keeps the ``slow`` marker honest: the session's summary names every test that took over
:data:`SLOW_S` seconds without it, so ``pytest -m "not slow"`` stays the fast loop.

A note, not a failure: a duration is a measurement on a shared machine, never an assertion.
On a fresh clone the first test of a worker to drive a task also pays numba's compile of
its kernels (cached on disk after that), so a fast test may be named once.
"""

from __future__ import annotations

SLOW_S = 3.0

_unmarked: list[tuple[float, str]] = []


def pytest_runtest_logreport(report):
    if report.when == "call" and report.duration > SLOW_S and "slow" not in report.keywords:
        _unmarked.append((report.duration, report.nodeid))


def pytest_terminal_summary(terminalreporter):
    if _unmarked:
        terminalreporter.section(f"over {SLOW_S:.0f} s without @pytest.mark.slow")
        for seconds, nodeid in sorted(_unmarked, reverse=True):
            terminalreporter.write_line(f"{seconds:6.1f}s {nodeid}")
