"""SAC + HER's replay buffer bound: ``buffer_size >= n_envs · (2 · max_episode_steps - 1)``.

SB3's ``HerReplayBuffer`` samples finished episodes only and drops a whole episode once the
buffer wraps onto its first row. A car's share of the rows must hold its last finished episode
(up to max_episode_steps) beside the one under way (up to max_episode_steps - 1): below that,
every car can be left without a finished episode at once, and SAC raises mid-run. A run that
would wrap its buffer below the bound is refused at construction; at it, a run trains through
many wraps. A run that never wraps (each car's steps within its rows) drops nothing: it needs
only a whole episode of each car, so the models trained so before the bound came still load.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents import cli
from agents.layouts import MODEL_FILE
from agents.sb3.config import TrainConfig, her_rows_per_car, sac_her_config
from agents.sb3.train import train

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
            "total_timesteps": 300,  # 300 / n_envs steps a car: it wraps any buffer here
            "eval_freq": 10**6,  # only the final evaluation
            "n_eval_episodes": 2,
            "checkpoint_freq": 10**6,
            "progress_bar": False,
            **changes,
        }
    )


def wraps(cfg: TrainConfig) -> bool:
    """Whether SB3's HerReplayBuffer wraps in the run: a car's steps over its rows."""
    return -(-cfg.total_timesteps // cfg.n_envs) > cfg.sac.buffer_size // cfg.n_envs


@pytest.mark.parametrize("n_envs", [1, 3])
def test_a_buffer_one_row_per_car_short_of_the_bound_is_refused_before_a_run_starts(n_envs):
    rows = her_rows_per_car(LIMIT)
    assert rows == 2 * LIMIT - 1
    bound = n_envs * rows
    assert wraps(tiny(n_envs, bound))  # the run this refusal is about
    assert tiny(n_envs, bound).sac.buffer_size == bound  # the bound itself is accepted
    # One transition short leaves a car rows - 1 rows: SB3 divides buffer_size by n_envs.
    # As data the config is valid (a model trained by it loads: its manifest reads back);
    # a run of it is refused before it starts (train() checks it first).
    short = tiny(n_envs, bound - 1)
    assert TrainConfig.from_dict(short.to_dict()) == short
    with pytest.raises(ValueError) as refused:
        short.check_trainable()
    message = str(refused.value)
    assert message.startswith("her.enabled: true needs sac.buffer_size >= n_envs · (2 · ")
    assert f"({n_envs} · {rows} = {bound})" in message and "max_episode_steps" in message
    assert message.endswith(f"got {bound - 1}") and "\n" not in message
    assert f"this run wraps (total_timesteps 300 is {-(-300 // n_envs)} steps a car, over its " \
        f"{rows - 1} rows)" in message  # fmt: skip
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

    from agents.sb3.algorithms import off_policy_kwargs
    from agents.sb3.vec_env import SimpleCarVecEnv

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


@pytest.mark.parametrize("n_envs", [1, 3])
def test_a_run_that_never_wraps_its_buffer_needs_only_an_episode_a_car(n_envs):
    """The band [n_envs · LIMIT, n_envs · (2 · LIMIT - 1)): fine until the buffer wraps."""
    rows = her_rows_per_car(LIMIT)
    for buffer in (n_envs * LIMIT, n_envs * rows - 1):
        filled = n_envs * (buffer // n_envs)  # each car fills its rows, no more
        cfg = tiny(n_envs, buffer, total_timesteps=filled)
        assert not wraps(cfg)
        assert TrainConfig.from_dict(cfg.to_dict()) == cfg  # as a model's manifest reads it
        assert cfg.check_trainable() is cfg
        # One more step a car wraps the buffer: a run (a resume to more timesteps too,
        # which overrides its saved config) is refused before it starts.
        with pytest.raises(ValueError, match=r"needs sac\.buffer_size >= n_envs · \(2 · .* "
                           r"in a run that wraps its buffer"):  # fmt: skip
            cfg.override({"total_timesteps": filled + 1}).check_trainable()
    # Below an episode a car, refused even if the buffer never wraps (as before the bound).
    with pytest.raises(ValueError) as refused:
        tiny(n_envs, n_envs * LIMIT - 1, total_timesteps=n_envs * LIMIT - n_envs)
    assert str(refused.value).startswith(
        f"her.enabled: true needs sac.buffer_size >= n_envs · max_episode_steps ({n_envs} · "
        f"{LIMIT} = {n_envs * LIMIT}): the buffer must hold a whole episode of every car"
    )


def test_a_run_wraps_once_a_cars_steps_pass_its_rows_not_once_timesteps_pass_the_buffer():
    # SB3 gives each of 3 cars 50 // 3 = 16 rows, and 50 timesteps are 17 steps a car.
    assert not wraps(tiny(3, 50, total_timesteps=48))
    tiny(3, 50, total_timesteps=48).check_trainable()
    with pytest.raises(ValueError, match=r"this run wraps \(total_timesteps 50 is 17 steps a "
                       r"car, over its 16 rows\); got 50$"):  # fmt: skip
        tiny(3, 50, total_timesteps=50).check_trainable()


@pytest.mark.slow
def test_a_cars_rows_not_the_whole_buffer_decide_the_wrap_in_sb3():
    """What counting a car's rows saves: 50 timesteps on 3 cars, buffer 50, crash in SB3."""
    from stable_baselines3 import SAC

    from agents.sb3.algorithms import off_policy_kwargs
    from agents.sb3.vec_env import SimpleCarVecEnv

    cfg = tiny(3, 3 * her_rows_per_car(LIMIT))
    kwargs = off_policy_kwargs(cfg)
    kwargs["buffer_size"] = 50
    env = SimpleCarVecEnv(3, task=cfg.task, config=cfg.env_config())
    env.seed(0)
    model = SAC(env=env, seed=0, **kwargs)
    with pytest.raises(RuntimeError, match="Unable to sample before the end of the first episode"):
        model.learn(50)
    assert model.num_timesteps == 51  # the 17th step a car, which wrapped its 16 rows


@pytest.mark.slow
def test_a_model_that_never_wrapped_its_buffer_loads_and_cannot_resume_into_a_wrap(
    tmp_path, capsys
):
    """A model of the band trained fine; compare, record and robustness load it again."""
    from agents.evaluation.specs import parse_policy_spec

    n_envs, buffer = 2, 2 * (her_rows_per_car(LIMIT) - 1)  # 18 rows a car: one short
    cfg = tiny(n_envs, buffer, total_timesteps=buffer)
    folder = tmp_path / "run"
    result = train(cfg, folder, say=lambda _: None)
    assert result.num_timesteps == buffer  # learned from step LIMIT + 1 a car, never wrapped
    spec = parse_policy_spec(f"sac:{folder / MODEL_FILE}", cfg.task)
    spec.check(cfg.env_config())  # the manifest's config, as load_manifest builds it
    policy = spec.load(cfg.env_config())
    obs = {k: np.zeros(space.shape, space.dtype) for k, space in
           policy.policy.observation_space.spaces.items()}  # fmt: skip
    action, _ = policy.predict(obs, deterministic=True)
    assert action.shape == (2,) and np.isfinite(action).all()
    # Resuming to more timesteps would wrap it: refused before anything is written.
    before = _contents(folder)
    code = cli.main(["train", "--resume", str(folder), "--total-timesteps", str(buffer + 2)])
    assert code == 2
    assert "in a run that wraps its buffer" in capsys.readouterr().err
    assert _contents(folder) == before


def _contents(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip
