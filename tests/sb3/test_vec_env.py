import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import simplecar_env  # noqa: F401
from agents.sb3.vec_env import SimpleCarVecEnv

# A small arena and a big goal, driven mostly ahead: episodes end on different steps.
MIXED = {"arena_half_size": 200.0, "spawn_margin": 50.0, "goal_radius": 50.0,
         "min_goal_distance": 60.0}  # fmt: skip


# With a car drawn per episode, noise and a delay: reset_infos carry each episode's car.
MISMATCH = {**MIXED, "randomize": {"mass": [0.5, 2.0], "inertia": [0.5, 2.0]},
            "observation_noise": {"x": 2.0, "omega": 0.1}, "action_delay": 1}  # fmt: skip


@pytest.mark.parametrize("config", [{}, MIXED, MISMATCH], ids=["default", "mixed", "mismatch"])
@pytest.mark.parametrize("n", [1, 4])
def test_adapter_matches_dummy_vec_env_transition_for_transition(n, config):
    steps = 60
    ours = SimpleCarVecEnv(n, max_episode_steps=steps, **config)
    ref = DummyVecEnv(
        [lambda: gym.make("SimpleCar-v0", max_episode_steps=steps, **config) for _ in range(n)]
    )
    ours.seed(11)
    ref.seed(11)
    assert np.array_equal(ours.reset(), ref.reset())
    assert ours.reset_infos == ref.reset_infos
    rng = np.random.default_rng(0)
    low = (0.2, -1.0) if config else (-1.0, -1.0)
    dones = 0
    for _ in range(400):
        actions = rng.uniform(low, (1.0, 1.0), (n, 2)).astype(np.float32)
        got, want = ours.step(actions), ref.step(actions)
        for k in range(3):
            assert np.array_equal(got[k], want[k]) and got[k].dtype == want[k].dtype
        for gi, wi in zip(got[3], want[3], strict=False):
            for key in ("TimeLimit.truncated", "is_success", "distance", "force", "torque"):
                assert gi[key] == wi[key], key
            assert ("terminal_observation" in gi) == ("terminal_observation" in wi)
            if "terminal_observation" in wi:
                assert np.array_equal(gi["terminal_observation"], wi["terminal_observation"])
        assert ours.reset_infos == ref.reset_infos  # autoresets refresh them
        dones += got[2].sum()
    assert dones >= 5 * n
    assert ("car" in ours.reset_infos[0]) == ("randomize" in config)


def test_adapter_under_vec_monitor_reports_episodes():
    env = VecMonitor(SimpleCarVecEnv(2, max_episode_steps=10))
    env.seed(0)
    env.reset()
    episodes = []
    for _ in range(10):
        *_, infos = env.step(np.zeros((2, 2), dtype=np.float32))
        episodes += [i["episode"] for i in infos if "episode" in i]
    assert len(episodes) == 2 and all(e["l"] == 10 for e in episodes)


def test_attribute_plumbing():
    env = SimpleCarVecEnv(3, render_mode="rgb_array")
    assert env.get_attr("render_mode") == ["rgb_array"] * 3
    assert env.env_is_wrapped(gym.Wrapper) == [False] * 3
    env.reset()
    images = env.get_images()  # a frame per env, as DummyVecEnv's
    assert len(images) == 3 and all(i.shape == (512, 512, 3) for i in images)
    assert len(SimpleCarVecEnv(3, render_mode="rgb_array", render_cars=1).get_images()) == 1


def dummy(n, **kwargs):
    return DummyVecEnv([lambda: gym.make("SimpleCar-v0", **kwargs) for _ in range(n)])


def test_reset_options_holding_arrays_are_taken_as_dummy_vec_env_takes_them():
    options = {"start": np.array([10.0, -20.0, 0.3, 0.0, 0.0]), "goal": np.array([100.0, 50.0])}
    ours, ref = SimpleCarVecEnv(3), dummy(3)
    for env in (ours, ref):
        env.seed(3)
        # Equal, but separate arrays: `!=` on the dicts would compare them elementwise.
        env.set_options([{k: v.copy() for k, v in options.items()} for _ in range(3)])
    assert np.array_equal(ours.reset(), ref.reset())
    assert ours.reset_infos == ref.reset_infos
    ours.set_options([options, options, {"goal": np.array([0.0, 0.0])}])
    with pytest.raises(ValueError, match="one set of reset options"):
        ours.reset()


def test_set_attr_and_env_method_refuse_indices_naming_only_some_envs():
    env = SimpleCarVecEnv(3)
    env.seed(0)
    env.reset()
    states = env.venv.states
    for indices in ([0], 1, [0, 0, 1], [0, 1, 2, 3]):
        with pytest.raises(ValueError, match="indices must name each env once"):
            env.env_method("reset", indices=indices)  # it would reset every car
        with pytest.raises(ValueError, match="indices must name each env once"):
            env.set_attr("max_episode_steps", 5, indices=indices)  # it would set every car's
    assert np.array_equal(env.venv.states, states)
    assert env.get_attr("max_episode_steps") == [400] * 3
    # Indices naming every env, in any order, act on them all, as DummyVecEnv's would.
    env.set_attr("max_episode_steps", 5, indices=[2, 0, 1])
    assert env.get_attr("max_episode_steps", indices=[1]) == [5]
    assert len(env.env_method("reset", seed=0, indices=range(3))) == 3


SPAWNED = """
import sys
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

if __name__ == "__main__":
    env_id = sys.argv[1]
    env = make_vec_env(env_id, n_envs=2, vec_env_cls=SubprocVecEnv,
                       vec_env_kwargs={"start_method": sys.argv[2]})
    obs = env.reset()
    print("ok", obs.shape)
    env.close()
"""


@pytest.mark.slow
@pytest.mark.parametrize("start_method", ["spawn", "forkserver"])
def test_subproc_vec_env_needs_the_module_in_the_id_as_the_readme_says(tmp_path, start_method):
    """Gymnasium's rule for a third-party env: a fresh worker process knows only the ids of
    the modules it imports, so ``SimpleCar-v0`` fails there and ``simplecar_env:SimpleCar-v0``
    (the README's form) works."""
    import os
    import subprocess
    import sys

    script = tmp_path / "spawned.py"
    script.write_text(SPAWNED)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}

    def run(env_id):
        return subprocess.run([sys.executable, str(script), env_id, start_method], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=300)  # fmt: skip

    works = run("simplecar_env:SimpleCar-v0")
    assert works.returncode == 0 and "ok (2, 8)" in works.stdout, works.stderr[-2000:]
    fails = run("SimpleCar-v0")
    assert fails.returncode != 0 and "NameNotFound" in fails.stderr
