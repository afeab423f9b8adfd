"""The typed configuration of ``simplecar train``, loaded from YAML (``configs/ppo.yaml``).

Three frozen dataclasses: :class:`TrainConfig` (the run), :class:`PPOConfig` (the algorithm:
every field but ``lr_schedule`` is a ``stable_baselines3.PPO`` argument of the same name) and
:class:`PolicyConfig` (the MLP). Each refuses unknown keys and bad values at construction with
a ``ValueError`` naming the field by its dotted path (``ppo.batch_size``). The defaults are the
tuned values that ``configs/ppo.yaml`` spells out; a test keeps the two equal.

This module imports neither torch nor SB3, so configs can be checked cheaply.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import yaml

from simplecar_env.configfile import check_keys, load_yaml
from simplecar_env.core import OBS_DIM, OBS_NAMES, EnvConfig, resolve_config

ACTIVATIONS = ("tanh", "relu")
LR_SCHEDULES = ("constant", "linear")
DEVICES = ("cpu", "cuda", "auto")


# ---------------------------------------------------------------------------------------
# Field checks. `name` is the dotted path used in error messages.


def _int(name: str, value: Any, lo: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be an int, got {value!r}")
    if value < lo:
        raise ValueError(f"{name} must be >= {lo}, got {value!r}")


def _float(
    name: str, value: Any, lo: float = 0.0, hi: float = math.inf, *, open_lo: bool = False
) -> None:
    if isinstance(value, str):
        # PyYAML follows YAML 1.1, which reads 3e-4 (no dot) as a string.
        raise ValueError(
            f"{name} must be a number, got the string {value!r} (in YAML write 3.0e-4, not 3e-4)"
        )
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if value < lo or (open_lo and value == lo) or value > hi:
        lo_bracket = "(" if open_lo else "["
        raise ValueError(f"{name} must be in {lo_bracket}{lo}, {hi}], got {value!r}")


def _bool(name: str, value: Any) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")


def _check_keys(cls: type, data: Any, prefix: str) -> None:
    check_keys(
        cls, data, f"TrainConfig.{prefix.rstrip('.')}" if prefix else "TrainConfig", prefix=prefix
    )


# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PolicyConfig:
    """The actor-critic: separate actor and critic MLPs.

    SB3's ``MlpPolicy`` when the run uses VecNormalize; otherwise
    :class:`agents.train_policy.MirrorPolicy` (``mirror``) or ``ScaledMlpPolicy``, which
    scale the raw observations themselves by ``obs_scale``.
    """

    net_arch: tuple[int, ...] = (64, 64)  # hidden layer widths, the same for actor and critic
    activation: str = "tanh"  # hidden activation: "tanh" or "relu"
    log_std_init: float = 0.0  # initial log standard deviation of the Gaussian policy
    ortho_init: bool = True  # orthogonal initialisation of the weights (SB3's default)
    mirror: bool = True  # front/back-equivariant MirrorPolicy (needs normalize: false)
    # Without VecNormalize the policy divides the 8 observations by these (null: their bounds).
    obs_scale: tuple[float, ...] | None = (250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0)

    def __post_init__(self) -> None:
        arch = self.net_arch
        if isinstance(arch, (str, bytes)) or not isinstance(arch, (list, tuple)) or not arch:
            raise ValueError(f"policy.net_arch must be a non-empty list of ints, got {arch!r}")
        for width in arch:
            _int("policy.net_arch[]", width)
        object.__setattr__(self, "net_arch", tuple(arch))
        _choice("policy.activation", self.activation, ACTIVATIONS)
        _float("policy.log_std_init", self.log_std_init, -math.inf)
        _bool("policy.ortho_init", self.ortho_init)
        _bool("policy.mirror", self.mirror)
        if self.obs_scale is not None:
            scale = self.obs_scale
            if isinstance(scale, (str, bytes)) or not isinstance(scale, (list, tuple)):
                raise ValueError(f"policy.obs_scale must be a list of {OBS_DIM} numbers or null")
            if len(scale) != OBS_DIM:
                raise ValueError(
                    f"policy.obs_scale must have {OBS_DIM} entries ({', '.join(OBS_NAMES)}), "
                    f"got {len(scale)}"
                )
            for value in scale:
                _float("policy.obs_scale[]", value, 0.0, open_lo=True)
            object.__setattr__(self, "obs_scale", tuple(float(v) for v in scale))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PolicyConfig:
        _check_keys(cls, data, "policy.")
        return cls(**dict(data))


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters; all but ``lr_schedule`` are ``PPO(...)`` arguments of that name."""

    learning_rate: float = 3.0e-4  # Adam step size (the initial one for a linear schedule)
    lr_schedule: str = "linear"  # "constant", or "linear": decays to 0 at total_timesteps
    n_steps: int = 64  # steps per env per rollout; a rollout holds n_envs · n_steps
    batch_size: int = 512  # minibatch size; must divide n_envs · n_steps
    n_epochs: int = 10  # passes over each rollout
    gamma: float = 0.99  # discount factor (also VecNormalize's, for reward scaling)
    gae_lambda: float = 0.95  # GAE bias/variance trade-off
    clip_range: float = 0.2  # PPO ratio clipping
    ent_coef: float = 0.0  # entropy bonus weight
    vf_coef: float = 0.5  # value loss weight
    max_grad_norm: float = 0.5  # gradient clipping
    target_kl: float | None = None  # stop an update early past this KL (None: never)

    def __post_init__(self) -> None:
        _float("ppo.learning_rate", self.learning_rate, 0.0, open_lo=True)
        _choice("ppo.lr_schedule", self.lr_schedule, LR_SCHEDULES)
        _int("ppo.n_steps", self.n_steps)
        _int("ppo.batch_size", self.batch_size, 2)
        _int("ppo.n_epochs", self.n_epochs)
        _float("ppo.gamma", self.gamma, 0.0, 1.0)
        _float("ppo.gae_lambda", self.gae_lambda, 0.0, 1.0)
        _float("ppo.clip_range", self.clip_range, 0.0, open_lo=True)
        _float("ppo.ent_coef", self.ent_coef)
        _float("ppo.vf_coef", self.vf_coef)
        _float("ppo.max_grad_norm", self.max_grad_norm, 0.0, open_lo=True)
        if self.target_kl is not None:
            _float("ppo.target_kl", self.target_kl, 0.0, open_lo=True)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PPOConfig:
        _check_keys(cls, data, "ppo.")
        return cls(**dict(data))

    def algorithm_kwargs(self) -> dict[str, Any]:
        """The ``PPO(...)`` keyword arguments, with ``learning_rate`` as its schedule."""
        kwargs = asdict(self)
        kwargs.pop("lr_schedule")
        return kwargs


