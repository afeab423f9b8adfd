"""The typed configuration of ``simplecar train``, loaded from YAML (``configs/ppo.yaml``).

Frozen dataclasses: :class:`TrainConfig` (the run, whose ``algo`` picks PPO, SAC or TQC),
:class:`PPOConfig` (PPO: every field but ``lr_schedule`` is a ``stable_baselines3.PPO``
argument of the same name), :class:`SACConfig` (SAC and TQC, the same way; TQC's own three
fields are marked), :class:`HerConfig` (``HerReplayBuffer``) and :class:`PolicyConfig` (the
MLP). Only the chosen algorithm's section is used; the others keep their defaults. Each
refuses unknown keys and bad values at construction with a ``ValueError`` naming the field by
its dotted path (``ppo.batch_size``). The defaults are the tuned values; ``configs/ppo.yaml``
(and for SAC ``configs/sac_her.yaml``) is written from them and their settings (agents.shipped).

This module imports neither torch nor SB3, so configs can be checked cheaply.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

from agents.options import option
from simplecar_env.config import EnvConfig, env_reference, resolve_config
from simplecar_env.configfile import ConfigFile
from simplecar_env.settings import section, setting
from simplecar_env.tasks import ENV_ID, GOAL_TASKS, TRAIN_TASK_IDS, task_of
from simplecar_env.validate import echo, flag, integer, number

ACTIVATIONS = ("tanh", "relu")
ALGOS = ("ppo", "sac", "tqc")  # tqc: sb3-contrib's TQC
OFF_POLICY = ("sac", "tqc")
GOAL_SELECTION = ("future", "final", "episode")
LR_SCHEDULES = ("constant", "linear")
DEVICES = ("cpu", "cuda", "auto")
MAX_BUFFER = 1 << 24  # replay buffer transitions: far above 1e5-step runs, bounded for memory
MAX_MODEL_BYTES = 1 << 28  # a model file unpacked: what the loader reads at most (model_io)
# Upper limits: a model file's manifest names its network, and a width of 10**12 would ask for
# memory before any weight is read. Far above what this env needs (64 × 64).
MAX_LAYER_WIDTH = 1024
MAX_LAYERS = 8
MAX_ENVS = 1 << 16  # cars per vector env [cars]
MAX_TORCH_THREADS = 256


def _widths(label: str, value: Any, *, ge: int, le: int) -> tuple[int, ...]:
    """A setting kind: a non-empty list of at most MAX_LAYERS ints in [ge, le]."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"{label} must be a non-empty list of ints, got {echo(value)}")
    if len(value) > MAX_LAYERS:
        raise ValueError(f"{label} has {len(value)} layers, at most {MAX_LAYERS}")
    return tuple(integer(f"{label}[]", width, ge=ge, le=le) for width in value)


