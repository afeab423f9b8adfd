"""A missing or broken optional package is one line naming its extra, never a traceback."""

import re
import subprocess
import sys
from importlib.metadata import requires
from pathlib import Path

import pytest

from agents.cli import SUBCOMMANDS, main
from agents.extras import EXTRAS, MissingExtraError, require

ROOT = Path(__file__).resolve().parents[2]


def _declared(extra: str) -> set[str]:
    """The distributions the installed simplecar lists directly in ``extra``."""
    names = set()
    for line in requires("simplecar") or []:
        spec, _, marker = line.partition(";")
        if re.search(rf"extra\s*==\s*['\"]{re.escape(extra)}['\"]", marker):
            names.add(re.split(r"[\s\[<>=!~;]", spec.strip(), maxsplit=1)[0].lower())
    return names


@pytest.mark.parametrize("module", sorted(EXTRAS))
def test_each_package_is_in_the_extra_named_for_it(module):
    dist, extra = EXTRAS[module]
    assert dist in _declared(extra), (module, dist, extra, _declared(extra))


@pytest.mark.parametrize("extra", ["render", "train", "video", "experiments"])
def test_each_package_an_extra_lists_is_known_to_the_messages(extra):
    known = {dist for dist, named in EXTRAS.values() if named == extra}
    assert _declared(extra) - {"simplecar"} == known, extra


def test_every_command_need_has_an_extra():
    for name, (_, _, needs) in SUBCOMMANDS.items():
        for module in needs:
            assert module.split(".")[0] in EXTRAS, (name, module)


def test_a_missing_package_names_its_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna now raises, as if absent
    assert main(["report", "--study", "s", "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "simplecar report: error: optuna (the 'experiments' extra) is not installed: "
        "pip install 'simplecar[experiments]'\n"
    )
    with pytest.raises(MissingExtraError, match=r"pygame-ce \(the 'render' extra\)"):
        monkeypatch.setitem(sys.modules, "pygame", None)
        require(("pygame",))


def test_a_broken_package_is_one_line_with_its_error(tmp_path):
    """As arch did on pandas 3: installed, but its import raises. Run as a user would."""
    fake = tmp_path / "optuna"
    fake.mkdir()
    (fake / "__init__.py").write_text(
        "raise TypeError(\"deprecate_kwarg() missing 1 required positional argument: 'x'\")\n"
    )
    done = subprocess.run(
        [sys.executable, "-m", "agents.cli", "report", "--study", "s"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
        env={"PYTHONPATH": f"{tmp_path}:{ROOT}", "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert "optuna (the 'experiments' extra) is installed but fails to import (TypeError: " in (
        done.stderr
    )
    assert "`pip check` names the conflicting versions" in done.stderr


def test_compare_needs_matplotlib_only_for_its_figures(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # the core install, without train
    args = ["compare", "--episodes", "2", "--policy", "controller:tuned"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 2
    assert "matplotlib (the 'train' extra) is not installed" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()  # refused before any work or folder
    assert main([*args, "--no-plots", "--no-gif", "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "b" / "summary.json").is_file()
