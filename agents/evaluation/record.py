"""``simplecar record``: policy rollouts rendered to MP4 (or GIF), one policy or two side by side.

    simplecar record --policy ppo --episodes 3 --out results/run.mp4
    simplecar record --policy controller --side-by-side ppo --out results/duel.mp4

Episode k is ``reset(seed=seed + k)``, so ``--seed 0`` shows the first episodes of
``simplecar compare --seed 0`` (and ``--seed 17 --episodes 1`` its episode 17). Each episode
contributes its reset frame and one frame per step, the final one included; episodes follow
each other with no frame carried over. With ``--side-by-side`` a second policy drives its own
env from the same seed (same start, same goal) in lockstep; the one that finishes first holds
its last frame until the other is done, so the halves stay in sync. Under each view a band
names the policy and, once its episode ended, how it ended.

The video plays in real time: ``render_fps`` = 1/dt frames per second (20 by default). MP4
goes through imageio-ffmpeg (libx264, yuv420p); ``.gif`` through Pillow with one global
palette. The file appears complete or not at all: both write an exclusively created temporary
file of unpredictable name beside it (:mod:`agents.atomic`), then ``os.replace`` it into place.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_open, atomic_path
from agents.evaluate import attach_env
from agents.evaluation.specs import (
    PolicySpec,
    inference_threads,
    kinds_help,
    parse_policy_spec,
    unique_labels,
)
from agents.options import (
    check_output_path,
    check_seed_range,
    command,
    option,
    pickle_option,
    probe_folder,
)
from agents.outputs import check_file_fresh, overwrite_option
from simplecar_env.config import EnvConfig, env_reference, resolve_config
from simplecar_env.settings import check_settings
from simplecar_env.tasks import ENV_ID, TASK_IDS, task_of
from simplecar_env.validate import echo

__all__ = [
    "BAND_HEIGHT",
    "EpisodeOutcome",
    "RecordConfig",
    "Recorder",
    "add_arguments",
    "record",
    "run",
    "write_gif",
    "write_mp4",
]

BAND_HEIGHT = 32  # label band under each view [px]; a multiple of 16 keeps frames codec-sized
BAND_COLOR = (40, 40, 40)
BAND_TEXT = (240, 240, 240)
BAND_MUTED = (175, 175, 175)
SEAM_COLOR = (40, 40, 40)
VIDEO_SUFFIXES = (".mp4", ".gif")


@dataclass(frozen=True)
class EpisodeOutcome:
    """How one policy's episode ended."""

    label: str
    seed: int
    steps: int  # env steps until it ended
    time: float  # steps · dt [s]
    success: bool  # reached the goal
    out_of_bounds: bool  # left the arena (else: truncated if not success)
    collision: bool = False  # touched an obstacle

    @property
    def status(self) -> str:
        if self.success:
            return f"goal in {self.time:.2f} s"
        if self.collision:
            return f"hit an obstacle at {self.time:.2f} s"
        if self.out_of_bounds:
            return f"left the arena at {self.time:.2f} s"
        return f"timed out at {self.time:.2f} s"


