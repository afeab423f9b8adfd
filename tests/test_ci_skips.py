"""The CI hook: under ``CI=true`` a skip fails, unless it says it is not for CI."""

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

CASES = """
import sys
import pytest

def test_runs():
    assert True

def test_a_missing_dev_package():
    sys.modules["skrl"] = None  # as if .[dev]'s skrl were not installed
    pytest.importorskip("skrl")

def test_a_plain_skip():
    pytest.skip("PostgreSQL is not on PATH")

@pytest.mark.skipif(True, reason="a platform skip")
def test_a_skipif():
    pass

def test_declared():
    pytest.skip("not in CI: sbx (the interop extra) is not installed")

@pytest.mark.xfail(reason="expected")
def test_an_xfail():
    assert False
"""

MODULE_SKIP = """
import sys
import pytest
sys.modules["rliable"] = None
pytest.importorskip("rliable")

def test_never_collected():
    pass
"""


@pytest.mark.parametrize("ci", ["true", "1", None])
def test_skips_fail_under_ci_and_stay_skips_outside(pytester, monkeypatch, ci):
    if ci is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", ci)
    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).parent))  # where ci_skips.py is
    pytester.makepyfile(test_cases=CASES, test_module_skip=MODULE_SKIP)
    result = pytester.runpytest_subprocess(
        "-p", "ci_skips", "-p", "no:cacheprovider", "--continue-on-collection-errors"
    )
    outcomes = result.parseoutcomes()
    if ci:
        # the importorskip and the plain skip fail; the skipif (at setup) and the skipped
        # module (at collection) are errors
        assert outcomes.get("failed") == 2 and outcomes.get("errors") == 2
        assert outcomes.get("passed") == 1 and outcomes.get("skipped") == 1
        result.stdout.fnmatch_lines(["*skipped under CI=true*could not import 'skrl'*"])
    else:
        assert outcomes.get("skipped") == 5 and outcomes.get("passed") == 1
        assert "failed" not in outcomes
    assert outcomes.get("xfailed") == 1  # an expected failure is no skip


def test_the_suite_runs_with_the_hook(request):
    """The conftest registers the hook for this very session (not only ``-p ci_skips``)."""
    import ci_skips

    hooks = {
        name: {impl.function for impl in getattr(request.config.hook, name).get_hookimpls()}
        for name in ("pytest_runtest_makereport", "pytest_make_collect_report")
    }
    assert ci_skips.pytest_runtest_makereport in hooks["pytest_runtest_makereport"]
    assert ci_skips.pytest_make_collect_report in hooks["pytest_make_collect_report"]
