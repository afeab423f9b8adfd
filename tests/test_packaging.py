"""Installed, not only checked out: packaged data, light imports, and a wheel that works."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agents.compare.config import CompareConfig
from agents.controller import CRITICALLY_DAMPED, OSCILLATING, TUNED, UNDERDAMPED, load_presets
from agents.ppo.config import TrainConfig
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
    ["agents.controller", "agents.evaluate", "agents.specs", "agents.response", "agents.compare"],
)
def test_the_controller_and_the_evaluator_import_no_torch(module):
    code = (
        f"import sys, {module}; print('torch' in sys.modules, 'stable_baselines3' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.split() == ["False", "False"]


@pytest.mark.slow
def test_a_wheel_installed_outside_the_checkout_runs_compare_response_and_benchmark(tmp_path):
    src = tmp_path / "src"  # a clean copy: no build/ or egg-info of the checkout leaks in
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("simplecar_env", "agents"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    wheels, target, work = tmp_path / "wheels", tmp_path / "site", tmp_path / "work"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", wheels, src],
        check=True,
        timeout=300,
    )
    (wheel,) = wheels.glob("simplecar-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--target", target, wheel], check=True)
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target), "SDL_VIDEODRIVER": "dummy"}
    where = subprocess.run(
        [sys.executable, "-c", "import agents, simplecar_env; print(agents.__file__)"],
        cwd=work, env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert where.stdout.strip().startswith(str(target))  # the wheel, not the checkout
    simplecar = [sys.executable, str(target / "bin" / "simplecar")]
    compare = subprocess.run(
        [*simplecar, "compare", "--episodes", "20", "--out", "results"],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert compare.returncode == 0, compare.stderr[-3000:]
    assert "PPO" in compare.stdout and "tuned" in compare.stdout
    assert (work / "results" / "summary.json").is_file()
    response = subprocess.run(
        [*simplecar, "response", "--out", "step.png"],
        cwd=work, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert response.returncode == 0, response.stderr[-3000:]
    assert (work / "step.png").stat().st_size > 10_000
    # Every task's presets and shipped model came with the wheel.
    bench = subprocess.run(
        [*simplecar, "benchmark", "--episodes", "10", "--no-plots", "--out", "bench"],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert bench.returncode == 0, bench.stderr[-3000:]
    table = (work / "bench" / "benchmark.md").read_text()
    assert table.count("| PPO |") == 4, table
