"""SAC + HER's replay buffer bound: ``buffer_size >= n_envs · (2 · max_episode_steps - 1)``.

SB3's ``HerReplayBuffer`` samples finished episodes only and drops a whole episode once the
buffer wraps onto its first row. A car's share of the rows must hold its last finished episode
(up to max_episode_steps) beside the one under way (up to max_episode_steps - 1): below that,
every car can be left without a finished episode at once, and SAC raises mid-run. The bound
is refused at construction; at it, a run trains through many wraps of the buffer.
"""

from __future__ import annotations

import pytest

from agents.ppo.config import TrainConfig, her_rows_per_car, sac_her_config
from agents.ppo.train import train

LIMIT = 10  # max_episode_steps: too short to reach a goal, so every episode lasts LIMIT


def tiny(n_envs: int, buffer_size: int, **changes: object) -> TrainConfig:
    """A SAC + HER run of 10-step episodes, learning from the first step the check allows."""
    return sac_her_config().override(
        {
            "env.max_episode_steps": LIMIT,
            "n_envs": n_envs,
            "sac.learning_starts": n_envs * LIMIT,
            "sac.buffer_size": buffer_size,
            "sac.batch_size": 8,
            "policy.net_arch": [8],
            "total_timesteps": 300,
            "eval_freq": 10**6,  # only the final evaluation
            "n_eval_episodes": 2,
            "checkpoint_freq": 10**6,
            "progress_bar": False,
            **changes,
        }
    )


@pytest.mark.parametrize("n_envs", [1, 3])
def test_a_buffer_one_row_per_car_short_of_the_bound_is_refused_at_construction(n_envs):
    rows = her_rows_per_car(LIMIT)
    assert rows == 2 * LIMIT - 1
    bound = n_envs * rows
    assert tiny(n_envs, bound).sac.buffer_size == bound  # the bound itself is accepted
    # One transition short leaves a car rows - 1 rows: SB3 divides buffer_size by n_envs.
    with pytest.raises(ValueError) as refused:
        tiny(n_envs, bound - 1)
    message = str(refused.value)
    assert message.startswith("her.enabled: true needs sac.buffer_size >= n_envs · (2 · ")
    assert f"({n_envs} · {rows} = {bound})" in message and "max_episode_steps" in message
    assert message.endswith(f"got {bound - 1}") and "\n" not in message
    # Without HER any transition may be sampled: the same buffer is fine.
    assert not tiny(n_envs, bound - 1, **{"her.enabled": False}).her.enabled


@pytest.mark.slow
@pytest.mark.parametrize("n_envs", [1, 2])
def test_a_config_at_the_bound_trains_through_many_wraps(tmp_path, n_envs):
    cfg = tiny(n_envs, n_envs * her_rows_per_car(LIMIT))
    result = train(cfg, tmp_path / "run", say=lambda _: None)
    assert result.num_timesteps == 300  # 300 / n_envs steps per car: 7+ wraps of 19 rows


@pytest.mark.slow
def test_one_row_per_car_below_the_bound_crashes_in_sb3():
    """What the refusal saves a user from: SB3 itself, given the refused buffer, raises.

    If SB3 ever keeps a finished episode through the wrap, this fails: relax the bound then.
    """
    from stable_baselines3 import SAC

    from agents.ppo.train import off_policy_kwargs
    from agents.ppo.vec_env import SimpleCarVecEnv

    n_envs = 2
    cfg = tiny(n_envs, n_envs * her_rows_per_car(LIMIT))
    kwargs = off_policy_kwargs(cfg)
    kwargs["buffer_size"] = n_envs * (her_rows_per_car(LIMIT) - 1)
    env = SimpleCarVecEnv(n_envs, task=cfg.task, config=cfg.env_config())
    env.seed(0)
    model = SAC(env=env, seed=0, **kwargs)
    with pytest.raises(RuntimeError, match="Unable to sample before the end of the first episode"):
        model.learn(300)
    # It learned from step LIMIT + 1 on, and died where the analysis says: at step
    # 2 · LIMIT - 1 the first episodes are overwritten and the second ones are one step short.
    assert model.num_timesteps == n_envs * her_rows_per_car(LIMIT)
