import pickle

import gymnasium as gym
import numpy as np
import pytest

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


# -- legibility: what a 320 px compare.gif view and the default 512 px frame must show ----
GIF_VIEW = 320  # agents.evaluation.compare.figures.GIF_SCREEN_SIZE (tests/env imports no agents)


def _frame_at(size, theta=0.0):
    from simplecar_env.config import EnvConfig
    from simplecar_env.rendering import Renderer

    renderer = Renderer(EnvConfig(screen_size=size), "rgb_array", 20)
    state = np.array([0.0, 0.0, theta, 0.0, 0.0])
    return renderer, renderer.draw(state, np.array([300.0, 300.0]), 12.35, -200.0, 10.0)


@pytest.mark.parametrize(("size", "min_span"), [(GIF_VIEW, 14), (512, 20)])
def test_the_car_is_drawn_large_enough_to_see(size, min_span):
    """The disk across the heading (θ = 0: its vertical extent) spans at least ``min_span``
    px; before, 8 px in a 320 px view and 14 px at 512 (the 15 cm disk to scale)."""
    from simplecar_env.rendering import CAR, CAR_EDGE

    renderer, frame = _frame_at(size)
    car = np.all(frame == CAR, axis=2) | np.all(frame == CAR_EDGE, axis=2)
    rows, columns = np.nonzero(car)
    assert rows.max() - rows.min() + 1 >= min_span
    # the heading tick reaches past the disk along θ = 0 (to the right), not behind it
    cx, _ = renderer.to_pixels(0.0, 0.0)
    assert columns.max() - cx > (rows.max() - rows.min()) // 2 + 2
    assert cx - columns.min() <= (rows.max() - rows.min()) // 2 + 1


