"""``simplecar play``, headless: scripted key events in, the trajectory, band and lines out."""

import numpy as np
import pytest

from agents.cli import main
from agents.play import MAX_FPS, PlayConfig, play
from simplecar_env.tasks import ENV_ID

pygame = pytest.importorskip("pygame")
E = pygame.event.Event


def down(key):
    return E(pygame.KEYDOWN, key=key)


def up(key):
    return E(pygame.KEYUP, key=key)


def drive(script, ticks, echo=None, **settings):
    """play() on ``script`` ({tick: [events]}) for at most ``ticks`` ticks; (result, lines)."""
    lines = []
    config = PlayConfig(fps=MAX_FPS, **settings)
    result = play(
        config,
        events=lambda tick: script.get(tick, []),
        max_ticks=ticks,
        echo=lines.append if echo is None else echo,
    )
    return result, lines


def test_up_speeds_the_car_along_its_heading_and_left_turns_it_left():
    script = {0: [down(pygame.K_UP)], 10: [down(pygame.K_LEFT)], 18: [up(pygame.K_LEFT)]}
    result, lines = drive(script, 25)
    s = np.array(result.states)
    assert len(s) == 25 and lines == []  # still driving: no episode line yet
    assert np.all(np.diff(s[:10, 3]) > 0)  # up: the speed rises...
    moved = s[9, :2] - s[0, :2]
    heading = np.array([np.cos(s[0, 2]), np.sin(s[0, 2])])
    assert moved @ heading > 0.99 * np.linalg.norm(moved) > 10  # ...along the heading
    assert np.all(s[:10, 2] == s[0, 2])  # no torque yet
    turned = np.unwrap(s[10:19, 2])  # from the first step with ω > 0 (θ takes the old ω)
    assert s[10, 4] > 0 and np.all(np.diff(turned) > 0)  # left: θ grows, a left turn
    assert s[18:, 4].min() == s[18, 4] > 0  # released: the turn rate holds, no more torque
    assert result.band[0] == "you: driving for 1.25 s"


def test_right_and_down_push_the_other_way():
    script = {0: [down(pygame.K_DOWN), down(pygame.K_RIGHT)]}
    result, _ = drive(script, 6)
    s = np.array(result.states)
    assert np.all(np.diff(s[:, 3]) < 0) and s[-1, 3] < 0  # reverse
    assert np.all(s[:, 4] < 0) and np.all(np.diff(np.unwrap(s[1:, 2])) < 0)  # turning right


def test_an_episode_ends_with_its_outcome_in_the_band_and_one_printed_line():
    """Seed 0's start heads for the left wall: up held leaves the arena."""
    result, lines = drive({0: [down(pygame.K_UP)]}, 200)
    assert len(lines) == 1 and lines[0].startswith("seed 0: you: out of bounds at ")
    (seed, you, ghost), *rest = result.episodes
    assert seed == 0 and ghost is None and rest == []
    assert you.outcome == "out of bounds" and you.time == pytest.approx(you.steps * 0.05)
    assert lines[0] == f"seed 0: you: out of bounds at {you.time:.2f} s"
    assert result.band[0] == f"you: out of bounds at {you.time:.2f} s"
    assert len(result.states) == 200  # the last frame holds until R, N or quit
    assert np.all(result.states[-1] == result.states[you.steps - 1])
    frame = result.frame
    size = 512
    assert frame.shape[1] == size and frame.shape[0] > size  # the band under the view
    band = frame[size:]
    assert (band.max(axis=2) > 200).mean() > 0.01  # light text on the dark band


