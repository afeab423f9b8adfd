"""One evaluator for every policy: the control law, a PPO model, anything with ``predict``.

Episode k of an evaluation with seed s is the episode a single env of the task (``SimpleCar-v0``
by default) produces after ``reset(seed=s + k)``: same start, same goal (the same layout),
whoever drives. All episodes run at once as cars of one native vector env, each car driving
exactly one episode, so 1,000 episodes cost about as many batched steps as the longest one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from simplecar_env.config import EnvConfig, EnvConfigLike, resolve_config
from simplecar_env.dynamics import X, Y
from simplecar_env.tasks import ENV_ID, task_of
from simplecar_env.validate import integer
from simplecar_env.vector import vector_env_class

__all__ = [
    "EvalResult",
    "OnGoalTask",
    "Policy",
    "attach_env",
    "evaluate",
    "mean_time_to_goal",
]


class Policy(Protocol):
    """What SB3 models expose (``PolicyPredictor``); every policy here implements it.

    A memoryless policy subclasses this and writes only :meth:`act`; it inherits this
    ``predict``, which ignores ``state`` and ``episode_start`` and returns no state.
    """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return self.act(observation, deterministic), None

    def act(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The env action for one observation or a batch ``(N, obs_dim)``."""
        raise NotImplementedError


class OnGoalTask(Policy):
    """A Box task's policy driving that task's goal-conditioned form (SimpleCarGoal-v0 for
    SimpleCar-v0: :data:`~simplecar_env.tasks.GOAL_BASE`).

    The goal task's ``obs["observation"]`` is the Box task's observation, and its episodes
    are the Box task's (same starts, same goals), so the law and PPO drive it unchanged from
    that part: this is how ``compare`` sets them beside SAC + HER on the same seeded goals.
    Attributes other than ``predict`` are the wrapped policy's.
    """

    def __init__(self, base: Any) -> None:
        self.base = base

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if isinstance(observation, dict):
            observation = observation["observation"]
        return self.base.predict(observation, state, episode_start, deterministic)

    def act(self, observation: Any, deterministic: bool = True) -> np.ndarray:
        return self.predict(observation, deterministic=deterministic)[0]

    def __getattr__(self, name: str) -> Any:
        if name == "base":  # not set yet (unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.base, name)

    def __repr__(self) -> str:
        return f"OnGoalTask({self.base!r})"


def attach_env(policy: Any, env: Any) -> None:
    """Hand ``env`` (just reset) to a privileged policy, one with ``attach(env)``: the
    planner (:class:`~agents.policies.mpc.Planner`) reads the cars' true state from it. Every
    driver of policies (the evaluator, ``record``, ``play``) calls this after each reset."""
    attach = getattr(policy, "attach", None)
    if attach is not None:
        attach(env)


def mean_time_to_goal(time: Any, success: Any) -> float:
    """The mean of ``time`` over the successful episodes (NaN if none succeeded).

    Pass episode times [s], or episode lengths [steps] for a mean in steps.
    """
    ok = np.asarray(success, dtype=bool)
    return float(np.mean(np.asarray(time)[ok])) if ok.any() else float("nan")


@dataclass(frozen=True)
class EvalResult:
    """Per-episode outcomes, each an ``(episodes,)`` array, plus optional trajectories."""

    seed: int
    success: np.ndarray  # reached the goal (bool)
    out_of_bounds: np.ndarray  # left the arena (bool)
    steps: np.ndarray  # steps until the episode ended (int)
    time: np.ndarray  # steps · dt [s]
    returns: np.ndarray  # undiscounted episode return
    path_length: np.ndarray  # distance driven [cm]
    straight_line: np.ndarray  # the route: start to goal, a tour's through its waypoints [cm]
    final_distance: np.ndarray  # distance to the goal when it ended [cm]
    control_effort: np.ndarray  # mean ‖u‖² of the normalised, clipped action
    starts: np.ndarray  # (episodes, 5) start states
    goals: np.ndarray  # (episodes, 2): the first target (a tour's first waypoint)
    trajectories: np.ndarray | None = None  # (episodes, max_steps + 1, 2) positions, NaN-padded
    task: str = ENV_ID  # the env id
    collision: np.ndarray | None = None  # touched an obstacle (bool; None: the task has none)
    layouts: np.ndarray | None = None  # (episodes, ...) the task's extra start columns

    @property
    def episodes(self) -> int:
        return len(self.success)

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success))

    @property
    def mean_time_to_goal(self) -> float:
        """Mean time over successful episodes [s] (NaN if none succeeded)."""
        return mean_time_to_goal(self.time, self.success)