@pytest.mark.parametrize(("size", "min_text", "min_box"), [(GIF_VIEW, 11, 20), (512, 13, 30)])
def test_the_readout_is_readable_on_a_box_of_its_own(size, min_text, min_box):
    """The readout's glyphs are at least ``min_text`` px tall (before: 5 px in a 320 px
    view, 9 px at 512), on a white box at least ``min_box`` px tall, above the arena's wall,
    and the whole readout fits the frame's width."""
    from simplecar_env.rendering import HUD_BOX, HUD_EDGE, WALL

    renderer, frame = _frame_at(size)
    wall_rows = np.nonzero(np.all(frame == WALL, axis=2).sum(axis=1) > size // 2)[0]
    top_wall = wall_rows[0]
    box = np.all(frame[:top_wall] == HUD_EDGE, axis=2)
    box_rows, box_columns = np.nonzero(box)
    assert box_rows.max() - box_rows.min() + 1 >= min_box
    assert box_columns.max() < size - 1  # the box, and the text in it, end inside the frame
    inside = frame[box_rows.min() + 1 : box_rows.max(), box_columns.min() + 1 : box_columns.max()]
    dark = inside.max(axis=2) < 100
    text_rows = np.nonzero(dark.any(axis=1))[0]
    assert text_rows.max() - text_rows.min() + 1 >= min_text
    paper = np.all(inside == HUD_BOX, axis=2)
    assert paper.mean() > 0.5  # the text sits on the box, not on the grid
    assert box_rows.max() < top_wall  # the band is above the arena: it hides no car


def test_a_car_with_an_extent_is_drawn_true_to_scale_inside_a_ring():
    """Where the disk is the car's real extent (Obstacles' car_radius) it is not inflated:
    smaller than the minimum, it gets a ring of the minimum radius around it instead."""
    from simplecar_env.config import EnvConfig
    from simplecar_env.rendering import CAR_RADIUS_CM, Renderer

    renderer = Renderer(EnvConfig(screen_size=GIF_VIEW), "rgb_array", 20)
    disk, ring = renderer.car_radii(15.0)
    assert disk == round(15.0 * renderer.scale) < renderer.min_car_radius == ring
    assert renderer.car_radii(None) == (renderer.min_car_radius, 0)
    small_arena = EnvConfig(screen_size=GIF_VIEW, arena_half_size=200.0, spawn_margin=50.0)
    near = Renderer(small_arena, "rgb_array", 20)  # 15 cm is more than the minimum here
    assert near.car_radii(None) == (round(CAR_RADIUS_CM * near.scale), 0) > (ring, 0)
    assert near.car_radii(15.0) == (round(CAR_RADIUS_CM * near.scale), 0)  # no ring needed


def test_the_arena_fills_the_view_under_the_readout_band():
    from simplecar_env.config import EnvConfig
    from simplecar_env.rendering import Renderer

    config = EnvConfig(screen_size=512)
    renderer = Renderer(config, "rgb_array", 20)
    b = config.position_bound
    left, top = renderer.to_pixels(-b, b)
    right, bottom = renderer.to_pixels(b, -b)
    assert top >= renderer.hud_height and bottom <= 511 and 0 <= left and right <= 511
    assert bottom - top == right - left >= 512 - renderer.hud_height - 6  # square, no waste
    assert renderer.to_pixels(0.0, 0.0)[0] == 256  # centred across


# -- the keyboard: gymnasium.utils.play.play drives the env with its own key map -----------
ALL = ("SimpleCarTour-v0", "SimpleCarObstacles-v0", "SimpleCarGoal-v0")


def test_key_map_covers_every_arrow_combination_in_the_action_space():
    import pygame

    env = gym.make("SimpleCar-v0", render_mode="rgb_array")
    keys = env.unwrapped.get_keys_to_action()
    assert len(keys) == 15  # every non-empty subset of the four arrows
    for combo, action in keys.items():
        assert combo == tuple(sorted(combo)) and action.dtype == np.float32
        assert action in env.action_space
    up, down, left, right = pygame.K_UP, pygame.K_DOWN, pygame.K_LEFT, pygame.K_RIGHT
    assert keys[(up,)].tolist() == [1.0, 0.0] and keys[(down,)].tolist() == [-1.0, 0.0]
    assert keys[(left,)].tolist() == [0.0, 1.0] and keys[(right,)].tolist() == [0.0, -1.0]
    assert keys[tuple(sorted((up, left)))].tolist() == [1.0, 1.0]
    assert keys[tuple(sorted((up, down, right)))].tolist() == [0.0, -1.0]  # opposites cancel
    assert all(gym.make(t).unwrapped.get_keys_to_action().keys() == keys.keys() for t in ALL)


@pytest.mark.parametrize("auto", [False, True], ids=["given", "found"])
def test_gymnasium_play_drives_the_env_with_its_key_map(auto):
    """gymnasium.utils.play.play, headless, with key events posted as the steps go: up held
    speeds the car up along its heading, left turns it left (θ grows), and after releasing
    up it keeps its speed (no force); a QUIT ends play. ``auto``: play finds the map itself."""
    import pygame
    from gymnasium.utils.play import play

    from simplecar_env.rendering import noop_action

    env = gym.make("SimpleCar-v0", render_mode="rgb_array")
    states, actions = [], []
    script = {
        2: pygame.KEYDOWN, 12: (pygame.KEYDOWN, pygame.K_LEFT), 16: (pygame.KEYUP, pygame.K_LEFT),
        20: pygame.KEYUP, 25: pygame.QUIT,
    }  # fmt: skip

    def callback(obs, next_obs, action, reward, terminated, truncated, info):
        states.append(env.unwrapped.state)
        actions.append(np.array(action))
        event = script.get(len(states) - 1)
        if event == pygame.QUIT:
            pygame.event.post(pygame.event.Event(pygame.QUIT))
        elif event is not None:
            kind, key = event if isinstance(event, tuple) else (event, pygame.K_UP)
            pygame.event.post(pygame.event.Event(kind, key=key))

    keys = None if auto else env.unwrapped.get_keys_to_action()
    play(env, keys_to_action=keys, noop=noop_action(), seed=0, fps=1000, callback=callback)
    s = np.array(states)
    assert len(s) == 26  # the QUIT posted after step 25 ended it
    assert all(a.tolist() == [0.0, 0.0] for a in actions[:3])  # nothing held yet: the noop
    assert actions[3].tolist() == [1.0, 0.0] and actions[13].tolist() == [1.0, 1.0]
    assert actions[21].tolist() == [0.0, 0.0]
    assert s[2, 3] == 0.0 and np.all(np.diff(s[3:13, 3]) > 0)  # up: speed rises
    heading = np.array([np.cos(s[3, 2]), np.sin(s[3, 2])])
    assert (s[12, :2] - s[3, :2]) @ heading > 0.95 * np.linalg.norm(s[12, :2] - s[3, :2]) > 10
    assert s[12, 2] == s[3, 2] and s[16, 4] > 0 and s[20, 2] != s[12, 2]  # left: ω > 0
    turned = np.unwrap(s[12:21, 2])
    assert np.all(np.diff(turned) >= 0) and turned[-1] > turned[0]  # θ grew: a left turn
    assert s[22, 3] == s[25, 3] > 0  # up released: no force, the speed holds


@pytest.mark.parametrize("size", [320, 600])
def test_the_readout_shows_no_negative_zero(size):
    from simplecar_env.rendering import _readout

    text = _readout(size, 1.3, -0.01, -0.001, -0.04, -0.04)
    assert "-0" not in text.replace("-0.", "")  # a "-0" that rounds from a tiny negative
    assert "-" not in text
    assert "-12" in _readout(size, 1.3, -12.0, 0.0, 0.0, 0.0)  # a real negative keeps its sign
