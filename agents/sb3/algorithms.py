"""The SB3 class and the constructor kwargs that a :class:`~agents.sb3.config.TrainConfig`
gives: ``algorithm_class(cfg.algo)(env=env, **algorithm_kwargs(cfg))`` is the model, policy
included.

Its own module, below training and the files' loaders: :mod:`agents.sb3.train` builds a
model with it, and :mod:`agents.sb3.model_io` and :mod:`agents.sb3.buffer_io` rebuild the
network and the replay buffer a file must fit, without importing training (which imports
them).
"""

from __future__ import annotations

from typing import Any

from agents.sb3.config import TrainConfig

__all__ = [
    "POLICY_CLASSES",
    "algorithm_class",
    "algorithm_kwargs",
    "off_policy_kwargs",
    "policy_class_name",
    "policy_divisors",
    "ppo_kwargs",
]

# The policy classes a config (and so a model file's manifest) may name: SB3's MLP and the
# project's own networks (agents.sb3.networks.policy_class maps the names to the classes).
POLICY_CLASSES = (
    "MlpPolicy",
    "agents.sb3.networks.MirrorPolicy",
    "agents.sb3.networks.ScaledMlpPolicy",
    "agents.sb3.networks.GoalPolicy",
    "agents.sb3.networks.ScaledSACPolicy",
    "agents.sb3.networks.GoalSACPolicy",
    "agents.sb3.networks.ScaledTQCPolicy",
    "agents.sb3.networks.GoalTQCPolicy",
)


def policy_class_name(config: TrainConfig) -> str:
    """The SB3 policy: ``MlpPolicy`` on VecNormalize'd input, else one of agents.sb3.networks.

    PPO: ``MirrorPolicy`` or ``ScaledMlpPolicy`` on a Box task, ``GoalPolicy`` on a goal task;
    SAC/TQC: ``Scaled<SAC|TQC>Policy`` on a Box task, ``Goal<SAC|TQC>Policy`` on a goal task.
    """
    goal = config.goal_conditioned
    if config.algo == "ppo":
        if goal:
            return "agents.sb3.networks.GoalPolicy"
        if config.normalize:
            return "MlpPolicy"
        name = "MirrorPolicy" if config.policy.mirror else "ScaledMlpPolicy"
        return f"agents.sb3.networks.{name}"
    return f"agents.sb3.networks.{'Goal' if goal else 'Scaled'}{config.algo.upper()}Policy"


def algorithm_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib) class of a :data:`~agents.sb3.config.ALGOS` name."""
    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def algorithm_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """``PPO/SAC/TQC(**kwargs)`` for ``cfg``, the policy included (but not the env)."""
    return ppo_kwargs(cfg) if cfg.algo == "ppo" else off_policy_kwargs(cfg)


def policy_divisors(cfg: TrainConfig) -> list[float]:
    """The fixed divisors the policy's features extractor takes: of the observation (for a
    goal task, of its ``observation`` part, see :class:`~agents.sb3.networks.GoalFeatures`)."""
    divisors = cfg.obs_divisors()
    if cfg.goal_conditioned:
        return divisors[: dict(cfg.task_spec.dict_observation)["observation"]]
    return divisors


def off_policy_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """``SAC(**kwargs)`` or ``TQC(**kwargs)`` for ``cfg``: the policy and, with HER, the buffer."""
    from torch import nn

    from agents.sb3 import networks

    kwargs = cfg.sac.algorithm_kwargs(cfg.algo)
    policy_kwargs: dict[str, Any] = {
        "net_arch": list(cfg.policy.net_arch),
        "activation_fn": {"tanh": nn.Tanh, "relu": nn.ReLU}[cfg.policy.activation],
        "n_critics": cfg.sac.n_critics,
        "features_extractor_kwargs": {"divisors": policy_divisors(cfg)},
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

    from agents.sb3 import networks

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
        policy_kwargs["features_extractor_kwargs"] = {"divisors": policy_divisors(cfg)}
        if cfg.policy.mirror:
            perm, signs = cfg.task_spec.mirror(cfg.env_config())
            policy_kwargs["mirror"] = {"permutation": perm.tolist(), "signs": signs.tolist()}
    kwargs["policy_kwargs"] = policy_kwargs
    return kwargs
