"""Installed, not only checked out: packaged data, light imports, and a wheel that works."""

import subprocess
import sys
from pathlib import Path

import pytest

from agents.configs import SHIPPED
from agents.evaluation.compare.config import CompareConfig
from agents.policies.gains import CRITICALLY_DAMPED, OSCILLATING, TUNED, UNDERDAMPED
from agents.sb3.config import TrainConfig, sac_her_config
from agents.shipped import copy_user_configs, shipped_configs, write_shipped_configs
from agents.suite import load_presets

ROOT = Path(__file__).resolve().parents[1]


def test_configs_is_a_copy_of_the_packaged_configs_and_holds_every_one():
    """agents/data/ is the source (a wheel has it); configs/ the clone's user copies."""
    data, user = ROOT / "agents" / "data", ROOT / "configs"
    packaged = {p.relative_to(data).as_posix() for p in data.rglob("*.y*ml")}
    copies = {p.relative_to(user).as_posix() for p in user.rglob("*.y*ml")}
    assert packaged == copies == {entry.file for entry in SHIPPED.values()}, (
        "configs/ is written from agents/data/: run python -m agents.shipped"
    )
    for name in sorted(packaged):
        assert (user / name).read_text() == (data / name).read_text(), (
            f"configs/{name} is a copy of agents/data/{name}: run python -m agents.shipped"
        )
    assert load_presets() == load_presets(user / "controller.yaml")
    assert {CRITICALLY_DAMPED, UNDERDAMPED, OSCILLATING, TUNED} <= set(load_presets())


def test_the_configs_that_spell_out_the_codes_are_what_the_declarations_write():
    data = ROOT / "agents" / "data"
    # env, ppo, compare, sac_her, tqc_her, and rl_zoo/*.yml from the train configs
    for name, text in shipped_configs().items():
        assert (data / name).read_text() == text, (
            f"agents/data/{name} is generated: run python -m agents.shipped"
        )
    # and they load back as the configs they were written from
    assert CompareConfig.from_yaml(data / "compare.yaml") == CompareConfig()
    assert TrainConfig.from_yaml(data / "ppo.yaml") == TrainConfig()
    tqc = TrainConfig.from_yaml(data / "tqc_her.yaml")
    assert tqc == sac_her_config().override({"algo": "tqc"})


def test_the_writer_regenerates_the_source_and_copies_it(tmp_path):
    written = write_shipped_configs(tmp_path / "data")
    names = [p.relative_to(tmp_path / "data").as_posix() for p in written]
    assert sorted(names) == sorted(shipped_configs())  # rl-zoo's entries among them
    copies = copy_user_configs(tmp_path / "configs")  # from the package's agents/data/
    assert len(copies) == len(SHIPPED) and (tmp_path / "configs" / "rl_zoo" / "sac.yml").is_file()
    for path in copies:
        rel = path.relative_to(tmp_path / "configs")
        assert path.read_text() == (ROOT / "agents" / "data" / rel).read_text()


@pytest.mark.parametrize(
    "module",
    [
        "agents.policies.law",
        "agents.suite",
        "agents.evaluate",
        "agents.evaluation.specs",
        "agents.evaluation.response",
        "agents.evaluation.compare",
    ],
)
def test_the_controller_and_the_evaluator_import_no_torch(module):
    code = (
        f"import sys, {module}; print('torch' in sys.modules, 'stable_baselines3' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.split() == ["False", "False"]


def test_the_package_reports_the_version_pyproject_declares():
    import tomllib

    import simplecar_env

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert simplecar_env.__version__ == declared
