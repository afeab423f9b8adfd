"""An actor-critic policy that knows the car can drive backwards as well as forwards.

SimpleCar-v0 has an exact front/back symmetry. Turn the car by π and negate its speed and it
occupies the same place and moves the same way; negate the force too and it keeps doing so:

    S(x, y, cos θ, sin θ, v, ω, dx, dy) = (x, y, −cos θ, −sin θ, −v, ω, −dx, −dy)
    A(f, τ) = (−f, τ)

(θ' = θ + π, v' = −v, f' = −f, ω' = ω, τ' = τ in the Euler step of
:func:`simplecar_env.dynamics.integrate` gives the same position, and the reward depends only
on the distance and ‖u‖²). So there is an optimal policy with π(S o) = A π(o), and such a
policy is fixed by what it does when the goal is ahead (dx ≥ 0). :class:`MirrorPolicy` is
SB3's ``MlpPolicy`` made exactly equivariant that way: an observation with the goal behind is
mirrored by S before the networks see it and the action comes back through A. The networks
only ever learn to drive to goals in front; driving backwards to goals behind comes for free.

A plain MLP finds the forward-only solution first and keeps it: it turns round for goals
behind, about 0.25 s slower than reversing to them. This is the policy-class fix for that
local optimum; nothing about the environment or the reward changes.

The mirror must act on raw observations (VecNormalize's mean shift would break it), so the
policy scales them itself by fixed constants, the observation-space bounds.

The goal-conditioned tasks' networks (PPO's :class:`GoalPolicy`, SAC's and TQC's
``Goal*Policy``) read the ``Dict`` observation through :class:`GoalFeatures`, which
recomputes the goal offset from the (possibly relabelled) goals; the ``Scaled*Policy``
classes are SAC's and TQC's on the Box tasks.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from sb3_contrib.tqc.policies import TQCPolicy
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.sac.policies import SACPolicy

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import ACTION_DIM, FORCE
from simplecar_env.kernel import OBS_COS, OBS_DIM, OBS_GOAL_DX, OBS_SIN, base_mirror, mirror_signs

# The components A negates (S's are the kit's: kernel.MIRRORED_OBS and each task's mirror).
MIRRORED_ACTION = (FORCE,)


def mirror_observation(obs: np.ndarray) -> np.ndarray:
    """S on SimpleCar-v0's observation: the same situation seen by the car turned round
    (numpy, any leading axes). A task's own S is its :attr:`~simplecar_env.task.Task.mirror`."""
    return obs * mirror_signs(OBS_DIM)


def mirror_action(action: np.ndarray) -> np.ndarray:
    """A: the action that does in the mirrored situation what ``action`` does here."""
    return action * mirror_signs(ACTION_DIM, MIRRORED_ACTION)


class ScaledObservation(BaseFeaturesExtractor):
    """Observations divided by fixed positive divisors (default: the space's bounds).

    A scaling without a shift, so it commutes with the mirror's sign flips.
    """

    scale: th.Tensor

    def __init__(self, observation_space: gym.spaces.Box, divisors: Any = None) -> None:
        super().__init__(observation_space, features_dim=int(np.prod(observation_space.shape)))
        if divisors is None:
            divisors = observation_space.high
        div = np.asarray(divisors, dtype=np.float32).reshape(-1)
        if div.shape != (self.features_dim,) or not np.all(np.isfinite(div)) or np.any(div <= 0):
            raise ValueError(
                f"ScaledObservation needs {self.features_dim} finite, positive divisors, "
                f"got {divisors!r}"
            )
        self.register_buffer("scale", th.as_tensor(1.0 / div))

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.flatten(observations, start_dim=1) * self.scale


