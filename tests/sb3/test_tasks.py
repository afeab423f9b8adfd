"""PPO on every task: configs, the mirror per task, a tiny run each, and the shipped models."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_seeded_episodes

from agents.evaluate import evaluate
from agents.sb3.config import TrainConfig
from agents.sb3.inference import PPOPolicy
from agents.sb3.train import EVAL_SEED, train
from agents.suite import shipped_dir, suite_entry
from simplecar_env.tasks import ENV_ID, TASK_IDS, task_of

ROOT = Path(__file__).resolve().parents[2]
# The suite's Box tasks with a PPO config of their own (agents.suite), and that config.
TRAINED = [task for task in TASK_IDS if suite_entry(task).train_configs]
# SimpleCar-v0's shipped model has its own tests (test_train.py); every other task's here.
SHIPPED = [task for task in TRAINED if task != ENV_ID and shipped_dir("ppo", task)]


def train_config(task: str) -> Path:
    return ROOT / suite_entry(task).train_configs[0]


TINY = {
    "total_timesteps": 1024,
    "n_envs": 8,
    "ppo.n_steps": 64,
    "ppo.batch_size": 256,
    "ppo.n_epochs": 1,
    "eval_freq": 512,
    "n_eval_episodes": 8,
    "checkpoint_freq": 512,
    "progress_bar": False,
}


@pytest.mark.parametrize("task", TRAINED)
def test_each_tasks_config_names_it_and_fits_its_observation(task):
    cfg = TrainConfig.from_yaml(train_config(task))
    assert cfg.task == task
    divisors = cfg.obs_divisors()
    assert len(divisors) == task_of(task).obs_dim(cfg.env_config())
    assert divisors[:8] == [250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]
    with pytest.raises(ValueError, match="task must be one of"):
        cfg.override({"task": "CartPole-v1"})
    with pytest.raises(ValueError, match="obs_scale has 30 entries"):
        cfg.override({"policy.obs_scale": [1.0] * 30})


@pytest.mark.parametrize("task", TRAINED)
def test_the_mirror_is_a_symmetry_of_each_task(task):
    """S, A map trajectories onto trajectories with the same rewards, layout and all."""
    import gymnasium as gym

    perm, signs = task_of(task).mirror(task_of(task).config_class())
    env, twin = gym.make(task).unwrapped, gym.make(task).unwrapped
    obs, _ = env.reset(seed=3)
    start = env.state
    turned = start + [0.0, 0.0, np.pi, -2.0 * start[3], 0.0]
    # the same layout, whatever the task draws: a goal, waypoints, obstacles
    layout = {key: getattr(env, key) for key in ("goals", "obstacles") if hasattr(env, key)}
    if "goals" not in layout:
        layout["goal"] = env.goal
    obs_t, _ = twin.reset(options={"start": turned, **layout})
    rng = np.random.default_rng(0)
    for _ in range(80):
        assert np.allclose(obs_t, obs[perm] * signs, atol=2e-3)
        action = rng.uniform(-1, 1, 2)
        obs, reward, term, trunc, _ = env.step(action)
        obs_t, reward_t, term_t, trunc_t, _ = twin.step(action * [-1.0, 1.0])
        assert np.isclose(reward, reward_t, atol=1e-9) and (term, trunc) == (term_t, trunc_t)
        if term:
            break


@pytest.mark.slow
@pytest.mark.parametrize("task", TRAINED)
def test_a_tiny_run_on_each_task_trains_loads_and_drives_it(task, tmp_path):
    cfg = TrainConfig.from_yaml(train_config(task)).override(TINY)
    train(cfg, tmp_path / "run", say=lambda _: None)
    policy = PPOPolicy.load(tmp_path / "run")
    assert policy.task == task
    result = evaluate(policy, 16, seed=0, task=task)
    assert result.task == task
    assert_seeded_episodes(result, 16)
    # MirrorPolicy is exactly equivariant: a goal behind is the mirror of one ahead.
    import gymnasium as gym

    perm, signs = task_of(task).mirror(cfg.env_config())
    env = gym.make(task)
    obs, _ = env.reset(seed=5)
    mirrored = obs[perm] * signs
    a = policy.act(obs[None])[0]
    b = policy.act(mirrored[None])[0]
    assert np.allclose(b, a * [-1.0, 1.0], atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("task", SHIPPED)
def test_the_shipped_model_of_each_task_meets_its_targets(task):
    folder = shipped_dir("ppo", task)
    if not (folder / "model.zip").is_file():
        pytest.skip(f"no shipped model for {task} yet ({folder})")
    files = {p.name for p in folder.iterdir()}
    assert {"model.zip", "config.yaml", "command.txt", "learning_curve.png"} <= files
    cfg = TrainConfig.from_yaml(folder / "config.yaml").resolved()  # keys added since: defaults
    want = TrainConfig.from_yaml(train_config(task)).resolved()
    # Trained from the task's config as it stands (the progress bar only changes the display).
    assert dataclasses.replace(cfg, progress_bar=want.progress_bar) == want
    selected_on = set(range(EVAL_SEED, EVAL_SEED + cfg.n_eval_episodes))
    assert not selected_on & set(range(1000))
    policy = PPOPolicy.load(folder)
    result = evaluate(policy, 1000, seed=0, task=task)
    # Regression guards from measurements on these 1,000 episodes: 100 % on Arrive and Tour;
    # 95.4 % on Obstacles, whose guard at 95 % has 4 episodes of room (the README's number is
    # this one; a retrained model must at least hold it).
    target = 0.95 if task == "SimpleCarObstacles-v0" else 0.99
    assert result.success_rate >= target, result.success_rate


def test_an_odd_ray_count_needs_mirror_off_and_resume_refuses_another_task(tmp_path):
    from agents import cli

    base = TrainConfig.from_yaml(ROOT / "configs" / "ppo_obstacles.yaml")
    with pytest.raises(ValueError, match=r"even num_rays.*policy.mirror: false"):
        base.override({"env": {"num_rays": 7}})
    assert base.override({"env": {"num_rays": 7}, "policy.mirror": False}).task_spec
    code = cli.main(["train", "--resume", str(tmp_path), "--task", "SimpleCar-v0"])
    assert code == 2


def test_a_task_mirror_policy_saves_and_loads_through_sb3(tmp_path):
    import gymnasium as gym
    import torch as th

    from agents.sb3.algorithms import ppo_kwargs
    from agents.sb3.networks import MirrorPolicy

    cfg = TrainConfig.from_yaml(ROOT / "configs" / "ppo_obstacles.yaml")
    env = gym.make("SimpleCarObstacles-v0")
    policy = MirrorPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                          **ppo_kwargs(cfg)["policy_kwargs"])  # fmt: skip
    policy.save(tmp_path / "policy.pth")
    again = MirrorPolicy.load(tmp_path / "policy.pth")
    obs = th.as_tensor(env.reset(seed=0)[0][None])
    assert th.equal(policy._predict(obs, True), again._predict(obs, True))
