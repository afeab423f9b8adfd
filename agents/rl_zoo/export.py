"""rl-baselines3-zoo entries from a :class:`~agents.sb3.config.TrainConfig`: the same
hyperparameters, network, HER and env, in the terms of rl-zoo's hyperparameter files.

:func:`rl_zoo_entry` is a config's entry whatever its algorithm: :func:`rl_zoo_hyperparams`
PPO's, :func:`rl_zoo_off_policy_hyperparams` SAC's and TQC's. :mod:`agents.rl_zoo.entries`
puts every task's shipped train configs through it, one ``--conf-file`` per algorithm
(``configs/rl_zoo/ppo.yml``, ``sac.yml``, ``tqc.yml``, served by :mod:`agents.rl_zoo.ppo`,
:mod:`~agents.rl_zoo.sac` and :mod:`~agents.rl_zoo.tqc`). The policy kwargs are those that
:func:`agents.sb3.algorithms.algorithm_kwargs` gives ``simplecar train`` (a test holds the
two equal), spelled as the string rl-zoo evaluates. Importing this module imports neither
torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.sb3.algorithms import policy_class_name, policy_divisors
from agents.sb3.config import OFF_POLICY, TrainConfig

__all__ = [
    "N_ENVS",
    "env_kwargs",
    "rl_zoo_entry",
    "rl_zoo_hyperparams",
    "rl_zoo_off_policy_hyperparams",
    "zoo_train_config",
]

# rl-zoo's PPO envs per rollout, not TrainConfig's 64: -optimize samples n_steps per env
# (up to 4096) and keeps n_envs, and a trial collects at least one full rollout, so with 64
# envs a trial ran 65k steps on average whatever --n-timesteps said; with 8, at most 32k.
N_ENVS = 8


def zoo_train_config(config: TrainConfig, n_envs: int = N_ENVS) -> TrainConfig:
    """A PPO ``config`` reshaped to ``n_envs`` cars with the same rollout size (see
    :data:`N_ENVS`); an off-policy one as it is."""
    if config.algo != "ppo":
        return config
    rollout = config.rollout_size
    if rollout % n_envs:
        raise ValueError(f"the rollout ({rollout} transitions) must split into {n_envs} envs")
    return config.override({"n_envs": n_envs, "ppo.n_steps": rollout // n_envs})


def env_kwargs(config: TrainConfig) -> dict[str, Any] | None:
    """rl-zoo's ``env_kwargs`` for ``config``'s env: ``{"config": the fields it sets apart from
    the task's defaults}`` (a section's changed keys only), the env's ``config`` argument, so
    a train config's ``env: PATH`` travels as its values, not as a path; None where it is the
    task's defaults."""
    changed = _changed(config.env_config().to_dict(), config.task_spec.config_class().to_dict())
    return {"config": changed} if changed else None


def _changed(own: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``own`` that differ from ``defaults``, a section's changed keys only (an
    env config reads a section's missing keys as their defaults)."""
    changed = {}
    for key, value in own.items():
        if isinstance(value, dict) and isinstance(defaults[key], dict):
            if section := _changed(value, defaults[key]):
                changed[key] = section
        elif value != defaults[key]:
            changed[key] = value
    return changed


def _head(config: TrainConfig) -> dict[str, Any]:
    """The keys every entry starts with: the envs, the budget, the policy and the env's kwargs."""
    entry: dict[str, Any] = {
        "n_envs": config.n_envs,
        "n_timesteps": float(config.total_timesteps),
        "policy": policy_class_name(config),
    }
    kwargs = env_kwargs(config)
    if kwargs is not None:
        entry["env_kwargs"] = kwargs
    return entry


def _policy_kwargs(config: TrainConfig) -> str:
    """The ``policy_kwargs`` string rl-zoo evaluates, for ``config``: what
    :func:`~agents.sb3.algorithms.algorithm_kwargs` passes, the mirror of the task included."""
    pol = config.policy
    activation = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[pol.activation]
    divisors = f"features_extractor_kwargs=dict(divisors={policy_divisors(config)})"
    if config.algo != "ppo":
        text = f"dict(net_arch={list(pol.net_arch)}, activation_fn={activation}, "
        text += f"n_critics={config.sac.n_critics}, "
        if config.algo == "tqc":
            text += f"n_quantiles={config.sac.n_quantiles}, "
        return text + divisors + ")"
    text = (
        f"dict(net_arch={list(pol.net_arch)}, activation_fn={activation}, "
        f"log_std_init={pol.log_std_init!r}, ortho_init={pol.ortho_init}"
    )
    if not config.normalize:
        text += ", " + divisors
        if pol.mirror:  # the task's S: MirrorPolicy's default is SimpleCar-v0's 8 entries
            perm, signs = config.task_spec.mirror(config.env_config())
            text += f", mirror=dict(permutation={perm.tolist()}, signs={signs.tolist()})"
    return text + ")"


def rl_zoo_off_policy_hyperparams(config: TrainConfig) -> dict[str, Any]:
    """The rl-baselines3-zoo entry (``configs/rl_zoo/sac.yml``, ``tqc.yml``) of a SAC/TQC
    ``config``: the same hyperparameters, HER, network and env."""
    if config.algo not in OFF_POLICY:
        raise ValueError(f"algo must be sac or tqc, got {config.algo}")
    s = config.sac
    entry = _head(config)
    entry.update(
        {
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
    )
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
    """The rl-baselines3-zoo entry (``configs/rl_zoo/ppo.yml``) equivalent to a PPO ``config``.

    rl-zoo builds its envs with ``make_vec_env`` (a DummyVecEnv of single envs, so it learns
    what this CLI learns, slower), passing them ``env_kwargs``; it imports a dotted
    ``policy`` and evaluates the ``policy_kwargs`` and ``normalize`` strings itself;
    ``lin_<x>`` is its linear schedule. The rollout is cut as ``config`` cuts it: reshape it
    with :func:`zoo_train_config` first for rl-zoo's ``-optimize``.
    """
    if config.algo != "ppo":
        raise ValueError("rl_zoo_hyperparams is PPO's; rl_zoo_off_policy_hyperparams SAC's/TQC's")
    p = config.ppo
    lr: Any = p.learning_rate if p.lr_schedule == "constant" else f"lin_{p.learning_rate!r}"
    entry = _head(config)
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
    entry["policy_kwargs"] = _policy_kwargs(config)
    return entry


def rl_zoo_entry(config: TrainConfig) -> dict[str, Any]:
    """``config``'s rl-zoo entry, as written: PPO's or SAC's/TQC's (no reshaping)."""
    if config.algo == "ppo":
        return rl_zoo_hyperparams(config)
    return rl_zoo_off_policy_hyperparams(config)