class Recorder:
    """Drives one env per policy in lockstep and yields composite rgb frames.

    Args:
        policies: ``(label, policy)`` pairs; each policy has SB3's ``predict``.
        config: the env config (every env gets the same one).
        task: the env id (default SimpleCar-v0).
    """

    def __init__(
        self, policies: Sequence[tuple[str, Any]], config: EnvConfig, task: str = ENV_ID
    ) -> None:
        from simplecar_env import make_env

        if not policies:
            raise ValueError("Recorder needs at least one policy")
        self.labels = [label for label, _ in policies]
        self.policies = [policy for _, policy in policies]
        self.config = config
        self.envs = [make_env(config, render_mode="rgb_array", task=task) for _ in policies]
        self.fps = int(self.envs[0].metadata["render_fps"])
        self.outcomes: list[list[EpisodeOutcome]] = []  # one list per episode, one per policy
        self._font: Any = None
        self._pg: Any = None
        self._bands: dict[tuple[str, str, int], np.ndarray] = {}

    @property
    def frame_shape(self) -> tuple[int, int, int]:
        """(H, W, 3) of every frame this recorder yields."""
        size = self.config.screen_size
        return size + BAND_HEIGHT, size * len(self.envs), 3

    def episode(self, seed: int) -> Iterator[np.ndarray]:
        """The frames of one episode from ``reset(seed=seed)``: the reset frame, then one per step.

        When the generator is exhausted, :attr:`outcomes` holds this episode's outcomes.
        """
        n = len(self.envs)
        obs: list[np.ndarray] = []
        frames: list[np.ndarray] = []
        for env, policy in zip(self.envs, self.policies, strict=True):
            o, _ = env.reset(seed=seed)  # the renderer drops the last episode's trail here
            attach_env(policy, env)
            obs.append(o)
            frames.append(env.render())
        states: list[Any] = [None] * n
        done = [False] * n
        outcomes: list[EpisodeOutcome | None] = [None] * n
        steps = [0] * n
        yield self._compose(frames, seed, outcomes)
        while not all(done):
            for i, env in enumerate(self.envs):
                if done[i]:
                    continue  # holds its last frame
                action, states[i] = self.policies[i].predict(
                    _batch_of_one(obs[i]),
                    state=states[i],
                    episode_start=np.array([steps[i] == 0]),
                    deterministic=True,
                )
                o, _, terminated, truncated, info = env.step(
                    np.asarray(action, dtype=np.float64).reshape(-1)
                )
                obs[i] = o
                steps[i] += 1
                frames[i] = env.render()
                if terminated or truncated:
                    done[i] = True
                    outcomes[i] = EpisodeOutcome(
                        label=self.labels[i],
                        seed=seed,
                        steps=steps[i],
                        time=steps[i] * self.config.car.dt,
                        success=bool(info["is_success"]),
                        out_of_bounds=bool(info["out_of_bounds"]),
                        collision=bool(info.get("collision", False)),
                    )
            yield self._compose(frames, seed, outcomes)
        self.outcomes.append([o for o in outcomes if o is not None])

    # -- drawing the bands ------------------------------------------------------------------
    def _compose(
        self,
        frames: list[np.ndarray],
        seed: int,
        outcomes: Sequence[EpisodeOutcome | None],
    ) -> np.ndarray:
        size = self.config.screen_size
        out = np.empty(self.frame_shape, dtype=np.uint8)
        for i, frame in enumerate(frames):
            x0 = i * size
            out[:size, x0 : x0 + size] = frame
            outcome = outcomes[i]
            status = outcome.status if outcome else f"seed {seed}"
            out[size:, x0 : x0 + size] = self._band(self.labels[i], status, size)
        for i in range(1, len(frames)):  # a dark seam between the views
            out[:, i * size - 1 : i * size + 1] = SEAM_COLOR
        return out

    def _band(self, label: str, status: str, width: int) -> np.ndarray:
        key = (label, status, width)
        if key not in self._bands:  # a band changes once an episode, when it ends
            self._bands[key] = self._draw_band(label, status, width)
        return self._bands[key]

    def _draw_band(self, label: str, status: str, width: int) -> np.ndarray:
        if self._pg is None:
            from simplecar_env.rendering import import_pygame

            self._pg = import_pygame()
            self._pg.font.init()
            self._font = self._pg.font.Font(None, 22 if width >= 384 else 18)
        pg = self._pg
        surf = pg.Surface((width, BAND_HEIGHT))
        surf.fill(BAND_COLOR)
        name = self._font.render(label, True, BAND_TEXT, BAND_COLOR)
        right = self._font.render(status, True, BAND_MUTED, BAND_COLOR)
        y = (BAND_HEIGHT - name.get_height()) // 2
        surf.blit(name, (8, y))
        surf.blit(right, (max(8 + name.get_width() + 12, width - right.get_width() - 8), y))
        return np.frombuffer(pg.image.tobytes(surf, "RGB"), dtype=np.uint8).reshape(
            BAND_HEIGHT, width, 3
        )

    def close(self) -> None:
        for env in self.envs:
            env.close()


# ---------------------------------------------------------------------------------------
# Writers. Both go through agents.atomic: a temp file created exclusively under an
# unpredictable name in the target folder, then os.replace'd into place, so a link planted in
# a shared output folder is never written through.


def write_mp4(path: str | os.PathLike[str], frames: Iterator[np.ndarray], fps: int) -> int:
    """Stream ``frames`` to an H.264 MP4 at ``fps``; returns the number of frames written."""
    try:
        import imageio.v2 as imageio
    except ImportError as exc:  # pragma: no cover - only without the extra
        raise ImportError(
            "writing MP4 needs imageio and imageio-ffmpeg: pip install 'simplecar[video]'"
        ) from exc
    path = Path(path)
    count = 0
    # ffmpeg picks the container from the name, so the temp file keeps the real suffix; it
    # exists (empty, ours) before ffmpeg opens it, and ffmpeg overwrites it (-y).
    with atomic_path(path, suffix=path.suffix) as tmp:
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            fps=fps,
            codec="libx264",
            macro_block_size=16,
            pixelformat="yuv420p",
            ffmpeg_log_level="error",
        )
        try:
            for frame in frames:
                writer.append_data(frame)
                count += 1
        finally:
            writer.close()
    return count


