"""Draw the docs' env frames: ``python docs/make_figures.py`` (headless: SDL_VIDEODRIVER=dummy).

Each task's frame is the env's own ``rgb_array`` render, 384 px, after its tuned law has
driven ``STEPS[task]`` steps of the episode ``reset(seed=SEED)``: the picture a user's
``env.render()`` gives. The env pages (docs/_ext/simplecar_envs.py) show ``frame.png`` for
SimpleCar-v0 and ``frame_<task>.png`` for the others. ``compare.gif`` is ``simplecar compare``'s
own (``simplecar compare --out DIR`` writes it; copy DIR/compare.gif here).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio

import simplecar_env  # noqa: F401  (registers the tasks)
from agents import load_policy

DOCS = Path(__file__).resolve().parent
SEED = 3
SIZE = 384  # [px]
STEPS = {
    "SimpleCar-v0": 30,
    "SimpleCarArrive-v0": 40,
    "SimpleCarTour-v0": 90,
    "SimpleCarObstacles-v0": 45,
}


def frame(task: str, steps: int) -> object:
    env = gym.make(task, render_mode="rgb_array", screen_size=SIZE)
    policy = load_policy("controller:tuned", task=task)
    obs, _ = env.reset(seed=SEED)
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    picture = env.render()
    env.close()
    return picture


def main() -> None:
    for task, steps in STEPS.items():
        stem = task.removeprefix("SimpleCar").removesuffix("-v0").lower()
        path = DOCS / (f"frame_{stem}.png" if stem else "frame.png")
        iio.imwrite(path, frame(task, steps))
        print(f"wrote {path.relative_to(DOCS.parent)}")


if __name__ == "__main__":
    main()