def test_the_ghost_drives_its_own_env_from_the_same_seed_and_is_drawn():
    short = {"max_episode_steps": 150}  # the ghost needs 78 steps; yours times out at 150
    result, lines = drive({}, 160, policy="controller", env=short)  # no keys: the ghost drives
    you, ghost = np.array(result.states), np.array(result.ghost_states)
    assert np.array_equal(you[0, :2], ghost[0, :2])  # the same start (both from rest)
    assert np.all(you[:, :2] == you[0, :2])  # no key: you stay
    assert np.linalg.norm(ghost[60, :2] - ghost[0, :2]) > 100  # the ghost moves
    ((seed, mine, theirs),) = result.episodes
    assert mine.outcome == "time up" and theirs.outcome == "success"
    assert theirs.label == "ghost (critically_damped)"
    assert lines == [
        f"seed 0: you: time up at 7.50 s | ghost (critically_damped): success at "
        f"{theirs.time:.2f} s"
    ]
    assert result.band[1] == f"ghost (critically_damped): success at {theirs.time:.2f} s"
    # Drawn translucent: the ghost's colour blended with what is under it, in your picture
    from simplecar_env.rendering import GHOST

    frame = result.frame[:512].astype(int)
    tinted = (frame[..., 2] > frame[..., 1] + 40) & (frame[..., 0] > frame[..., 1] + 20)
    assert tinted.sum() > 50  # purple pixels: the ghost's disk and trail
    assert not np.all(frame == GHOST, axis=2).any()  # never its opaque colour


def test_r_restarts_the_episode_n_moves_on_and_q_quits():
    script = {
        0: [down(pygame.K_UP)],
        8: [down(pygame.K_r)],  # the same seed: back at the start
        16: [down(pygame.K_n)],  # the next seed: another start
        20: [down(pygame.K_q)],
    }
    result, lines = drive(script, 100)
    s = np.array(result.states)
    assert len(s) == 20  # Q ended it before the tick limit
    assert np.array_equal(s[8, :2], s[0, :2]) and s[8, 3] == 0.0  # restarted, at rest
    assert np.array_equal(s[9:12], s[0:3])  # up still held: the same steps again
    assert not np.array_equal(s[16, :2], s[0, :2])
    assert lines == []  # no episode finished


@pytest.mark.parametrize("quit_event", ["escape", "quit"])
def test_escape_and_closing_the_window_quit(quit_event):
    event = down(pygame.K_ESCAPE) if quit_event == "escape" else E(pygame.QUIT)
    result, _ = drive({3: [event]}, 100)
    assert len(result.states) == 3


@pytest.mark.parametrize(
    "task", ["SimpleCarArrive-v0", "SimpleCarTour-v0", "SimpleCarObstacles-v0", "SimpleCarGoal-v0"]
)
def test_every_box_action_task_plays_beside_a_ghost(task):
    result, _ = drive({0: [down(pygame.K_UP)]}, 12, task=task, policy="controller")
    s, g = np.array(result.states), np.array(result.ghost_states)
    assert s[-1, 3] > s[0, 3] > 0 and len(g) == 12
    assert not np.array_equal(g[-1, :2], g[0, :2])  # the ghost drives there too


def test_the_module_runs_as_the_command():
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "agents.play", "--fps", "0"], capture_output=True, text=True
    )
    assert done.returncode == 2
    assert done.stderr.startswith("simplecar play: error: --fps must be")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--task", "Nope-v0"], "task must be one of"),
        (["--policy", "rocket"], "unknown policy kind 'rocket'"),
        (["--policy", "controller:nope"], "unknown controller preset 'nope'"),
        (["--policy", "ppo:/nowhere/model.zip"], "PPO model not found"),
        (["--fps", "0"], "--fps must be"),
        (["--fps", str(MAX_FPS + 1)], "--fps must be"),
    ],
)
def test_bad_settings_are_one_line(capsys, argv, words):
    assert main(["play", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("simplecar play: error: ") and words in err
    assert err.count("\n") == 1


def test_a_task_without_a_box_action_is_refused(capsys, monkeypatch):
    from gymnasium import spaces

    from simplecar_env.tasks import task_of

    task = task_of(ENV_ID)
    real = type(task).spaces

    def discrete(self, config):
        return real(self, config)[0], spaces.Discrete(5)

    monkeypatch.setattr(type(task), "spaces", discrete)
    assert main(["play"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("simplecar play: error: task SimpleCar-v0 has the action space ")
    assert "Box action" in err and err.count("\n") == 1