def write_gif(
    path: str | os.PathLike[str],
    frames: Sequence[np.ndarray],
    fps: float | None = None,
    *,
    durations: Sequence[float] | None = None,
    colors: int = 64,
) -> int:
    """Write ``frames`` as a looping GIF with one palette for all frames; returns the count.

    Each frame lasts ``1/fps``, or ``durations[i]`` milliseconds. A shared palette and no
    dithering: the frames are flat colours, so this stays small and free of the per-frame
    palette flicker of GIF encoders' defaults.
    """
    from PIL import Image

    if not frames:
        raise ValueError("write_gif needs at least one frame")
    if durations is None:
        if fps is None or not fps > 0:
            raise ValueError(f"write_gif needs fps > 0 or durations, got fps={fps!r}")
        durations = [1000.0 / fps] * len(frames)
    if len(durations) != len(frames):
        raise ValueError(f"got {len(durations)} durations for {len(frames)} frames")
    # The palette is fitted on a sample of frames, so colours that appear late are in it.
    sample = np.concatenate(list(frames[:: max(1, len(frames) // 8)]), axis=0)
    palette = Image.fromarray(sample).quantize(colors=colors, dither=Image.Dither.NONE)
    images = [
        Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames
    ]
    with atomic_open(path) as fh:
        images[0].save(
            fh,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=[round(d) for d in durations],
            loop=0,
            optimize=False,
        )
    return len(images)


# ---------------------------------------------------------------------------------------
# The command


@dataclass(frozen=True)
class RecordConfig:
    """One ``simplecar record`` run; every field is a flag."""

    policy: str = option(
        help=f"policy to record: {kinds_help()}",
        metavar="SPEC",
    )
    task: str = option(ENV_ID, f"the env id to record: {', '.join(TASK_IDS)}")
    side_by_side: str | None = option(
        None,
        "a second policy (the same specs), driven on the same seeds and shown to the right",
        metavar="SPEC2",
    )
    episodes: int = option(3, "episodes back to back; episode k is reset(seed=SEED + k)", ge=1)
    seed: int = option(
        0,
        "the first episode's seed, at most 2**63 - EPISODES (0: the first episodes of compare)",
        ge=0,
    )
    out: str = option("results/run.mp4", "output file: .mp4 (H.264) or .gif", metavar="FILE")
    env: str | None = option(None, "EnvConfig YAML (default: the task's)", metavar="YAML")
    trust_pickle: bool = pickle_option()
    overwrite: bool = overwrite_option()
    specs: tuple[PolicySpec, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        task_of(self.task)  # ValueError naming the valid ids
        check_settings(self)  # every declared setting, in declaration order
        # The same bound as compare's, so that --seed S shows compare's episodes S, S + 1…
        check_seed_range("RecordConfig.seed", self.seed, self.episodes)
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise ValueError(f"out must be a file path, got {echo(self.out)}")
        object.__setattr__(self, "out", os.fspath(self.out))
        suffix = Path(self.out).suffix.lower()
        if suffix not in VIDEO_SUFFIXES:
            raise ValueError(f"out must end in .mp4 or .gif, got {echo(self.out)}")
        check_output_path("RecordConfig.out", self.out, folder=False)
        cls = task_of(self.task).config_class
        object.__setattr__(self, "env", env_reference("RecordConfig.env", self.env, cls))
        specs = [parse_policy_spec(self.policy, self.task)]
        if self.side_by_side is not None:
            specs.append(parse_policy_spec(self.side_by_side, self.task))
        object.__setattr__(self, "specs", tuple(specs))

    def env_config(self) -> EnvConfig:
        return resolve_config(self.env, task_of(self.task).config_class)


def record(config: RecordConfig, *, verbose: bool = True) -> list[list[EpisodeOutcome]]:
    """Render ``config``'s episodes to ``config.out``; returns every episode's outcomes."""
    check_file_fresh(config.out, overwrite=config.overwrite)  # an earlier video: kept
    env_config = config.env_config()
    for spec in config.specs:  # both checked before either is loaded (or torch imported)
        spec.check(env_config, trust_pickle=config.trust_pickle)
    labels = unique_labels([s.label for s in config.specs])
    policies = [
        (label, spec.load(env_config, trust_pickle=config.trust_pickle))
        for label, spec in zip(labels, config.specs, strict=True)
    ]
    # Before rendering: the GIF is written only once every frame is drawn.
    check_output_path("RecordConfig.out", config.out, folder=False)
    probe_folder("RecordConfig.out", Path(config.out).parent)
    recorder = Recorder(policies, env_config, config.task)
    seeds = [config.seed + k for k in range(config.episodes)]
    try:
        with inference_threads(1):
            frames = (frame for seed in seeds for frame in recorder.episode(seed))
            if Path(config.out).suffix.lower() == ".gif":
                count = write_gif(config.out, list(frames), recorder.fps)
            else:
                count = write_mp4(config.out, frames, recorder.fps)
    finally:
        recorder.close()
    if verbose:
        h, w, _ = recorder.frame_shape
        print(
            f"wrote {config.out}: {config.episodes} episode(s), {count} frames, "
            f"{w}x{h} px at {recorder.fps} fps ({count / recorder.fps:.1f} s)"
        )
        for outcomes in recorder.outcomes:
            print("  " + " | ".join(f"seed {o.seed} {o.label}: {o.status}" for o in outcomes))
    return recorder.outcomes


add_arguments, run = command(RecordConfig, record)


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["record", *sys.argv[1:]]))


def _batch_of_one(obs: Any) -> Any:
    """One observation as a batch of one: ``(1, obs_dim)``, or a goal task's dict of them."""
    if isinstance(obs, dict):
        return {k: v[None] for k, v in obs.items()}
    return obs[None]