def _divisors(label: str, value: Any, *, gt: float) -> tuple[float, ...]:
    """A setting kind: a non-empty list of numbers > gt."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"{label} must be a list of numbers or null, got {echo(value)}")
    return tuple(number(f"{label}[]", v, gt=gt) for v in value)


def _task(label: str, value: Any) -> Any:
    """A setting kind: an env id train knows (``task_of``'s message lists them)."""
    task_of(value)
    return value


def _ent_coef(label: str, value: Any, *, gt: float) -> float | str:
    """A setting kind: a number > gt, or "auto" / "auto_<initial>" as SB3 reads it."""
    if not isinstance(value, str):
        return number(label, value, gt=gt)
    # "auto", or "auto_<initial>" with a finite initial value > 0.
    head, sep, initial = value.partition("_")
    ok = head == "auto" and (not sep or "_" not in initial)
    if ok and sep:
        try:
            ok = math.isfinite(float(initial)) and float(initial) > 0
            ok = ok and initial.strip() == initial
        except ValueError:
            ok = False
    if not ok:
        raise ValueError(
            f"{label} must be a positive number, 'auto' or 'auto_<initial>' "
            f"(e.g. auto_0.1), got {echo(value)}"
        )
    return value


@dataclass(frozen=True)
class PolicyConfig(ConfigFile):
    """The actor-critic: separate actor and critic MLPs.

    SB3's ``MlpPolicy`` when the run uses VecNormalize; otherwise
    :class:`agents.sb3.networks.MirrorPolicy` (``mirror``) or ``ScaledMlpPolicy``, which
    scale the raw observations themselves by ``obs_scale``.
    """

    net_arch: tuple[int, ...] = setting(
        (64, 64), "hidden layer widths, the same for actor and critic", kind=_widths,
        ge=1, le=MAX_LAYER_WIDTH, note=f"at most {MAX_LAYERS} layers", many=True,
    )  # fmt: skip
    activation: str = setting("tanh", "hidden activation", choices=ACTIVATIONS)
    log_std_init: float = setting(0.0, "initial log standard deviation of the Gaussian policy")
    ortho_init: bool = setting(True, "orthogonal initialisation of the weights (SB3's default)")
    mirror: bool = setting(True, "front/back-equivariant MirrorPolicy (needs normalize: false)")
    obs_scale: tuple[float, ...] | None = setting(
        (250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0),
        "without VecNormalize the policy divides the first observation entries by these, the "
        "rest by their bounds (null: every entry by its bound)",
        kind=_divisors, gt=0.0, optional=True, many=True,
    )  # fmt: skip

    _config_name = "TrainConfig.policy"
    _key_prefix = _field_label = "policy."


@dataclass(frozen=True)
class PPOConfig(ConfigFile):
    """PPO hyperparameters; all but ``lr_schedule`` are ``PPO(...)`` arguments of that name."""

    learning_rate: float = setting(
        3.0e-4, "Adam step size (the initial one for a linear schedule)", gt=0.0
    )
    lr_schedule: str = setting(
        "linear", "constant, or linear: decays to 0 at total_timesteps", choices=LR_SCHEDULES
    )
    n_steps: int = setting(64, "steps per env per rollout (n_envs · n_steps a rollout)", ge=1)
    batch_size: int = setting(512, "minibatch size; must divide n_envs · n_steps", ge=2)
    n_epochs: int = setting(10, "passes over each rollout", ge=1)
    gamma: float = setting(0.99, "discount factor (also VecNormalize's)", ge=0.0, le=1.0)
    gae_lambda: float = setting(0.95, "GAE bias/variance trade-off", ge=0.0, le=1.0)
    clip_range: float = setting(0.2, "PPO ratio clipping", gt=0.0)
    ent_coef: float = setting(0.0, "entropy bonus weight", ge=0.0)
    vf_coef: float = setting(0.5, "value loss weight", ge=0.0)
    max_grad_norm: float = setting(0.5, "gradient clipping", gt=0.0)
    target_kl: float | None = setting(
        None, "stop an update early past this KL (null: never)", kind=number, gt=0.0,
        optional=True,
    )  # fmt: skip

    _config_name = "TrainConfig.ppo"
    _key_prefix = _field_label = "ppo."

    def algorithm_kwargs(self) -> dict[str, Any]:
        """The ``PPO(...)`` keyword arguments, with ``learning_rate`` as its schedule."""
        kwargs = asdict(self)
        kwargs.pop("lr_schedule")
        return kwargs


@dataclass(frozen=True)
class SACConfig(ConfigFile):
    """SAC and TQC hyperparameters: ``SAC(...)`` / ``TQC(...)`` arguments of the same name.

    The defaults are SB3's one-car schedule (an update of 256 transitions per env step) with
    the learning rate, ``tau`` and ``gamma`` measured on SimpleCarGoal-v0 with HER (the docs'
    HER ablation); :func:`sac_her_config` batches 32 cars on top of them. ``n_quantiles``,
    ``top_quantiles_to_drop_per_net`` and ``n_critics`` are TQC's (``n_critics`` is SAC's
    too).
    """

    learning_rate: float = setting(1.0e-3, "Adam step size, constant", gt=0.0)
    buffer_size: int = setting(
        200_000, "replay buffer capacity", unit="transitions", ge=1, le=MAX_BUFFER
    )
    learning_starts: int = setting(
        1_000, "random actions before the first update", unit="timesteps", ge=0
    )
    batch_size: int = setting(256, "transitions per gradient step", ge=1)
    tau: float = setting(0.05, "soft target update rate", gt=0.0, le=1.0)
    gamma: float = setting(0.98, "discount factor", ge=0.0, le=1.0)
    train_freq: int = setting(1, "between updates", unit="steps per car", ge=1)
    gradient_steps: int = setting(
        1, "updates each time (-1: as many as steps collected)", ge=1, allow=(-1,), note="or -1"
    )
    ent_coef: float | str = setting(
        "auto", 'entropy weight: a number, "auto" or "auto_<initial>"', kind=_ent_coef, gt=0.0
    )
    n_critics: int = setting(2, "Q networks", ge=1, le=MAX_LAYERS)
    n_quantiles: int = setting(25, "TQC: quantiles per critic", ge=1, le=MAX_LAYER_WIDTH)
    top_quantiles_to_drop_per_net: int = setting(
        2, "TQC: truncated quantiles per critic", ge=0, lt="n_quantiles"
    )

    _config_name = "TrainConfig.sac"
    _key_prefix = _field_label = "sac."

    def __post_init__(self) -> None:
        super().__post_init__()  # every setting, in declaration order
        if self.top_quantiles_to_drop_per_net >= self.n_quantiles:
            raise ValueError(
                f"sac.top_quantiles_to_drop_per_net ({self.top_quantiles_to_drop_per_net}) "
                f"must be below sac.n_quantiles ({self.n_quantiles})"
            )

    def algorithm_kwargs(self, algo: str) -> dict[str, Any]:
        """The ``SAC(...)`` or ``TQC(...)`` keyword arguments (the network's go to the policy)."""
        kwargs = asdict(self)
        for name in ("n_critics", "n_quantiles", "top_quantiles_to_drop_per_net"):
            kwargs.pop(name)
        if algo == "tqc":
            kwargs["top_quantiles_to_drop_per_net"] = self.top_quantiles_to_drop_per_net
        return kwargs


@dataclass(frozen=True)
class HerConfig(ConfigFile):
    """Hindsight Experience Replay: SB3's ``HerReplayBuffer`` for SAC/TQC on a goal task."""

    enabled: bool = setting(False, "relabel with HER (--her); needs a goal-conditioned task")
    n_sampled_goal: int = setting(
        4, "relabelled goals per real one (a fraction 4/5 of each batch)", ge=1, le=64
    )
    goal_selection_strategy: str = setting(
        "future", "which goals relabel a transition", choices=GOAL_SELECTION
    )

    _config_name = "TrainConfig.her"
    _key_prefix = _field_label = "her."


@dataclass(frozen=True)
class TrainConfig(ConfigFile):
    """One ``simplecar train`` run. Loaded from YAML; CLI flags override fields."""

    # SB3 seeds numpy's legacy generator, which takes 32-bit seeds only.
    seed: int = option(
        0, "seeds python, numpy, torch and both envs; same seed, same run", ge=0, le=2**32 - 1
    )
    task: str = option(ENV_ID, f"the env id to train on: {', '.join(TRAIN_TASK_IDS)}", kind=_task)
    algo: str = option("ppo", "the algorithm: ppo, sac, or tqc (sb3-contrib's)", choices=ALGOS)
    total_timesteps: int = option(
        2_000_000, "env steps to train for, summed over the cars", unit="timesteps", ge=1
    )
    n_envs: int = option(
        64, "cars stepped together by the native vector env", unit="cars", ge=1, le=MAX_ENVS
    )
    env: str | dict[str, Any] | None = setting(
        None, "EnvConfig: null (the task's defaults), a YAML path, or a mapping", kind=None,
        cli=False,
    )  # fmt: skip
    ppo: PPOConfig = section(PPOConfig, "stable_baselines3.PPO arguments (algo: ppo)")
    sac: SACConfig = section(SACConfig, "SAC's and TQC's arguments (algo: sac, tqc)")
    her: HerConfig = section(HerConfig, "HER for sac/tqc on a goal task")
    policy: PolicyConfig = section(PolicyConfig, "the network: separate actor and critic MLPs")
    normalize: bool = option(
        False, "VecNormalize the observations (stats saved beside models); false: obs_scale",
        kind=flag,
    )  # fmt: skip
    normalize_reward: bool = option(
        False, "VecNormalize also scales rewards (needs normalize)", kind=flag
    )
    clip_obs: float = option(10.0, "VecNormalize clips normalised observations to ±this", gt=0.0)
    eval_freq: int = option(
        20_000, "how often to evaluate (and at the end)", unit="timesteps", ge=1
    )
    n_eval_episodes: int = option(
        200, "episodes per evaluation, a fixed seed block each time", ge=1, le=MAX_ENVS
    )
    checkpoint_freq: int = option(
        102_400, "how often to checkpoint, at rollout ends", unit="timesteps", ge=1
    )
    device: str = option(
        "cpu", "torch device: cpu (fastest for this MLP), cuda or auto", choices=DEVICES
    )
    torch_threads: int = option(
        1, "torch intra-op threads; fixed so runs are reproducible", ge=1, le=MAX_TORCH_THREADS
    )
    progress_bar: bool = option(True, "show a tqdm/rich progress bar", kind=flag)
    verbose: int = option(0, "SB3 verbosity: 0 quiet, 1 prints a table per rollout", ge=0)

    _file_kind = "train config"
    _field_label = ""  # messages name a top-level field bare: "seed must be in [0, …]"

    def __post_init__(self) -> None:
        # Every declared setting first, in declaration order (seed, task, algo, … verbose):
        # the cross-field rules below read them checked (normalize: "yes" is refused as
        # not a bool, never taken as true by the mirror rule).
        super().__post_init__()
        for name, cls in (("ppo", PPOConfig), ("sac", SACConfig), ("her", HerConfig),
                          ("policy", PolicyConfig)):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, Mapping):
                object.__setattr__(self, name, cls.from_dict(value))
            elif not isinstance(value, cls):
                raise ValueError(f"{name} must be a mapping, got {echo(value)}")
        object.__setattr__(self, "env", env_reference("env", self.env, self.task_spec.config_class))
        obs_dim = self.task_spec.obs_dim(self.env_config())
        goal = self.goal_conditioned
        if self.her.enabled and self.algo not in OFF_POLICY:
            raise ValueError(
                f"her.enabled: true needs algo sac or tqc (HER relabels a replay buffer), "
                f"got algo {self.algo}"
            )
        if self.her.enabled and not goal:
            raise ValueError(
                f"her.enabled: true needs a goal-conditioned task ({', '.join(GOAL_TASKS)}), "
                f"got {self.task}"
            )
        if self.policy.mirror and (goal or self.algo != "ppo"):
            raise ValueError(
                f"policy.mirror: true is PPO's on a Box task; set policy.mirror: false for "
                f"algo {self.algo} on {self.task}"
            )
        if self.normalize and (goal or self.algo != "ppo"):
            raise ValueError(
                f"normalize: true is PPO's on a Box task; algo {self.algo} on {self.task} "
                "scales observations by fixed divisors (policy.obs_scale) instead"
            )
        limit = self.env_config().max_episode_steps
        if self.her.enabled and self.sac.learning_starts < self.n_envs * limit:
            raise ValueError(
                f"her.enabled: true needs sac.learning_starts >= n_envs · max_episode_steps "
                f"({self.n_envs} · {limit} = {self.n_envs * limit}): HER samples only from "
                f"finished episodes, and an episode may last {limit} steps; got "
                f"{self.sac.learning_starts}"
            )
        if self.algo in OFF_POLICY and self.sac.batch_size > self.sac.buffer_size:
            raise ValueError(
                f"sac.batch_size ({self.sac.batch_size}) must not exceed sac.buffer_size "
                f"({self.sac.buffer_size})"
            )
        # SB3's HerReplayBuffer gives each car buffer_size // n_envs rows, samples only
        # finished episodes, and drops a whole episode once its first row is overwritten. With
        # one under way for up to limit - 1 steps, the finished one before it (up to limit
        # steps) survives only if a car's rows hold both: with one row fewer, every car can
        # be left with no finished episode at once, and sampling raises mid-run
        # ("Unable to sample before the end of the first episode"; tests/sb3/
        # test_her_buffer_bound.py trains at the bound and crashes a row below it). A run
        # that never wraps its buffer drops nothing, so that bound is only a wrapping run's,
        # checked where a run starts (:meth:`check_trainable`: a model's manifest of a run
        # that never wrapped stays valid data); every run's buffer holds a whole episode of
        # each car, as before that bound came.
        rows = her_rows_per_car(limit)
        per_car = self.sac.buffer_size // self.n_envs
        if self.her.enabled and per_car < limit:
            raise ValueError(
                f"her.enabled: true needs sac.buffer_size >= n_envs · max_episode_steps "
                f"({self.n_envs} · {limit} = {self.n_envs * limit}): the buffer must hold a "
                f"whole episode of every car (and n_envs · (2 · max_episode_steps - 1) = "
                f"{self.n_envs * rows} in a run that wraps it); got {self.sac.buffer_size}"
            )
        if self.policy.mirror and not self.normalize:
            try:
                self.task_spec.mirror(self.env_config())
            except ValueError as exc:
                raise ValueError(f"policy.mirror: {exc} (or set policy.mirror: false)") from None
        if goal:  # the divisors are the `observation` part's (GoalFeatures)
            obs_dim = dict(self.task_spec.dict_observation)["observation"]
        if self.policy.obs_scale is not None and len(self.policy.obs_scale) > obs_dim:
            part = "observation['observation']" if goal else "observation"
            raise ValueError(
                f"policy.obs_scale has {len(self.policy.obs_scale)} entries; {self.task}'s "
                f"{part} has {obs_dim}"
            )
        if self.normalize_reward and not self.normalize:
            raise ValueError("normalize_reward: true needs normalize: true")
        if self.policy.mirror and self.normalize:
            raise ValueError(
                "policy.mirror: true needs normalize: false (the mirror acts on raw "
                "observations; VecNormalize's mean shift would break its symmetry)"
            )
        size = self.model_bytes()
        if size > MAX_MODEL_BYTES:
            raise ValueError(
                f"policy.net_arch {list(self.policy.net_arch)} with {self.algo}'s networks "
                f"makes a model file of about {size / 2**20:,.0f} MiB, over the "
                f"{MAX_MODEL_BYTES / 2**20:,.0f} MiB a model file may hold to load back; "
                "use fewer or narrower layers (or fewer sac.n_critics)"
            )
        if self.algo != "ppo":
            return
        rollout = self.rollout_size
        if rollout < 2:
            raise ValueError(f"n_envs · ppo.n_steps must be >= 2, got {rollout}")
        if rollout % self.ppo.batch_size:
            raise ValueError(
                f"ppo.batch_size ({self.ppo.batch_size}) must divide n_envs · ppo.n_steps "
                f"({self.n_envs} · {self.ppo.n_steps} = {rollout})"
            )

    # -- derived ----------------------------------------------------------------------------
    def model_bytes(self) -> int:
        """About how large this run's model file is unpacked [bytes]: float32 weights of the
        networks, their targets and Adam's two moments (an upper estimate; the inputs are
        taken as 64 wide)."""

        def floats(outputs: int) -> int:
            dims = [64, *self.policy.net_arch, outputs]
            return sum(a * b + b for a, b in zip(dims, dims[1:], strict=False))

        if self.algo == "ppo":
            return 4 * 3 * (floats(2) + floats(1))  # actor, critic, each with Adam's moments
        quantiles = self.sac.n_quantiles if self.algo == "tqc" else 1
        critics = self.sac.n_critics * (3 + 1) * floats(quantiles)  # + moments, + target
        return 4 * (3 * floats(4) + critics)

    @property
    def task_spec(self) -> Any:
        """The :class:`~simplecar_env.task.Task` trained on."""
        return task_of(self.task)

    @property
    def goal_conditioned(self) -> bool:
        """Whether the task's observation is a goal-conditioned ``Dict`` (SimpleCarGoal-v0)."""
        return bool(self.task_spec.dict_observation)

    def obs_divisors(self) -> list[float]:
        """What the policy divides each observation entry by, without VecNormalize.

        For a goal task, those of the flat observation: its ``observation`` part first.

        ``obs_scale`` entry i divides the field that is entry i of the task's observation
        under its default settings, wherever the run's settings put it; a field it does not
        name goes by its bound. So a recipe stays right when a setting lengthens the
        observation in the middle (SimpleCarTour-v0's ``lookahead`` adds waypoint pairs
        before ``waypoints_left``: ppo_tour.yaml's 11 divisors keep 5.0 for it). An
        ``obs_scale`` longer than that default observation is read against the run's own.
        For every other setting the two layouts agree, entry for entry, and this is the
        positional reading."""
        config = self.env_config()
        task = self.task_spec
        bounds = task.observation_bounds(config)[1].astype(float).tolist()
        given = list(self.policy.obs_scale or ())
        names = task.observation(config).names
        default = task.observation(task.config_class()).names
        by_name = dict(zip(default if len(given) <= len(default) else names, given, strict=False))
        return [by_name.get(name, bound) for name, bound in zip(names, bounds, strict=True)]

    @property
    def rollout_size(self) -> int:
        """Transitions per PPO iteration [timesteps]."""
        return self.n_envs * self.ppo.n_steps

    def env_config(self) -> EnvConfig:
        """The resolved config of the task (an :class:`~simplecar_env.config.EnvConfig`)."""
        return resolve_config(self.env, self.task_spec.config_class)

    def check_trainable(self) -> TrainConfig:
        """``self``, if a run of it can train to ``total_timesteps``; else ``ValueError``.

        What a valid config may still not train: HER with a buffer that the run wraps,
        below ``n_envs · (2 · max_episode_steps - 1)`` (see ``__post_init__``). A model
        trained with such a config loads (its run may have finished: one that never wrapped
        its buffer, or one whose early-ending episodes left a finished episode to sample);
        a fresh run of it, or a resume to more timesteps, is refused before it starts.
        """
        limit = self.env_config().max_episode_steps
        rows = her_rows_per_car(limit)
        per_car = self.sac.buffer_size // self.n_envs
        steps = -(-self.total_timesteps // self.n_envs)  # each car's, the last step included
        if self.her.enabled and per_car < rows and steps > per_car:
            raise ValueError(
                f"her.enabled: true needs sac.buffer_size >= n_envs · (2 · max_episode_steps "
                f"- 1) ({self.n_envs} · {rows} = {self.n_envs * rows}) in a run that wraps its "
                f"buffer: HER samples only finished episodes and drops one once the buffer "
                f"wraps onto it, so each car's share must hold a finished episode of up to "
                f"{limit} steps beside the {limit - 1} of the one under way; this run wraps "
                f"(total_timesteps {self.total_timesteps:,} is {steps:,} steps a car, over its "
                f"{per_car:,} rows); got {self.sac.buffer_size}"
            )
        return self

    def resolved(self) -> TrainConfig:
        """A copy with ``env`` spelled out in full, so a run folder needs no other file."""
        return replace(self, env=self.env_config().to_dict())

    # -- (de)serialisation ------------------------------------------------------------------
    def override(self, updates: Mapping[str, Any]) -> TrainConfig:
        """A copy with ``updates`` applied; keys may be dotted (``"ppo.learning_rate"``).

        An ``env.…`` key sets a field of the task's config: an ``env`` that is null or a path
        is spelled out first (``env.randomize.mass=[0.5, 2]`` on the shipped configs).
        """
        data = self.to_dict()
        if any(k.split(".", 1)[0] == "env" and "." in k for k in updates):
            # Every field spelled out (null, a path or a partial mapping alike), as the task
            # the updates train sees it: --task Tour --set env.x=… keeps Tour's defaults.
            task = task_of(updates.get("task", self.task))
            data["env"] = resolve_config(self.env, task.config_class).to_dict()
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


def her_rows_per_car(max_episode_steps: int) -> int:
    """The rows of SB3's ``HerReplayBuffer`` each car needs (``buffer_size // n_envs``) so
    that one finished episode is always there to sample: the longest finished one and the
    longest one still under way, ``2 · max_episode_steps - 1``."""
    return 2 * max_episode_steps - 1


def sac_her_config() -> TrainConfig:
    """SAC + HER on SimpleCarGoal-v0, what ``configs/sac_her.yaml`` is written from.

    32 cars and 3 gradient steps of 512 after each of their steps: an update per ~11
    transitions where SB3's one-car schedule makes one per transition, which is where the
    time goes (``benchmarks/bench_sac.py``: about 6× plain SB3's steps/s). It reaches the
    same 100 % of the test goals within the 100k steps (docs/guide/tasks.md). HER samples
    only finished episodes, so the random steps before the first update are 32 cars ×
    400 steps, one whole episode each.
    """
    return TrainConfig(
        task="SimpleCarGoal-v0",
        algo="sac",
        total_timesteps=100_000,
        n_envs=32,
        sac=SACConfig(learning_starts=12_800, batch_size=512, gradient_steps=3),
        her=HerConfig(enabled=True),
        policy=PolicyConfig(net_arch=(256, 256), activation="relu", mirror=False),
        eval_freq=5_000,
        checkpoint_freq=10_000,
    )