def evaluate(
    policy: Policy,
    episodes: int = 1000,
    seed: int = 0,
    config: EnvConfigLike = None,
    *,
    max_episode_steps: int | None = None,
    record_trajectories: bool = False,
    batch_size: int = 1000,
    task: str = ENV_ID,
) -> EvalResult:
    """Run ``episodes`` deterministic episodes of ``policy``; episode k uses seed ``seed + k``.

    Args:
        policy: anything with SB3's ``predict(obs, state, episode_start, deterministic)``,
            called on ``(n, obs_dim)`` observation batches (a goal task's: a dict of them).
        episodes: how many episodes.
        seed: the first episode's seed.
        config: the env config (default: SimpleCar-v0's).
        max_episode_steps: truncation (default: the config's).
        record_trajectories: also keep every car's (x, y) path.
        batch_size: cars stepped together (memory bound only; results do not depend on it).
        task: the env id (default SimpleCar-v0).
    """
    episodes = integer("episodes", episodes, ge=1)
    cfg = resolve_config(config, task_of(task).config_class)
    limit = cfg.max_episode_steps if max_episode_steps is None else max_episode_steps
    parts = [
        _evaluate_batch(
            policy, seed + lo, min(batch_size, episodes - lo), cfg, limit, record_trajectories, task
        )
        for lo in range(0, episodes, batch_size)
    ]
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k != "trajectories"}
    traj = None
    if record_trajectories:
        width = max(p["trajectories"].shape[1] for p in parts)
        traj = np.concatenate(
            [
                np.pad(
                    p["trajectories"],
                    ((0, 0), (0, width - p["trajectories"].shape[1]), (0, 0)),
                    constant_values=np.nan,
                )
                for p in parts
            ]
        )
    return EvalResult(seed=seed, trajectories=traj, task=task, **merged)


def _evaluate_batch(
    policy: Policy, seed: int, n: int, cfg: EnvConfig, limit: int, record: bool, task: str
) -> dict[str, np.ndarray]:
    env = vector_env_class(task)(n, max_episode_steps=limit, config=cfg)
    obs, info = env.reset(seed=seed)
    attach_env(policy, env)
    # A policy that can skip cars (the planner) drives only those still in their episode.
    drive_only = getattr(policy, "drive_only", None)
    starts, goals = env.states, env.goals
    route = env.task.route(env._cars)
    layouts = env._cars[:, goals.shape[1] + starts.shape[1] :].copy()  # the task's columns
    has_collision = "collision" in env.task.outputs.flags.names
    collision = np.zeros(n, dtype=bool)
    action_dim = int(np.prod(env.single_action_space.shape or (2,)))
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    out = np.zeros(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    returns = np.zeros(n)
    path = np.zeros(n)
    effort = np.zeros(n)
    final_distance = info["distance"].copy()
    positions = [starts[:, [X, Y]].copy()] if record else []
    episode_start = np.ones(n, dtype=bool)
    state = None
    prev = starts[:, [X, Y]].copy()
    while active.any():
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        action = np.asarray(action, dtype=np.float64).reshape(n, action_dim)
        episode_start = np.zeros(n, dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        pos = env.states[:, [X, Y]]
        a = np.clip(action, -1.0, 1.0)
        # Only cars still in their first episode count; the rest are autoresetting.
        steps[active] += 1
        returns[active] += reward[active]
        path[active] += np.hypot(*(pos - prev)[active].T)
        effort[active] += np.sum(a[active] ** 2, axis=1)
        final_distance[active] = info["distance"][active]
        success[active] = info["is_success"][active]
        out[active] = info["out_of_bounds"][active]
        if has_collision:
            collision[active] = info["collision"][active]
        if record:
            positions.append(np.where(active[:, None], pos, np.nan))
        prev = pos
        active &= ~(terminated | truncated)
        if drive_only is not None:
            drive_only(active)
    result = {
        "success": success,
        "out_of_bounds": out,
        "steps": steps,
        "time": steps * cfg.car.dt,
        "returns": returns,
        "path_length": path,
        "straight_line": route,
        "final_distance": final_distance,
        "control_effort": effort / np.maximum(steps, 1),
        "starts": starts,
        "goals": goals,
        "layouts": layouts,
    }
    if has_collision:
        result["collision"] = collision
    if record:
        result["trajectories"] = np.stack(positions, axis=1)
    return result
