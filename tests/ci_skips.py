"""No silent skips under CI: with ``CI=true``, a skipped test or module is a failure.

The test command installs ``.[dev]``, which declares every package the suite imports, so in CI a
skip can only mean a missing or broken install (rliable failing on pandas 3 once hid the report
tests behind ``importorskip``, and the run was green). Outside CI a skip stays a skip, so a
contributor without, say, PostgreSQL still gets a useful run.

The one way to skip under CI is to say so: a reason holding :data:`NOT_IN_CI` names
something the test command deliberately does not install (the ``interop`` extra's sbx, a CleanRL
script), and docs/interop.md lists those recipes as not run by CI.

Registered by ``tests/conftest.py``; ``tests/test_ci_skips.py`` runs a session through it.
"""

from __future__ import annotations

import os

import pytest

NOT_IN_CI = "not in CI:"


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def _why(longrepr: object) -> str:
    if isinstance(longrepr, tuple) and len(longrepr) == 3:  # (file, line, reason)
        return str(longrepr[2])
    return str(longrepr)


def _fail(report: pytest.TestReport | pytest.CollectReport) -> None:
    why = _why(report.longrepr)
    if not in_ci() or NOT_IN_CI in why:
        return
    report.outcome = "failed"
    report.longrepr = (
        f"skipped under CI=true, where the test command's .[dev] install should provide "
        f"everything: {why}"
    )


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    # "call" and "setup" skips (pytest.skip, importorskip, skipif marks); an xfail is no skip
    if report.skipped and not hasattr(report, "wasxfail"):
        _fail(report)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    report = outcome.get_result()
    if report.skipped:  # a module-level importorskip skips the whole file
        _fail(report)