@dataclass(frozen=True)
class TrainConfig:
    """One ``simplecar train`` run. Loaded from YAML; CLI flags override fields."""

    seed: int = 0  # seeds python, numpy, torch and both envs; same seed, same run
    total_timesteps: int = 2_000_000  # env steps to train for, summed over the n_envs cars
    n_envs: int = 64  # cars stepped together by the native vector env
    env: str | dict[str, Any] | None = None  # EnvConfig: YAML path, mapping, or None (defaults)
    ppo: PPOConfig = field(default_factory=PPOConfig)  # the algorithm's hyperparameters
    policy: PolicyConfig = field(default_factory=PolicyConfig)  # the network
    normalize: bool = False  # VecNormalize obs (stats saved beside models); false: obs_scale
    normalize_reward: bool = False  # VecNormalize also scales rewards (needs normalize)
    clip_obs: float = 10.0  # VecNormalize clips normalised observations to ±this
    eval_freq: int = 20_000  # [timesteps] between evaluations (and at the end)
    n_eval_episodes: int = 200  # episodes per evaluation, a fixed seed block each time
    checkpoint_freq: int = 102_400  # [timesteps] between checkpoints, at rollout ends
    device: str = "cpu"  # torch device: "cpu" (fastest for this MLP), "cuda" or "auto"
    torch_threads: int = 1  # torch intra-op threads; fixed so runs are reproducible
    progress_bar: bool = True  # show a tqdm/rich progress bar
    verbose: int = 0  # SB3 verbosity: 0 quiet, 1 prints a table per rollout

    def __post_init__(self) -> None:
        _int("seed", self.seed, 0)
        _int("total_timesteps", self.total_timesteps)
        _int("n_envs", self.n_envs)
        if isinstance(self.ppo, Mapping):
            object.__setattr__(self, "ppo", PPOConfig.from_dict(self.ppo))
        if isinstance(self.policy, Mapping):
            object.__setattr__(self, "policy", PolicyConfig.from_dict(self.policy))
        if not isinstance(self.ppo, PPOConfig):
            raise ValueError(f"ppo must be a mapping, got {self.ppo!r}")
        if not isinstance(self.policy, PolicyConfig):
            raise ValueError(f"policy must be a mapping, got {self.policy!r}")
        if self.env is not None and not isinstance(self.env, (str, os.PathLike, Mapping)):
            raise ValueError(f"env must be a YAML path, a mapping or null, got {self.env!r}")
        if isinstance(self.env, os.PathLike):
            object.__setattr__(self, "env", os.fspath(self.env))
        try:
            self.env_config()
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"env: {exc}") from None
        _bool("normalize", self.normalize)
        _bool("normalize_reward", self.normalize_reward)
        if self.normalize_reward and not self.normalize:
            raise ValueError("normalize_reward: true needs normalize: true")
        if self.policy.mirror and self.normalize:
            raise ValueError(
                "policy.mirror: true needs normalize: false (the mirror acts on raw "
                "observations; VecNormalize's mean shift would break its symmetry)"
            )
        _float("clip_obs", self.clip_obs, 0.0, open_lo=True)
        _int("eval_freq", self.eval_freq)
        _int("n_eval_episodes", self.n_eval_episodes)
        _int("checkpoint_freq", self.checkpoint_freq)
        _choice("device", self.device, DEVICES)
        _int("torch_threads", self.torch_threads)
        _bool("progress_bar", self.progress_bar)
        _int("verbose", self.verbose, 0)
        rollout = self.rollout_size
        if rollout < 2:
            raise ValueError(f"n_envs · ppo.n_steps must be >= 2, got {rollout}")
        if rollout % self.ppo.batch_size:
            raise ValueError(
                f"ppo.batch_size ({self.ppo.batch_size}) must divide n_envs · ppo.n_steps "
                f"({self.n_envs} · {self.ppo.n_steps} = {rollout})"
            )

    # -- derived ----------------------------------------------------------------------------
    @property
    def rollout_size(self) -> int:
        """Transitions per PPO iteration [timesteps]."""
        return self.n_envs * self.ppo.n_steps

    def env_config(self) -> EnvConfig:
        """The resolved :class:`~simplecar_env.core.EnvConfig`."""
        return resolve_config(self.env)

    def resolved(self) -> TrainConfig:
        """A copy with ``env`` spelled out in full, so a run folder needs no other file."""
        return replace(self, env=self.env_config().to_dict())

    # -- (de)serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["policy"]["net_arch"] = list(self.policy.net_arch)
        if self.policy.obs_scale is not None:
            data["policy"]["obs_scale"] = list(self.policy.obs_scale)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrainConfig:
        _check_keys(cls, data, "")
        return cls(**dict(data))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> TrainConfig:
        return load_yaml(cls, path, "train config")

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def override(self, updates: Mapping[str, Any]) -> TrainConfig:
        """A copy with ``updates`` applied; keys may be dotted (``"ppo.learning_rate"``)."""
        data = self.to_dict()
        for key, value in updates.items():
            *parents, leaf = key.split(".")
            node: Any = data
            for i, part in enumerate(parents):
                if not isinstance(node, dict) or not isinstance(node.get(part), dict):
                    raise ValueError(f"{'.'.join(parents[: i + 1])} is not a section to set in")
                node = node[part]
            if leaf not in node:
                section = ".".join(parents)
                where = f"section {section!r}" if section else "the train config"
                raise ValueError(f"unknown key {key!r}; {where} has {sorted(node)}")
            node[leaf] = value
        return TrainConfig.from_dict(data)


