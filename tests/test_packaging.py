"""Installed, not only checked out: packaged data, light imports, and a wheel that works."""

import subprocess
import sys
from pathlib import Path

import pytest

from agents.evaluation.compare.config import CompareConfig
from agents.policies.gains import CRITICALLY_DAMPED, OSCILLATING, TUNED, UNDERDAMPED
from agents.sb3.config import TrainConfig
from agents.suite import load_presets
from simplecar_env import EnvConfig

ROOT = Path(__file__).resolve().parents[1]


def test_the_user_facing_configs_equal_what_the_code_uses():
    for packaged in (ROOT / "agents" / "data").glob("controller*.yaml"):  # every task's
        assert (ROOT / "configs" / packaged.name).read_text() == packaged.read_text()
    assert load_presets() == load_presets(ROOT / "configs" / "controller.yaml")
    assert {CRITICALLY_DAMPED, UNDERDAMPED, OSCILLATING, TUNED} <= set(load_presets())
    assert EnvConfig.from_yaml(ROOT / "configs" / "env.yaml") == EnvConfig()
    assert CompareConfig.from_yaml(ROOT / "configs" / "compare.yaml") == CompareConfig()
    assert TrainConfig.from_yaml(ROOT / "configs" / "ppo.yaml") == TrainConfig()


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