class ScaledMlpPolicy(ActorCriticPolicy):
    """SB3's MlpPolicy on observations scaled by :class:`ScaledObservation`, for raw inputs.

    What a run without VecNormalize trains; ``features_extractor_kwargs={"divisors": [...]}``
    sets the scaling.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", ScaledObservation)
        super().__init__(*args, **kwargs)


class MirrorPolicy(ScaledMlpPolicy):
    """:class:`ScaledMlpPolicy`, exactly equivariant under the car's front/back symmetry S, A.

    Takes the ``MlpPolicy`` arguments. The action distribution must be a diagonal Gaussian
    (no gSDE). Use it on raw, unnormalised observations.
    """

    _obs_sign: th.Tensor
    _obs_perm: th.Tensor
    _act_sign: th.Tensor

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box,
                 *args: Any, mirror: dict[str, Any] | None = None,
                 **kwargs: Any) -> None:  # fmt: skip
        """``mirror``: S for the task, ``{"permutation": [...], "signs": [...]}`` (its
        :attr:`~simplecar_env.task.Task.mirror`, ``obs[..., permutation] * signs``); default
        SimpleCar-v0's, for its (8,) observation."""
        if mirror is None:
            perm, signs = base_mirror(EnvConfig())
        else:
            perm = np.asarray(mirror["permutation"], dtype=np.int64)
            signs = np.asarray(mirror["signs"], dtype=np.float32)
        size = perm.shape[0]
        if (
            observation_space.shape != (size,)
            or signs.shape != (size,)
            or sorted(perm.tolist()) != list(range(size))
            or action_space.shape != (ACTION_DIM,)
        ):
            raise ValueError(
                f"MirrorPolicy's mirror (a permutation and signs of {size} entries) does not fit "
                f"the spaces {observation_space.shape} → {action_space.shape}"
            )
        if kwargs.get("use_sde"):
            raise ValueError("MirrorPolicy does not support gSDE")
        super().__init__(observation_space, action_space, *args, **kwargs)
        self._mirror = {"permutation": perm.tolist(), "signs": signs.tolist()}
        self.register_buffer("_obs_sign", th.as_tensor(signs))
        # Not in the state dict: it follows from the task, and files before it lack it.
        self.register_buffer("_obs_perm", th.as_tensor(perm), persistent=False)
        self.register_buffer("_act_sign", th.as_tensor(mirror_signs(ACTION_DIM, MIRRORED_ACTION)))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        # SB3's policy.save/load rebuild the policy from these: the task's mirror with them.
        return {**super()._get_constructor_parameters(), "mirror": self._mirror}

    def _canonical(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """(obs with the goal ahead, the action flip that undoes it), row by row."""
        if not isinstance(obs, th.Tensor):
            raise TypeError("MirrorPolicy takes Box observations, not dicts")
        behind = (obs[:, OBS_GOAL_DX] < 0).unsqueeze(1)
        obs = th.where(behind, obs[:, self._obs_perm] * self._obs_sign, obs)
        flip = th.where(behind, self._act_sign, th.ones_like(self._act_sign))
        return obs, flip

    def forward(
        self, obs: th.Tensor, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        obs, flip = self._canonical(obs)
        actions, values, log_prob = super().forward(obs, deterministic)
        # A is an isometry: the mirrored action has the same log-probability.
        return actions * flip, values, log_prob

    def evaluate_actions(
        self, obs: PyTorchObs, actions: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        obs, flip = self._canonical(obs)
        return super().evaluate_actions(obs, actions * flip)

    def get_distribution(self, obs: PyTorchObs) -> Distribution:
        obs, flip = self._canonical(obs)
        canonical = super().get_distribution(obs)
        mean = canonical.distribution.mean  # type: ignore[union-attr]
        return self.action_dist.proba_distribution(mean * flip, self.log_std)  # type: ignore[call-arg]

    def predict_values(self, obs: PyTorchObs) -> th.Tensor:
        return super().predict_values(self._canonical(obs)[0])


# -- goal-conditioned tasks and off-policy algorithms ------------------------------------


class GoalFeatures(BaseFeaturesExtractor):
    """The goal-conditioned ``Dict`` observation as the Box task's, the goal offset recomputed.

    SimpleCarGoal-v0's ``observation`` is SimpleCar-v0's (x, y, cos θ, sin θ, v, ω, dx, dy),
    whose goal offset (dx, dy) points at the episode's goal. HER replaces ``desired_goal``
    with a goal the car reached later, and leaves ``observation`` as it was: a network that
    read (dx, dy) would be told two different goals. So this extractor drops them and
    computes the offset from the goals it is given, in the car's frame, as the env does::

        (dx, dy) = R(−θ) · (desired_goal − achieved_goal)[:2]

    and for SimpleCarArriveGoal-v0 also the speed error (g_v − a_v). Every entry is divided
    by a fixed divisor (``divisors``: those of the Box task's 8 entries, default their bounds;
    the speed error by the speed bound): a function of the given goals only, so relabelled
    transitions are seen exactly as real ones with that goal.
    """

    scale: th.Tensor

    def __init__(self, observation_space: gym.spaces.Dict, divisors: Any = None) -> None:
        parts = getattr(observation_space, "spaces", None)
        if not isinstance(parts, dict) or set(parts) != {"observation", "achieved_goal",
                                                         "desired_goal"}:  # fmt: skip
            raise ValueError(
                "GoalFeatures takes a goal-conditioned Dict(observation, achieved_goal, "
                f"desired_goal) space, got {observation_space}"
            )
        obs_space, goal_space = parts["observation"], parts["desired_goal"]
        self.goal_size = int(goal_space.shape[0])
        if obs_space.shape[0] < OBS_DIM or self.goal_size not in (2, 3):
            raise ValueError(f"GoalFeatures: unexpected goal-conditioned space {observation_space}")
        self.extra = int(obs_space.shape[0]) - OBS_DIM  # entries after the goal offset (rays)
        width = OBS_DIM + self.extra + (self.goal_size - 2)
        super().__init__(observation_space, features_dim=width)
        high = np.asarray(obs_space.high, dtype=np.float32)
        div = high.copy() if divisors is None else np.asarray(divisors, dtype=np.float32)
        if div.shape == (OBS_DIM,) and self.extra:
            div = np.concatenate([div, high[OBS_DIM:]])
        speed = np.asarray(goal_space.high, dtype=np.float32)[2:]
        div = np.concatenate([div.reshape(-1), speed])
        if div.shape != (width,) or not np.all(np.isfinite(div)) or np.any(div <= 0):
            raise ValueError(
                f"GoalFeatures needs {OBS_DIM + self.extra} finite, positive divisors, "
                f"got {divisors!r}"
            )
        self.register_buffer("scale", th.as_tensor(1.0 / div))

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:  # type: ignore[override]
        obs = observations["observation"]
        achieved, desired = observations["achieved_goal"], observations["desired_goal"]
        gap = desired - achieved
        c, s = obs[:, OBS_COS], obs[:, OBS_SIN]
        dx = c * gap[:, 0] + s * gap[:, 1]
        dy = c * gap[:, 1] - s * gap[:, 0]
        parts = [obs[:, :OBS_GOAL_DX], dx[:, None], dy[:, None], obs[:, OBS_DIM:], gap[:, 2:]]
        return th.cat(parts, dim=1) * self.scale


class GoalPolicy(ActorCriticPolicy):
    """PPO's actor-critic on a goal-conditioned task, through :class:`GoalFeatures`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", GoalFeatures)
        super().__init__(*args, **kwargs)


class ScaledSACPolicy(SACPolicy):
    """SB3's SAC ``MlpPolicy`` on raw observations scaled by :class:`ScaledObservation`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", ScaledObservation)
        super().__init__(*args, **kwargs)


class GoalSACPolicy(SACPolicy):
    """SB3's SAC policy on a goal-conditioned task, through :class:`GoalFeatures`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", GoalFeatures)
        super().__init__(*args, **kwargs)


class ScaledTQCPolicy(TQCPolicy):
    """sb3-contrib's TQC ``MlpPolicy`` on raw observations scaled by :class:`ScaledObservation`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", ScaledObservation)
        super().__init__(*args, **kwargs)


class GoalTQCPolicy(TQCPolicy):
    """sb3-contrib's TQC policy on a goal-conditioned task, through :class:`GoalFeatures`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", GoalFeatures)
        super().__init__(*args, **kwargs)


def policy_class(name: str) -> type[BasePolicy]:
    """The class of a :data:`~agents.sb3.algorithms.POLICY_CLASSES` name: the one allowlist."""
    classes: dict[str, type[BasePolicy]] = {
        "MlpPolicy": ActorCriticPolicy,
        "agents.sb3.networks.MirrorPolicy": MirrorPolicy,
        "agents.sb3.networks.ScaledMlpPolicy": ScaledMlpPolicy,
        "agents.sb3.networks.GoalPolicy": GoalPolicy,
        "agents.sb3.networks.ScaledSACPolicy": ScaledSACPolicy,
        "agents.sb3.networks.GoalSACPolicy": GoalSACPolicy,
        "agents.sb3.networks.ScaledTQCPolicy": ScaledTQCPolicy,
        "agents.sb3.networks.GoalTQCPolicy": GoalTQCPolicy,
    }
    if name not in classes:
        raise ValueError(f"policy {name!r} is not one of {sorted(classes)}")
    return classes[name]
