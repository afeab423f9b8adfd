"""Every task's rl-baselines3-zoo entries (agents.rl_zoo.entries): one for each shipped train
config, the YAML files equal to the modules, the kwargs those ``simplecar train`` builds, and
rl-zoo training each for a rollout."""

from __future__ import annotations

import importlib
import os
import re
import shlex
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import pytest
import yaml
from helpers import require_installed

from agents.configs import SHIPPED
from agents.rl_zoo.entries import conf_files, eval_env_flag, hyperparams, train_command
from agents.sb3.algorithms import algorithm_kwargs
from agents.suite import suite_entry
from simplecar_env.tasks import ALL_TASKS

ROOT = Path(__file__).resolve().parents[2]
# (conf file, env id) of every entry, from the suite: a task's new config is tested here at once
ENTRIES = [(file, task) for file, tasks in conf_files().items() for task in tasks]


def test_every_task_with_a_train_config_has_an_entry_of_each():
    served = {
        entry.source: (file, task) for file, tasks in conf_files().items()
        for task, entry in tasks.items()
    }  # fmt: skip
    for task in ALL_TASKS:  # the registry: a task registered since is checked too
        algos: set[str] = set()
        for path in suite_entry(task).train_configs:
            name = Path(path).stem
            algo = conf_files()[served[name][0]][task].shipped.algo
            # the task's first config of an algorithm is that algorithm's file's entry
            assert served[name] == (name if algo in algos else algo, task), name
            algos.add(algo)
    # the decision for a task without one: no entry (nothing shipped has trained it)
    assert not suite_entry("SimpleCarArriveGoal-v0").train_configs
    assert all("SimpleCarArriveGoal-v0" not in tasks for tasks in conf_files().values())
    trains = {name for name, entry in SHIPPED.items() if entry.kind == "train"}
    assert set(served) == trains


@pytest.mark.parametrize("file", list(conf_files()))
def test_each_file_is_its_module_and_the_catalogue_names_its_tasks(file):
    module = importlib.import_module(f"agents.rl_zoo.{file}")
    shipped = yaml.safe_load((ROOT / "configs" / "rl_zoo" / f"{file}.yml").read_text())
    assert shipped == module.hyperparams == hyperparams(file)
    assert SHIPPED[f"rl_zoo/{file}"].tasks == tuple(conf_files()[file])
    for task, entry in conf_files()[file].items():  # the module names its entries' commands
        flag = shlex.join(eval_env_flag(entry.config))
        assert f"--conf-file agents.rl_zoo.{file}" in (module.__doc__ or ""), file
        assert flag in (module.__doc__ or ""), (file, task)
    on_file = {name for name, entry in SHIPPED.items() if entry.kind == "rl-zoo"}
    assert on_file == {f"rl_zoo/{name}" for name in conf_files()}


def test_the_docs_table_gives_every_entry_its_command():
    interop = (ROOT / "docs" / "interop.md").read_text()
    rows = re.findall(r"^\| `([\w-]+)` \| (\w+) \| `(\w+)` \| `(.+)` \|$", interop, re.M)
    assert rows, "docs/interop.md lost its rl-zoo table"
    want = [
        (task, entry.config.algo, entry.source, shlex.join(train_command(file, task)))
        for file, task in ENTRIES
        for entry in [conf_files()[file][task]]
    ]
    assert sorted(rows) == sorted(want)


