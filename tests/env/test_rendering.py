import pickle

import gymnasium as gym
import numpy as np

import simplecar_env  # noqa: F401


def test_rgb_array_frames():
    env = gym.make("SimpleCar-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[0] % 16 == 0 and first.shape[1] % 16 == 0
    assert first.std() > 1.0  # not blank
    for _ in range(20):
        env.step(np.array([1.0, 0.5]))
    moved = env.render()
    assert moved.shape == first.shape
    assert np.mean(np.any(moved != first, axis=2)) > 0.001  # the car (and trail) moved
    env.close()
    env.close()  # safe twice


def test_screen_size_is_configurable():
    env = gym.make("SimpleCar-v0", render_mode="rgb_array", screen_size=256)
    env.reset(seed=0)
    assert env.render().shape == (256, 256, 3)


def test_human_mode_headless_shows_what_rgb_array_draws():
    import pygame

    drive = np.array([1.0, 0.5], dtype=np.float32)
    human = gym.make("SimpleCar-v0", render_mode="human")
    frames = gym.make("SimpleCar-v0", render_mode="rgb_array")
    for env in (human, frames):
        env.reset(seed=0)
        for _ in range(5):
            env.step(drive)
    assert human.render() is None
    window = pygame.display.get_surface()  # under SDL's dummy driver, still a real surface
    shown = pygame.surfarray.array3d(window).transpose(1, 0, 2)  # (x, y) -> (rows, columns)
    assert np.array_equal(shown, frames.render())  # the same picture, trail included
    human.close()
    human.close()  # closing twice is safe


def test_env_pickles_after_rendering():
    env = gym.make("SimpleCar-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
    for _ in range(5):
        env.step(np.array([1.0, 0.5], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.render(), env.render())  # the same state, the same trail


def test_trail_is_cleared_on_reset():
    env = gym.make("SimpleCar-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([1.0, 0.3]))
        env.render()
    env.reset(seed=0)
    fresh = env.render()
    env2 = gym.make("SimpleCar-v0", render_mode="rgb_array")
    env2.reset(seed=0)
    assert np.array_equal(fresh, env2.render())