def policy_class_name(config: TrainConfig) -> str:
    """The SB3 policy: ``MlpPolicy`` on VecNormalize'd input, else one of agents.train_policy."""
    if config.normalize:
        return "MlpPolicy"
    name = "MirrorPolicy" if config.policy.mirror else "ScaledMlpPolicy"
    return f"agents.train_policy.{name}"


def rl_zoo_hyperparams(config: TrainConfig) -> dict[str, Any]:
    """The rl-baselines3-zoo entry (``configs/rl_zoo/ppo.yml``) equivalent to ``config``.

    rl-zoo builds its envs with ``make_vec_env`` (a DummyVecEnv of single envs, so it learns
    what this CLI learns, slower), imports a dotted ``policy`` and evaluates the
    ``policy_kwargs`` and ``normalize`` strings itself; ``lin_<x>`` is its linear schedule.
    """
    if config.env is not None and config.env_config() != EnvConfig():
        raise ValueError("rl-zoo trains the registered SimpleCar-v0; env must be the default")
    p = config.ppo
    lr: Any = p.learning_rate if p.lr_schedule == "constant" else f"lin_{p.learning_rate!r}"
    activation = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[config.policy.activation]
    pol = config.policy
    policy_kwargs = (
        f"dict(net_arch={list(pol.net_arch)}, activation_fn={activation}, "
        f"log_std_init={pol.log_std_init!r}, ortho_init={pol.ortho_init}"
    )
    if not config.normalize and pol.obs_scale is not None:
        policy_kwargs += f", features_extractor_kwargs=dict(divisors={list(pol.obs_scale)})"
    policy_kwargs += ")"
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