@pytest.mark.parametrize(("file", "task"), ENTRIES)
def test_an_entry_builds_what_simplecar_train_builds(file, task):
    """Each value as rl-zoo reads it is the one ``simplecar train`` passes SB3, the env and
    the policy on its spaces included; only the rollout's cut differs (PPO: 8 envs)."""
    from stable_baselines3.common.utils import FloatSchedule
    from torch import nn

    from agents.sb3 import networks

    entry = conf_files()[file][task]
    zoo, config, shipped = dict(entry.hyperparams), entry.config, entry.shipped
    ours = algorithm_kwargs(config)
    assert networks.policy_class(zoo.pop("policy")) is ours.pop("policy")
    policy_kwargs = eval(zoo.pop("policy_kwargs"), {"nn": nn, "dict": dict})  # as rl-zoo does
    assert policy_kwargs == ours.pop("policy_kwargs")
    rate, theirs = zoo.pop("learning_rate"), FloatSchedule(ours.pop("learning_rate"))
    for progress in (1.0, 0.5):
        value = float(rate[4:]) * progress if str(rate).startswith("lin_") else rate
        assert theirs(progress) == pytest.approx(value)
    if "replay_buffer_class" in zoo:
        assert ours.pop("replay_buffer_class").__name__ == zoo.pop("replay_buffer_class")
        assert eval(zoo.pop("replay_buffer_kwargs"), {"dict": dict}) == ours.pop(
            "replay_buffer_kwargs"
        )
    if ours.get("target_kl", 0) is None:  # SB3's default: the entry leaves it out
        del ours["target_kl"]
    assert zoo.pop("n_timesteps") == shipped.total_timesteps
    n_envs = zoo.pop("n_envs")
    if config.algo == "ppo":  # the same rollout, cut into fewer cars
        assert n_envs * zoo["n_steps"] == shipped.rollout_size and n_envs == 8
    else:
        assert n_envs == shipped.n_envs
    env = gym.make(task, **zoo.pop("env_kwargs", {}))  # how rl-zoo's make_vec_env makes it
    assert env.unwrapped.config == shipped.env_config()
    assert zoo == ours  # every other hyperparameter, value for value
    policy = networks.policy_class(entry.hyperparams["policy"])(
        env.observation_space, env.action_space, lambda _: 1e-3, **policy_kwargs
    )
    assert policy.observation_space == env.observation_space
    env.close()


# A rollout or so each: PPO one of 8 × 64; SAC/TQC past HER's first finished episode, on one
# car (32 would take 12,800 random steps to finish one episode each).
TINY = {
    "ppo": ["-n", "512", "--hyperparams", "n_steps:64"],
    "off-policy": ["-n", "500", "--hyperparams", "learning_starts:400", "batch_size:32",
                   "n_envs:1"],
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("file", "task"), ENTRIES)
def test_rl_zoo_trains_every_entry_from_its_yaml_file(tmp_path, file, task):
    """The header's command with the YAML copy, from outside the checkout, one evaluation."""
    require_installed("rl_zoo3")  # not imported here: it patches Gymnasium's TimeLimit
    command = train_command(file, task)
    assert command[:3] == ["python", "-m", "rl_zoo3.train"]
    yml = str(ROOT / "configs" / "rl_zoo" / f"{file}.yml")
    command[command.index("--conf-file") + 1] = yml
    algo = command[command.index("--algo") + 1]
    command += [*TINY["ppo" if algo == "ppo" else "off-policy"], "--seed", "0",
                "--eval-freq", "256", "--eval-episodes", "1", "--n-eval-envs", "1"]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, *command[1:]], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    n_envs = 1 if algo != "ppo" else conf_files()[file][task].hyperparams["n_envs"]
    assert f"Using {n_envs} environments" in done.stdout
    (model,) = tmp_path.glob(f"logs/{algo}/{task}_*/{task}.zip")
    assert zipfile.is_zipfile(model)
    entry = conf_files()[file][task]
    assert entry.hyperparams["policy"] in (model.parent / task / "config.yml").read_text()
    from agents.sb3.algorithms import algorithm_class
    from agents.sb3.networks import policy_class

    load_env = None
    if "replay_buffer_class" in entry.hyperparams:  # SB3 loads a HER model only with its env
        import gymnasium as gym

        import simplecar_env  # noqa: F401

        load_env = gym.make(task)
    policy = algorithm_class(algo).load(model, env=load_env, device="cpu").policy
    assert type(policy) is policy_class(entry.hyperparams["policy"])
    if entry.config.policy.mirror:  # the task's mirror, saved with the model
        perm, signs = entry.config.task_spec.mirror(entry.config.env_config())
        assert policy._mirror == {"permutation": perm.tolist(), "signs": signs.tolist()}
    kwargs = entry.hyperparams.get("env_kwargs")
    if kwargs:  # the randomized cars, trained on and evaluated on
        assert f"env_kwargs={kwargs}" in done.stdout and f"eval_env_kwargs={kwargs}" in done.stdout
