"""``simplecar play``: drive the car yourself with the arrow keys, beside a policy's ghost.

    simplecar play                                       # SimpleCar-v0 from seed 0
    simplecar play --task SimpleCarTour-v0 --seed 3
    simplecar play --policy ppo                          # race the shipped PPO's ghost
    simplecar play --policy controller:tuned --fps 10    # the tuned law, at half speed

The keys are the env's own map (``env.get_keys_to_action()``, the one
``gymnasium.utils.play.play`` reads too): up = full force forward, down = full force backward
(a brake, then reverse), left / right = full torque to turn left / right; keys combine,
opposite ones cancel, no key = no force and no torque. R restarts the episode (the same
seed: the same start and goal), N goes on to the next seed, Esc or Q (or closing the window)
quits.

With ``--policy SPEC`` (what ``compare`` and ``record`` take: ``controller[:PRESET]``,
``ppo[:PATH]``, …) the policy drives its own copy of the env from the same seed, in lockstep
with yours, and is drawn in your picture as a translucent ghost with its own trail. Under the
view a band says your time and outcome (driving, success, crashed, out of bounds, time up),
the ghost's, and the keys. Each finished episode prints one line::

    seed 0: you: success at 3.45 s | ghost (PPO): success at 2.60 s

The env steps ``--fps`` times a second (default its ``render_fps``, 1/dt: real time). Any
task with a Box action plays, the goal-conditioned ones included. The window is play's own:
the env renders ``rgb_array`` frames (the picture ``human`` mode shows) and play adds the
ghost and the band. Headless (tests), the event source and a tick limit are :func:`play`'s
keywords.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.evaluate import attach_env
from agents.evaluation.specs import PolicySpec, inference_threads, kinds_help, parse_policy_spec
from agents.options import check_seed_range, command, option, pickle_option
from simplecar_env.config import EnvConfig, env_reference, resolve_config
from simplecar_env.settings import check_settings
from simplecar_env.tasks import ENV_ID, TRAIN_TASK_IDS, task_of
from simplecar_env.validate import integer

__all__ = ["MAX_FPS", "EpisodeEnd", "PlayConfig", "PlayResult", "add_arguments", "play", "run"]

MAX_FPS = 1000  # steps per second, at most (pygame's clock resolves 1 ms)
YOU = "you"

# The outcomes, in the words of the band and the printed line.
DRIVING = "driving"
SUCCESS = "success"
CRASHED = "crashed"
OUT_OF_BOUNDS = "out of bounds"
TIME_UP = "time up"
ENDED = "ended"  # a task's termination that is none of the above


@dataclass(frozen=True)
class PlayConfig:
    """One ``simplecar play`` session; every field is a flag."""

    task: str = option(ENV_ID, f"the env id to drive: {', '.join(TRAIN_TASK_IDS)}")
    policy: str | None = option(
        None,
        f"a ghost policy driving its own env from the same seed: {kinds_help()}",
        metavar="SPEC",
    )
    seed: int = option(0, "the first episode's seed (the N key goes on to the next one)", ge=0)
    fps: int | None = option(
        None, "env steps per second (default: the env's render_fps, real time)",
        kind=integer, optional=True, ge=1, le=MAX_FPS,
    )  # fmt: skip
    env: str | None = option(None, "EnvConfig YAML (default: the task's)", metavar="YAML")
    trust_pickle: bool = pickle_option()
    spec: PolicySpec | None = field(init=False, repr=False, compare=False)

    _field_label = "--"  # messages name a field by its flag

    def __post_init__(self) -> None:
        from gymnasium import spaces

        task = task_of(self.task)  # ValueError naming the valid ids
        check_settings(self)
        check_seed_range("--seed", self.seed, 1)
        object.__setattr__(self, "env", env_reference("--env", self.env, task.config_class))
        action_space = task.spaces(self.env_config())[1]
        if not isinstance(action_space, spaces.Box):
            raise ValueError(
                f"task {self.task} has the action space {action_space}; play drives a Box "
                "action (force, torque) only"
            )
        spec = None if self.policy is None else parse_policy_spec(self.policy, self.task)
        object.__setattr__(self, "spec", spec)

    def env_config(self) -> EnvConfig:
        return resolve_config(self.env, task_of(self.task).config_class)


@dataclass(frozen=True)
class EpisodeEnd:
    """How one driver's episode stands: ``outcome`` one of driving, success, crashed, out of
    bounds, time up; ``time`` = steps · dt [s]."""

    label: str
    steps: int
    time: float
    outcome: str

    def __str__(self) -> str:
        where = "at" if self.outcome != DRIVING else "for"
        return f"{self.label}: {self.outcome} {where} {self.time:.2f} s"


@dataclass
class PlayResult:
    """What a session drove: every finished episode's (seed, you, ghost or None), the states
    of every tick (yours and the ghost's), the last band's lines and the last picture."""

    episodes: list[tuple[int, EpisodeEnd, EpisodeEnd | None]] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    ghost_states: list[np.ndarray] = field(default_factory=list)
    band: list[str] = field(default_factory=list)
    frame: np.ndarray | None = None


class _Driver:
    """One env and who drives it: the keys (policy None) or a policy; its episode's end."""

    def __init__(self, env: Any, label: str, dt: float, policy: Any = None) -> None:
        self.env, self.label, self.dt, self.policy = env, label, dt, policy
        self.obs: Any = None
        self.state: Any = None
        self.steps = 0
        self.end: str | None = None

    def reset(self, seed: int) -> None:
        self.obs, _ = self.env.reset(seed=seed)
        if self.policy is not None:
            attach_env(self.policy, self.env)
        self.state, self.steps, self.end = None, 0, None

    def step(self, action: np.ndarray | None = None) -> None:
        if self.end is not None:
            return  # holds its last position
        if action is None:
            action, self.state = self.policy.predict(
                _batch_of_one(self.obs),
                state=self.state,
                episode_start=np.array([self.steps == 0]),
                deterministic=True,
            )
            action = np.asarray(action, dtype=np.float64).reshape(-1)
        self.obs, _, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if terminated or truncated:
            self.end = _outcome(info, truncated and not terminated)

    @property
    def standing(self) -> EpisodeEnd:
        return EpisodeEnd(self.label, self.steps, self.steps * self.dt, self.end or DRIVING)


def _outcome(info: dict[str, Any], truncated: bool) -> str:
    if info.get("is_success"):
        return SUCCESS
    if info.get("collision"):
        return CRASHED
    if info.get("out_of_bounds"):
        return OUT_OF_BOUNDS
    return TIME_UP if truncated else ENDED


def _batch_of_one(obs: Any) -> Any:
    """One observation as a batch of one: ``(1, obs_dim)``, or a goal task's dict of them."""
    if isinstance(obs, dict):
        return {k: v[None] for k, v in obs.items()}
    return obs[None]


def play(
    config: PlayConfig,
    *,
    events: Callable[[int], Iterable[Any]] | None = None,
    max_ticks: int | None = None,
    show: bool = True,
    echo: Callable[[str], Any] = print,
) -> PlayResult:
    """Run a session until quit (or ``max_ticks`` ticks); returns what it drove.

    ``events(tick)`` gives the pygame events of each tick (default ``pygame.event.get()``);
    ``show`` opens the window (under SDL's dummy driver too); ``echo`` prints each finished
    episode's line.
    """
    from simplecar_env import make_env
    from simplecar_env.rendering import Renderer, import_pygame, noop_action

    env_config = config.env_config()
    spec = config.spec
    if spec is not None:  # refused before a window opens or torch is imported
        spec.check(env_config, trust_pickle=config.trust_pickle)
    pg = import_pygame()
    env = make_env(env_config, render_mode="rgb_array", task=config.task)
    dt = env_config.car.dt
    fps = config.fps or int(env.metadata["render_fps"])
    you = _Driver(env, YOU, dt)
    ghost: _Driver | None = None
    painter: Renderer | None = None
    result = PlayResult()
    try:
        if spec is not None:
            policy = spec.load(env_config, trust_pickle=config.trust_pickle)
            label = f"ghost ({spec.label})"
            ghost = _Driver(make_env(env_config, task=config.task), label, dt, policy)
        # Draws the ghost over your frames and the band under them (the same transform).
        painter = Renderer(env_config, "rgb_array", fps, config.task)
        car_radius = getattr(env_config, "car_radius", None)  # the Obstacles task's disk
        keymap = env.unwrapped.get_keys_to_action()
        noop = noop_action()
        relevant = {key for keys in keymap for key in keys}  # the map's keys; others ignored
        size = env_config.screen_size
        lines = 3 if ghost is not None else 2
        window = None
        if show:
            pg.display.init()
            pg.display.set_caption(f"simplecar play: {config.task}")
            window = pg.display.set_mode((size, size + lines * painter.hud_height))
        source = events or (lambda _tick: pg.event.get())
        clock = pg.time.Clock()
        seed = config.seed
        pressed: set[int] = set()
        reported = False

        def start(new_seed: int) -> None:
            nonlocal seed, reported
            seed, reported = new_seed, False
            for driver in (you, ghost):
                if driver is not None:
                    driver.reset(seed)
            assert painter is not None
            painter.reset()  # the ghost's trail

        def report(final: bool) -> None:
            """The episode's line, once: when both are over, or yours is and it is left."""
            nonlocal reported
            if reported or you.end is None:
                return
            if not final and ghost is not None and ghost.end is None:
                return
            reported = True
            theirs = None if ghost is None else ghost.standing
            result.episodes.append((seed, you.standing, theirs))
            echo(f"seed {seed}: " + " | ".join(str(e) for e in (you.standing, theirs) if e))

        start(seed)
        tick = 0
        running = True
        with inference_threads(1):
            while running and (max_ticks is None or tick < max_ticks):
                restart: int | None = None
                for event in source(tick):
                    if event.type == pg.QUIT:
                        running = False
                    elif event.type == pg.KEYDOWN and event.key in (pg.K_ESCAPE, pg.K_q):
                        running = False
                    elif event.type == pg.KEYDOWN and event.key == pg.K_r:
                        restart = seed
                    elif event.type == pg.KEYDOWN and event.key == pg.K_n:
                        restart = seed + 1
                    elif event.type == pg.KEYDOWN:
                        pressed.add(event.key)
                    elif event.type == pg.KEYUP:
                        pressed.discard(event.key)
                if not running:
                    break
                if restart is not None:
                    report(final=True)
                    start(restart)
                else:
                    you.step(keymap.get(tuple(sorted(pressed & relevant)), noop))
                    if ghost is not None:
                        ghost.step()
                    report(final=False)
                result.states.append(env.unwrapped.state)
                frame = env.render()
                if ghost is not None:
                    result.ghost_states.append(ghost.env.unwrapped.state)
                    frame = painter.overlay_ghost(frame, ghost.env.unwrapped.state, car_radius)
                result.band = _band(you, ghost)
                result.frame = np.vstack([frame, painter.status_band(result.band)])
                if window is not None:
                    h, w, _ = result.frame.shape
                    window.blit(pg.image.frombuffer(result.frame.tobytes(), (w, h), "RGB"), (0, 0))
                    pg.display.flip()
                clock.tick(fps)
                tick += 1
        report(final=True)
    finally:
        if painter is not None:
            painter.close()
        env.close()
        if ghost is not None:
            ghost.env.close()
        if show:
            pg.display.quit()
    return result


def _band(you: _Driver, ghost: _Driver | None) -> list[str]:
    lines = [str(you.standing)]
    if ghost is not None:
        lines.append(str(ghost.standing))
    lines.append("arrows drive   R restart   N next seed   Esc/Q quit")
    return lines


add_arguments, run = command(PlayConfig, play)


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["play", *sys.argv[1:]]))
