import os

# Headless everywhere: tests render without a display; set before pygame is imported.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")


import pytest  # noqa: E402

# Under CI=true a skip is a failure (tests/ci_skips.py says why); its hooks, registered here.
from ci_skips import pytest_make_collect_report, pytest_runtest_makereport  # noqa: E402, F401

# The summary names tests over 3 s without the slow marker (tests/slow_marker.py).
from slow_marker import pytest_runtest_logreport, pytest_terminal_summary  # noqa: E402, F401


@pytest.fixture(autouse=True)
def _gymnasium_time_limit_unpatched():
    """Undo what importing rl_zoo3 does to Gymnasium: it swaps in a TimeLimit that adds
    ``TimeLimit.truncated`` to every env's info, for the rest of the process. A test that
    imports it would change every later test's infos (the order depends on the scheduler)."""
    import gymnasium.envs.registration as registration
    import gymnasium.wrappers as wrappers
    import gymnasium.wrappers.common as common

    missing = object()
    saved = [(m, m.__dict__.get("TimeLimit", missing)) for m in (wrappers, common, registration)]
    yield
    for module, value in saved:
        if value is missing:
            module.__dict__.pop("TimeLimit", None)
        else:
            module.TimeLimit = value


@pytest.fixture(scope="session")
def tiny_ppo(tmp_path_factory):
    """An untrained PPO model with VecNormalize statistics beside it, as training saves them."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.sb3.algorithms import ppo_kwargs
    from agents.sb3.config import TrainConfig
    from agents.sb3.model_io import save_model
    from agents.sb3.stats_io import save_stats
    from agents.sb3.vec_env import SimpleCarVecEnv

    folder = tmp_path_factory.mktemp("tiny-ppo")
    cfg = TrainConfig().override(
        {"normalize": True, "policy.mirror": False, "policy.net_arch": [8], "n_envs": 2,
         "ppo.n_steps": 8, "ppo.batch_size": 16}
    )  # fmt: skip
    env = VecNormalize(SimpleCarVecEnv(2), norm_reward=False)
    model = PPO(env=env, seed=0, **ppo_kwargs(cfg))
    save_model(model, folder / "model.zip", cfg)
    save_stats(env, folder / "vecnormalize.npz")
    return folder


@pytest.fixture
def no_work(monkeypatch):
    """Every command's real work fails loudly: a refusal must come before it."""

    def work(*args, **kwargs):
        raise AssertionError("the command started its work before refusing its input")

    import agents.evaluation.compare.runner
    import agents.evaluation.record
    import agents.evaluation.response
    import agents.evaluation.robustness

    monkeypatch.setattr(agents.evaluation.compare.runner, "evaluate", work)
    monkeypatch.setattr(agents.evaluation.robustness, "evaluate", work)
    monkeypatch.setattr(agents.evaluation.record, "Recorder", work)
    monkeypatch.setattr(agents.evaluation.response, "compute_responses", work)
