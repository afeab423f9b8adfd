"""The import paths of 0.3 still work (agents.compat): model files, rl-zoo modules, python -m.

The shipped models are the proof for files: every manifest names ``agents.ppo.networks.*``
and the SimpleCar-v0 model's pickled ``data`` names ``agents.train_policy.MirrorPolicy``.
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents.compat import _FINDER, OLD_PATHS, current_path
from agents.suite import SHIPPED_MODEL_DIR, SUITE

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted({folder for e in SUITE.values() for folder in e.models.values()} | {
    folder for e in SUITE.values() for folder, _ in e.named.values()})  # fmt: skip


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)  # fmt: skip


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_each_old_module_is_its_new_module(old):
    module = importlib.import_module(old)
    assert sys.modules[old] is module
    new = OLD_PATHS[old]
    if isinstance(new, str):
        assert module is importlib.import_module(new)
        assert module.__spec__.name == new  # it stays its new self: its own spec and loader
        assert module.__spec__.loader is not _FINDER and module.__loader__ is not _FINDER
        return
    for target in new:  # its names went to several modules: it holds each one's
        real = importlib.import_module(target)
        for name in getattr(real, "__all__", ()):
            assert getattr(module, name) is getattr(real, name), name


def test_old_names_inside_old_packages_are_the_same_objects():
    from agents.ppo.inference import PPOPolicy as old_policy
    from agents.ppo.networks import GoalFeatures, MirrorPolicy
    from agents.train_policy import MirrorPolicy as oldest

    from agents.sb3 import inference, networks

    assert MirrorPolicy is oldest is networks.MirrorPolicy
    assert GoalFeatures is networks.GoalFeatures and old_policy is inference.PPOPolicy
    from agents.controller import (  # the README's spellings of 0.3
        PotentialFieldController,
        ProportionalDampingController,
        critical_ratios,
        make_controller,
    )

    from agents.policies import analysis, law, potential

    assert ProportionalDampingController is law.ProportionalDampingController
    assert PotentialFieldController is potential.PotentialFieldController
    assert critical_ratios is analysis.critical_ratios
    assert type(make_controller("tuned", "SimpleCarObstacles-v0")) is PotentialFieldController


AFTER_AN_OLD_NAME = """
import importlib, importlib.resources, sys
import agents.ppo.networks  # the old name first, in a fresh process
import agents.sb3.networks as networks
from agents import compat, suite

assert networks.__spec__.name == "agents.sb3.networks", networks.__spec__.name
assert sys.modules["agents.sb3"].__spec__.name == "agents.sb3"  # the package too
assert networks.__spec__.loader is not compat._FINDER
assert networks.__loader__ is networks.__spec__.loader
networks.ScaledObservation = None
assert importlib.reload(networks) is networks
assert networks.ScaledObservation is not None, "reload did not run the module's code"
assert sys.modules["agents.ppo.networks"] is networks
files = {path.name for path in importlib.resources.files("agents.sb3").iterdir()}
assert {"__init__.py", "networks.py"} <= files, files
merged = importlib.import_module("agents.controller")
merged.make_controller = None
assert importlib.reload(merged).make_controller is suite.make_controller  # refilled
print("ok")
"""


@pytest.mark.slow  # a fresh process that imports torch: ~3 s
def test_a_new_module_reached_by_an_old_name_keeps_its_spec_reloads_and_has_resources():
    done = run("-c", AFTER_AN_OLD_NAME)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "ok"


def test_only_modules_are_answered_not_names_that_moved_between_modules():
    # names renamed or moved to another module are not found under the old spelling
    assert not hasattr(importlib.import_module("agents.specs"), "SHIPPED_MODEL_DIRS")
    assert not hasattr(importlib.import_module("agents.controller"), "PRESETS_FILES")
    with pytest.raises(ImportError):
        from simplecar_env.reach import OBS_DIM  # noqa: F401  # 0.3's kit: simplecar_env.kernel


def test_current_path_spells_a_class_the_new_way():
    assert current_path("agents.ppo.networks.MirrorPolicy") == "agents.sb3.networks.MirrorPolicy"
    assert current_path("agents.train_policy.MirrorPolicy") == "agents.sb3.networks.MirrorPolicy"
    assert current_path("agents.ppo.rl_zoo_tqc") == "agents.rl_zoo.tqc"
    assert current_path("MlpPolicy") == "MlpPolicy"
    assert current_path("agents.sb3.networks.GoalPolicy") == "agents.sb3.networks.GoalPolicy"


@pytest.mark.parametrize("folder", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_model_names_old_classes_and_loads_as_data(folder):
    from agents.sb3.inference import PPOPolicy
    from agents.sb3.model_io import MANIFEST, load_manifest

    with zipfile.ZipFile(folder / "model.zip") as archive:
        named = json.loads(archive.read(MANIFEST))["policy"]
    # saved by 0.3, but for the goal model, retrained by 0.6 with the new spelling
    assert named.startswith(
        "agents.sb3.networks." if folder.name == "goal" else "agents.ppo.networks."
    )
    manifest = load_manifest(folder / "model.zip")
    assert manifest.policy == current_path(named)  # the same class, spelt the new way
    policy = PPOPolicy.load(folder)
    assert policy.num_timesteps == manifest.num_timesteps


def test_a_pickle_naming_agents_train_policy_unpickles_under_trust_pickle():
    """SB3's own loader (what --trust-pickle and rl-zoo use) resolves the pre-0.2 class path."""
    from stable_baselines3 import PPO

    from agents.sb3.networks import MirrorPolicy

    path = SHIPPED_MODEL_DIR / "model.zip"
    with zipfile.ZipFile(path) as archive:
        assert b"agents.train_policy" in archive.read("data")
    model = PPO.load(path, device="cpu")
    assert type(model.policy) is MirrorPolicy


def test_a_new_model_saves_under_the_new_class_paths(tmp_path):
    from agents.sb3.algorithms import algorithm_class, algorithm_kwargs
    from agents.sb3.config import TrainConfig
    from agents.sb3.inference import PPOPolicy
    from agents.sb3.model_io import MANIFEST, save_model
    from agents.sb3.vec_env import SimpleCarVecEnv

    config = TrainConfig().override({"n_envs": 2, "ppo.n_steps": 8, "ppo.batch_size": 16})
    model = algorithm_class("ppo")(env=SimpleCarVecEnv(2), **algorithm_kwargs(config))
    save_model(model, tmp_path / "model.zip", config)
    with zipfile.ZipFile(tmp_path / "model.zip") as archive:
        manifest, data = json.loads(archive.read(MANIFEST)), archive.read("data")
    assert manifest["policy"] == "agents.sb3.networks.MirrorPolicy"
    assert b"agents.sb3.networks" in data and b"agents.ppo" not in data
    obs = np.ones((3, 8), np.float32)
    loaded = PPOPolicy.load(tmp_path / "model.zip").predict(obs)[0]
    assert np.array_equal(loaded, np.clip(model.predict(obs, deterministic=True)[0], -1, 1))


def test_the_old_rl_zoo_conf_files_serve_the_same_entries():
    from agents.rl_zoo import ppo, sac, tqc

    old = importlib.import_module("agents.ppo.rl_zoo").hyperparams
    assert old == {**ppo.hyperparams, **sac.hyperparams}
    # 0.3's two entries among them (PPO's other tasks' came since)
    assert {"SimpleCar-v0", "SimpleCarGoal-v0"} <= set(old)
    assert importlib.import_module("agents.ppo.rl_zoo_tqc").hyperparams == tqc.hyperparams


@pytest.mark.parametrize(
    ("module", "says"),
    [
        ("agents.compare", "usage: simplecar compare"),
        ("agents.response", "usage: simplecar response"),
        ("agents.benchmark", "usage: simplecar benchmark"),
        ("agents.ppo.train", "usage: simplecar train"),
        ("agents.tune_law", "--task"),
    ],
)
def test_python_dash_m_of_an_old_module_runs_the_new_one(module, says):
    done = run("-m", module, "--help")
    assert done.returncode == 0, done.stderr
    assert says in done.stdout


def test_python_dash_m_agents_ppo_rl_zoo_runs_rl_zoo_scripts():
    for module in ("agents.ppo.rl_zoo", "agents.rl_zoo"):
        done = run("-m", module)  # no SCRIPT: its usage line (the new spelling)
        assert done.returncode == 1 and "usage: python -m agents.rl_zoo SCRIPT" in done.stderr


@pytest.mark.parametrize(
    "path", sorted(ROOT.glob("agents/**/__main__.py")), ids=lambda p: p.parent.name
)
def test_importing_a_main_module_runs_nothing(path, monkeypatch):
    """What ``python -m`` (old name or new) runs sits under a main guard: pdoc, a module scan."""
    monkeypatch.setattr(sys, "argv", ["scan", "--help"])  # what would run, were it unguarded
    name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    importlib.import_module(name)  # no SystemExit, no usage line
