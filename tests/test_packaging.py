"""Installed, not only checked out: packaged data, light imports, and a wheel that works."""

import subprocess
import sys
from pathlib import Path

import pytest

from agents.evaluation.compare.config import CompareConfig
from agents.policies.gains import CRITICALLY_DAMPED, OSCILLATING, TUNED, UNDERDAMPED
from agents.sb3.config import TrainConfig, sac_her_config
from agents.shipped import shipped_configs
from agents.suite import load_presets

ROOT = Path(__file__).resolve().parents[1]


def test_the_user_facing_presets_equal_the_packaged_ones():
    for packaged in (ROOT / "agents" / "data").glob("controller*.yaml"):  # every task's
        assert (ROOT / "configs" / packaged.name).read_text() == packaged.read_text()
    assert load_presets() == load_presets(ROOT / "configs" / "controller.yaml")
    assert {CRITICALLY_DAMPED, UNDERDAMPED, OSCILLATING, TUNED} <= set(load_presets())


def test_the_configs_that_spell_out_the_codes_are_what_the_declarations_write():
    for name, text in shipped_configs().items():  # env, ppo, compare, sac_her, tqc_her
        assert (ROOT / "configs" / name).read_text() == text, (
            f"configs/{name} is generated: run python -m agents.shipped"
        )
    # and they load back as the configs they were written from
    assert CompareConfig.from_yaml(ROOT / "configs" / "compare.yaml") == CompareConfig()
    assert TrainConfig.from_yaml(ROOT / "configs" / "ppo.yaml") == TrainConfig()
    tqc = TrainConfig.from_yaml(ROOT / "configs" / "tqc_her.yaml")
    assert tqc == sac_her_config().override({"algo": "tqc"})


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
