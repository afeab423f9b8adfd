"""The SB3 class and the constructor kwargs that a :class:`~agents.ppo.config.TrainConfig`
gives: ``algorithm_class(cfg.algo)(env=env, **algorithm_kwargs(cfg))`` is the model, policy
included.

Its own module, below training and the files' loaders: :mod:`agents.ppo.train` builds a
model with it, and :mod:`agents.ppo.model_io` and :mod:`agents.ppo.buffer_io` rebuild the
network and the replay buffer a file must fit, without importing training (which imports
them).
"""

from __future__ import annotations

from typing import Any

from agents.ppo.config import TrainConfig, policy_class_name

__all__ = ["algorithm_class", "algorithm_kwargs", "off_policy_kwargs", "ppo_kwargs"]


def algorithm_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib) class of a :data:`~agents.ppo.config.ALGOS` name."""
    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def algorithm_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """``PPO/SAC/TQC(**kwargs)`` for ``cfg``, the policy included (but not the env)."""
    return ppo_kwargs(cfg) if cfg.algo == "ppo" else off_policy_kwargs(cfg)


def _divisors(cfg: TrainConfig) -> list[float]:
    """The fixed divisors the policy's features extractor takes: of the observation (for a
    goal task, of its ``observation`` part, see :class:`~agents.ppo.networks.GoalFeatures`)."""
    divisors = cfg.obs_divisors()
    if cfg.goal_conditioned:
        return divisors[: dict(cfg.task_spec.dict_observation)["observation"]]
    return divisors


def off_policy_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """``SAC(**kwargs)`` or ``TQC(**kwargs)`` for ``cfg``: the policy and, with HER, the buffer."""
    from torch import nn

    from agents.ppo import networks

    kwargs = cfg.sac.algorithm_kwargs(cfg.algo)
    policy_kwargs: dict[str, Any] = {
        "net_arch": list(cfg.policy.net_arch),
        "activation_fn": {"tanh": nn.Tanh, "relu": nn.ReLU}[cfg.policy.activation],
        "n_critics": cfg.sac.n_critics,
        "features_extractor_kwargs": {"divisors": _divisors(cfg)},
    }
    if cfg.algo == "tqc":
        policy_kwargs["n_quantiles"] = cfg.sac.n_quantiles
    kwargs["policy"] = networks.policy_class(policy_class_name(cfg))
    kwargs["policy_kwargs"] = policy_kwargs
    if cfg.her.enabled:
        from stable_baselines3 import HerReplayBuffer

        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {
            "n_sampled_goal": cfg.her.n_sampled_goal,
            "goal_selection_strategy": cfg.her.goal_selection_strategy,
        }
    return kwargs


def ppo_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """``PPO(**kwargs)`` for ``cfg``, the policy included (but not the env)."""
    from stable_baselines3.common.utils import LinearSchedule
    from torch import nn

    from agents.ppo import networks

    kwargs = cfg.ppo.algorithm_kwargs()
    if cfg.ppo.lr_schedule == "linear":
        kwargs["learning_rate"] = LinearSchedule(cfg.ppo.learning_rate, 0.0, 1.0)
    policy_kwargs: dict[str, Any] = {
        "net_arch": list(cfg.policy.net_arch),
        "activation_fn": {"tanh": nn.Tanh, "relu": nn.ReLU}[cfg.policy.activation],
        "log_std_init": cfg.policy.log_std_init,
        "ortho_init": cfg.policy.ortho_init,
    }
    kwargs["policy"] = networks.policy_class(policy_class_name(cfg))
    if not cfg.normalize:
        policy_kwargs["features_extractor_kwargs"] = {"divisors": _divisors(cfg)}
        if cfg.policy.mirror:
            perm, signs = cfg.task_spec.mirror(cfg.env_config())
            policy_kwargs["mirror"] = {"permutation": perm.tolist(), "signs": signs.tolist()}
    kwargs["policy_kwargs"] = policy_kwargs
    return kwargs
