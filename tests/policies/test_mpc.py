"""The planner (``mpc``): its presets, its spec, its search and that it drives every task."""

from __future__ import annotations

import math

import gymnasium as gym
import numba
import numpy as np
import pytest

from agents.evaluate import evaluate
from agents.evaluation.specs import parse_policy_spec, spec_forms
from agents.policies.mpc import Planner, PlannerSettings, read_planner_presets
from agents.policies.mpc_search import time_to_go
from agents.suite import make_controller, make_planner
from simplecar_env.obstacles import ObstaclesConfig

BOX_TASKS = ("SimpleCar-v0", "SimpleCarArrive-v0", "SimpleCarTour-v0", "SimpleCarObstacles-v0")


# -- presets and specs -------------------------------------------------------------------------


def test_the_shipped_presets_are_valid_and_mpc_alone_is_each_tasks_own():
    presets = read_planner_presets()
    assert {"default", "quick", "long"} <= set(presets)
    assert parse_policy_spec("mpc", "SimpleCar-v0").spec == "mpc:quick"
    assert parse_policy_spec("mpc", "SimpleCarGoal-v0").spec == "mpc:quick"  # its Box task's
    assert parse_policy_spec("mpc", "SimpleCarObstacles-v0").spec == "mpc:default"
    assert parse_policy_spec("mpc", "SimpleCarTour-v0").spec == "mpc:long"
    assert parse_policy_spec("mpc", "SimpleCarTour-v0").label == "MPC"
    assert parse_policy_spec("mpc:default", "SimpleCarTour-v0").label == "MPC (default)"
    assert "mpc[:PRESET]" in spec_forms()


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"horizon": 0}, "horizon"),
        ({"samples": 1}, "samples"),
        ({"iterations": 0}, "iterations"),
        ({"noise": 0.0}, "noise"),
        ({"smoothing": 1.0}, "smoothing"),
        ({"temperature": -1.0}, "temperature"),
        ({"horizon": 2.5}, "horizon"),
        ({"collision_cost": math.nan}, "collision_cost"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(values, field):
    with pytest.raises(ValueError, match=field):
        PlannerSettings(**values)


def test_a_presets_file_is_checked_preset_by_preset(tmp_path):
    good = tmp_path / "mine.yaml"
    good.write_text("quick:\n  horizon: 10\n  samples: 8\n  iterations: 1\n")
    spec = parse_policy_spec(f"mpc:{good}", "SimpleCar-v0")
    assert spec.label == "MPC quick (mine.yaml)"
    assert spec.load().settings == PlannerSettings(horizon=10, samples=8, iterations=1)
    bad = tmp_path / "bad.yaml"
    bad.write_text("quick:\n  horizon: 10\n  samplez: 8\n")
    with pytest.raises(ValueError, match=r"planner preset 'quick'.*samplez"):
        parse_policy_spec(f"mpc:{bad}", "SimpleCar-v0")
    with pytest.raises(
        ValueError, match=r"unknown planner preset 'nope'.*default, quick, long, thorough"
    ):
        parse_policy_spec("mpc:nope", "SimpleCar-v0")
    with pytest.raises(FileNotFoundError):
        parse_policy_spec(f"mpc:{tmp_path / 'missing.yaml'}", "SimpleCar-v0")


# -- the search's pieces -----------------------------------------------------------------------


def test_time_to_go_is_the_straight_line_profile():
    a, v_max = 200.0, 200.0
    # From rest, far: 1 s of run up (100 cm), then the rest at full speed.
    assert time_to_go(500.0, 0.0, a, v_max, math.inf) == pytest.approx(1.0 + 400.0 / 200.0)
    # Short: never reaches full speed, d = a·t²/2.
    assert time_to_go(25.0, 0.0, a, v_max, math.inf) == pytest.approx(0.5)
    # Already at full speed: cruise.
    assert time_to_go(300.0, 200.0, a, v_max, math.inf) == pytest.approx(1.5)
    # Going the wrong way first costs the stop and the distance lost.
    assert time_to_go(0.0, -100.0, a, v_max, math.inf) > 0.5
    # Arriving at a stop: accelerate, then brake symmetrically (triangle to the peak).
    peak = math.sqrt(a * 100.0)  # half of 100 cm each way: peak² = 2·a·50
    assert time_to_go(100.0, 0.0, a, v_max, 0.0) == pytest.approx(2 * peak / a)
    assert time_to_go(200.0, 0.0, a, v_max, 0.0) == pytest.approx(2.0)  # peak = v_max
    # Too fast to stop in time: worse than the same car slower.
    assert time_to_go(10.0, 200.0, a, v_max, 0.0) > time_to_go(10.0, 50.0, a, v_max, 0.0)


def test_predict_before_attach_and_a_foreign_env_are_refused():
    planner = make_planner("default")
    with pytest.raises(RuntimeError, match="attach"):
        planner.predict(np.zeros((1, 8), dtype=np.float32))
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="simplecar env"):
        planner.attach(env)
    env.close()


