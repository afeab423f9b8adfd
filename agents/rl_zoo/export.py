"""rl-baselines3-zoo entries from a :class:`~agents.sb3.config.TrainConfig`: the same
hyperparameters, network and HER, in the terms of rl-zoo's hyperparameter files.

:func:`rl_zoo_hyperparams` is PPO's entry (``configs/rl_zoo/ppo.yml``),
:func:`rl_zoo_off_policy_hyperparams` SAC's and TQC's (``sac.yml``, ``tqc.yml``); the modules
:mod:`agents.rl_zoo.ppo`, :mod:`~agents.rl_zoo.sac` and :mod:`~agents.rl_zoo.tqc` serve them
to rl-zoo's ``--conf-file``. Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.sb3.algorithms import policy_class_name, policy_divisors
from agents.sb3.config import OFF_POLICY, TrainConfig
from simplecar_env.config import EnvConfig
from simplecar_env.tasks import ENV_ID

__all__ = ["rl_zoo_hyperparams", "rl_zoo_off_policy_hyperparams"]


def _policy_kwargs(config: TrainConfig) -> str:
    """The ``policy_kwargs`` string rl-zoo evaluates, for ``config``."""
    pol = config.policy
    activation = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[pol.activation]
    if config.algo != "ppo":
        text = f"dict(net_arch={list(pol.net_arch)}, activation_fn={activation}, "
        text += f"n_critics={config.sac.n_critics}, "
        if config.algo == "tqc":
            text += f"n_quantiles={config.sac.n_quantiles}, "
        return text + f"features_extractor_kwargs=dict(divisors={policy_divisors(config)}))"
    text = (
        f"dict(net_arch={list(pol.net_arch)}, activation_fn={activation}, "
        f"log_std_init={pol.log_std_init!r}, ortho_init={pol.ortho_init}"
    )
    if not config.normalize and pol.obs_scale is not None:
        text += f", features_extractor_kwargs=dict(divisors={policy_divisors(config)})"
    return text + ")"


def rl_zoo_off_policy_hyperparams(config: TrainConfig) -> dict[str, Any]:
    """The rl-baselines3-zoo entry (``configs/rl_zoo/sac.yml``, ``tqc.yml``) of a SAC/TQC
    ``config`` on the registered env: the same hyperparameters, HER and network."""
    if config.algo not in OFF_POLICY:
        raise ValueError(f"algo must be sac or tqc, got {config.algo}")
    if config.env is not None and config.env_config() != config.task_spec.config_class():
        raise ValueError(f"rl-zoo trains the registered {config.task}; env must be the default")
    s = config.sac
    entry: dict[str, Any] = {
        "n_envs": config.n_envs,
        "n_timesteps": float(config.total_timesteps),
        "policy": policy_class_name(config),
        "learning_rate": s.learning_rate,
        "buffer_size": s.buffer_size,
        "learning_starts": s.learning_starts,
        "batch_size": s.batch_size,
        "tau": s.tau,
        "gamma": s.gamma,
        "train_freq": s.train_freq,
        "gradient_steps": s.gradient_steps,
        "ent_coef": s.ent_coef,
    }
    if config.algo == "tqc":
        entry["top_quantiles_to_drop_per_net"] = s.top_quantiles_to_drop_per_net
    if config.her.enabled:
        entry["replay_buffer_class"] = "HerReplayBuffer"
        entry["replay_buffer_kwargs"] = (
            f"dict(goal_selection_strategy={config.her.goal_selection_strategy!r}, "
            f"n_sampled_goal={config.her.n_sampled_goal})"
        )
    entry["policy_kwargs"] = _policy_kwargs(config)
    return entry


def rl_zoo_hyperparams(config: TrainConfig) -> dict[str, Any]:
    """The rl-baselines3-zoo entry (``configs/rl_zoo/ppo.yml``) equivalent to ``config``.

    rl-zoo builds its envs with ``make_vec_env`` (a DummyVecEnv of single envs, so it learns
    what this CLI learns, slower), imports a dotted ``policy`` and evaluates the
    ``policy_kwargs`` and ``normalize`` strings itself; ``lin_<x>`` is its linear schedule.
    """
    if config.task != ENV_ID:
        raise ValueError(f"the rl-zoo entry is SimpleCar-v0's; task must be it, got {config.task}")
    if config.env is not None and config.env_config() != EnvConfig():
        raise ValueError("rl-zoo trains the registered SimpleCar-v0; env must be the default")
    if config.algo != "ppo":
        raise ValueError("rl_zoo_hyperparams is PPO's; rl_zoo_off_policy_hyperparams SAC's/TQC's")
    p = config.ppo
    lr: Any = p.learning_rate if p.lr_schedule == "constant" else f"lin_{p.learning_rate!r}"
    policy_kwargs = _policy_kwargs(config)
    entry: dict[str, Any] = {
        "n_envs": config.n_envs,
        "n_timesteps": float(config.total_timesteps),
        "policy": policy_class_name(config),
    }
    if config.normalize:
        # rl-zoo adds gamma itself, from the algorithm's.
        entry["normalize"] = (
            f"dict(norm_obs=True, norm_reward={config.normalize_reward}, "
            f"clip_obs={config.clip_obs!r})"
        )
    entry.update(
        {
            "learning_rate": lr,
            "n_steps": p.n_steps,
            "batch_size": p.batch_size,
            "n_epochs": p.n_epochs,
            "gamma": p.gamma,
            "gae_lambda": p.gae_lambda,
            "clip_range": p.clip_range,
            "ent_coef": p.ent_coef,
            "vf_coef": p.vf_coef,
            "max_grad_norm": p.max_grad_norm,
        }
    )
    if p.target_kl is not None:
        entry["target_kl"] = p.target_kl
    entry["policy_kwargs"] = policy_kwargs
    return entry