# -- it drives ---------------------------------------------------------------------------------


@pytest.mark.parametrize("task", BOX_TASKS)
def test_the_planner_reaches_every_goal_no_slower_than_the_tuned_law(task):
    episodes = 40 if task != "SimpleCarTour-v0" else 16
    planner = parse_policy_spec("mpc", task).load()
    law = make_controller("tuned", task)
    mine = evaluate(planner, episodes, seed=0, task=task)
    theirs = evaluate(law, episodes, seed=0, task=task)
    assert mine.success_rate >= theirs.success_rate
    assert mine.success_rate == 1.0
    both = mine.success & theirs.success
    assert np.mean(mine.time[both]) < np.mean(theirs.time[both])


def test_an_episode_plans_the_same_in_any_batch_and_on_any_number_of_threads():
    task = "SimpleCarObstacles-v0"
    planner = make_planner("default", task)
    whole = evaluate(planner, 12, seed=3, task=task)
    parts = evaluate(planner, 12, seed=3, task=task, batch_size=5)
    np.testing.assert_array_equal(whole.steps, parts.steps)
    shifted = evaluate(planner, 9, seed=6, task=task)  # episodes 6..14: 6..11 sit elsewhere
    np.testing.assert_array_equal(whole.steps[3:], shifted.steps[:9])
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        serial = evaluate(planner, 12, seed=3, task=task)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(whole.steps, serial.steps)
    np.testing.assert_array_equal(whole.path_length, serial.path_length)


def test_it_reads_the_cars_it_drives_a_randomized_car_its_own():
    """The planner plans with each episode's true car: a randomized heavy car drives as the
    same car given as the nominal one, and slower than the light one."""
    task = "SimpleCar-v0"
    planner = make_planner("default", task)
    light = evaluate(planner, 8, seed=0, task=task)
    heavy = evaluate(planner, 8, seed=0, task=task, config={"car": {"mass": 4.0}})
    drawn = evaluate(planner, 8, seed=0, task=task, config={"randomize": {"mass": [4.0, 4.0]}})
    assert heavy.success.all()
    assert np.mean(heavy.time) > np.mean(light.time)  # a quarter of the acceleration
    np.testing.assert_array_equal(drawn.steps, heavy.steps)


def test_on_a_goal_task_it_drives_the_box_tasks_episodes():
    box = evaluate(make_planner("default", "SimpleCar-v0"), 10, seed=7)
    goal_task = "SimpleCarGoal-v0"
    goal = evaluate(make_planner("default", goal_task), 10, seed=7, task=goal_task)
    np.testing.assert_array_equal(box.steps, goal.steps)


def test_in_a_single_env_it_drives_as_in_the_evaluator():
    """record and play drive one gym.make env each, attached after its reset."""
    task = "SimpleCarObstacles-v0"
    planner = make_planner("default", task)
    env = gym.make(task, config=ObstaclesConfig(num_obstacles=16))
    obs, _ = env.reset(seed=11)
    planner.attach(env)
    start = np.array([True])
    steps = 0
    while steps < 600:
        steps += 1
        action, _ = planner.predict(obs[None], episode_start=start)
        start = np.array([False])
        obs, _, terminated, truncated, info = env.step(action[0])
        if terminated or truncated:
            break
    env.close()
    batch = evaluate(planner, 1, seed=11, task=task, config=ObstaclesConfig(num_obstacles=16))
    assert info["is_success"] and not info["collision"]
    assert steps == batch.steps[0]


def test_the_search_reads_every_float_setting_and_a_costlier_search_plans_better():
    """Each float setting reaches the compiled search (its order is SETTINGS_ORDER), and the
    settings matter: a search of 2 samples and 1 step of horizon is worse than the preset's."""
    from dataclasses import fields

    from agents.policies.mpc_search import SETTINGS_ORDER

    floats = [f.name for f in fields(PlannerSettings) if f.type in ("float", float)]
    assert sorted(SETTINGS_ORDER) == sorted(floats)
    task = "SimpleCarTour-v0"
    good = evaluate(make_planner("long", task), 6, seed=0, task=task)
    poor = Planner(PlannerSettings(horizon=1, samples=2, iterations=1), task=task)
    from agents.suite import law_entry

    poor.scene = law_entry(task).planner_scene
    bad = evaluate(poor, 6, seed=0, task=task)
    assert np.mean(good.time[good.success]) < np.mean(bad.time[bad.success])


def _drive(env, planner, obs):
    """Drive one episode of ``env`` (reset, ``planner`` attached) with ``act``: its steps."""
    steps = 0
    while True:
        steps += 1
        obs, _, terminated, truncated, _ = env.step(planner.act(obs))
        if terminated or truncated:
            return steps


def test_episodes_start_afresh_from_the_envs_step_counter():
    """predict without episode_start plans as the evaluator does; in a vector env with
    next-step autoreset a car's second episode plans as a fresh single env's."""
    task = "SimpleCarArrive-v0"
    ref = evaluate(make_planner("quick", task), 2, seed=3, task=task)
    env = gym.make(task)
    planner = make_planner("quick", task)
    for k, seed in enumerate((3, 4)):
        obs, _ = env.reset(seed=seed)
        planner.attach(env)
        assert _drive(env, planner, obs) == ref.steps[k]
    env.close()
    vec = gym.make_vec(task, 2, vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=[3, 9])
    planner.attach(vec)
    ends: list[list[int]] = [[], []]
    count = np.zeros(2, dtype=int)
    done = np.zeros(2, dtype=bool)
    while min(len(e) for e in ends) < 2:
        action, _ = planner.predict(obs, episode_start=done)  # SB3's habit: the last dones
        obs, _, terminated, truncated, _ = vec.step(action)
        count += ~done  # a next-step reset is not a step of an episode
        done = terminated | truncated
        for i in np.flatnonzero(done):
            ends[i].append(int(count[i]))
            count[i] = 0
    vec.close()
    for car, seed in enumerate((3, 9)):  # each car's two episodes, replayed in one env
        single = gym.make(task)
        obs, _ = single.reset(seed=seed)
        for episode in range(2):
            if episode:
                obs, _ = single.reset()  # the car's own generator, as its autoreset
            planner.attach(single)
            assert _drive(single, planner, obs) == ends[car][episode], (car, episode)
        single.close()


def test_attach_refuses_an_env_of_another_task_and_predict_another_batch():
    planner = make_planner("default", "SimpleCar-v0")
    env = gym.make("SimpleCarObstacles-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="plans SimpleCar-v0.*not SimpleCarObstacles-v0"):
        planner.attach(env)
    env.close()
    env = gym.make("SimpleCar-v0")
    obs, _ = env.reset(seed=0)
    planner.attach(env)
    with pytest.raises(ValueError, match="observations of 4 car.*has 1"):
        planner.predict(np.stack([obs] * 4))
    with pytest.raises(ValueError, match="a flag per car"):
        planner.predict(obs[None], episode_start=[True, False])
    assert planner.predict(obs)[0].shape == (2,)
    assert planner.predict(obs[None])[0].shape == (1, 2)
    env.close()


def test_a_bare_planner_takes_a_goal_tasks_dict_observation():
    from agents.policies.mpc import reach_scene

    planner = Planner(read_planner_presets()["quick"], reach_scene, "quick", "SimpleCarGoal-v0")
    env = gym.make("SimpleCarGoal-v0")
    obs, _ = env.reset(seed=0)
    planner.attach(env)
    action, _ = planner.predict(obs)
    assert action.shape == (2,)
    env.step(action)
    env.close()


def test_an_env_with_an_action_delay_gets_a_warning():
    env = gym.make("SimpleCar-v0", config={"action_delay": 2})
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="does not model action_delay"):
        make_planner("quick").attach(env)
    env.close()
