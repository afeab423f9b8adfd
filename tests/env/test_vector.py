import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import simplecar_env  # noqa: F401
from simplecar_env.vector import SimpleCarVectorEnv

KEYS = ("is_success", "distance", "out_of_bounds")


def single_envs(n, seed, **kwargs):
    envs = [gym.make("SimpleCar-v0", **kwargs) for _ in range(n)]
    return envs, np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])


def step_singles(envs, actions, done):
    """Gymnasium's next-step autoreset, by hand, over single envs."""
    rows = []
    for i, (env, a) in enumerate(zip(envs, actions, strict=False)):
        if done[i]:
            obs, info = env.reset()
            rows.append((obs, 0.0, False, False, info["is_success"]))
        else:
            obs, r, te, tr, info = env.step(a)
            rows.append((obs, r, te, tr, info["is_success"]))
    obs, rew, te, tr, succ = (np.array(x) for x in zip(*rows, strict=False))
    return obs, rew, te, tr, succ


@pytest.mark.parametrize("n", [1, 3, 10])
def test_native_and_sync_equal_single_envs_across_autoresets(n):
    seed, steps = 100, 400
    kwargs = {"max_episode_steps": 60}  # short, so every car autoresets several times
    native = gym.make_vec("SimpleCar-v0", n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec("SimpleCar-v0", n, vectorization_mode="sync", **kwargs)
    assert isinstance(native, SimpleCarVectorEnv)
    envs, obs_s = single_envs(n, seed, **kwargs)
    obs_n, _ = native.reset(seed=seed)
    obs_y, _ = sync.reset(seed=seed)
    assert np.array_equal(obs_n, obs_s) and np.array_equal(obs_y, obs_s)
    rng = np.random.default_rng(n)
    done = np.zeros(n, bool)
    resets = 0
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        expected = step_singles(envs, actions, done)
        got_n = native.step(actions)
        got_y = sync.step(actions)
        for got in (got_n, got_y):
            for k in range(4):
                assert np.array_equal(got[k], expected[k])
            assert np.array_equal(got[4]["is_success"], expected[4])
        done = expected[2] | expected[3]
        resets += done.sum()
    assert resets >= 5 * n


def test_same_step_mode_returns_final_obs():
    env = SimpleCarVectorEnv(2, max_episode_steps=5, autoreset_mode="same_step")
    env.reset(seed=0)
    for _t in range(5):
        obs, _, _, trunc, info = env.step(np.zeros((2, 2)))
    assert trunc.all()
    assert info["_final_obs"].all()
    assert not np.array_equal(info["final_obs"], obs)  # obs is the new episode's first
    _, _, _, trunc, info = env.step(np.zeros((2, 2)))
    assert not trunc.any() and "final_obs" not in info


def test_info_is_a_dict_of_arrays_with_reward_terms():
    env = SimpleCarVectorEnv(4)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.full((4, 2), 0.5))
    for key in ("distance", "force", "torque", "is_success", "out_of_bounds"):
        assert info[key].shape == (4,)
    terms = info["reward_terms"]
    assert np.allclose(sum(terms.values()), reward)


def test_seeding_list_and_default():
    env = SimpleCarVectorEnv(3)
    a, _ = env.reset(seed=[5, 6, 7])
    b, _ = env.reset(seed=5)
    assert np.array_equal(a, b)
    c, _ = env.reset()  # continues each car's generator: a new episode
    assert not np.array_equal(b, c)
    with pytest.raises(ValueError, match="seeds"):
        env.reset(seed=[1, 2])


def test_bad_actions_and_args_are_refused():
    env = SimpleCarVectorEnv(3)
    env.reset(seed=0)
    before = env.states
    bad = np.zeros((3, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="env 1"):
        env.step(bad)
    assert np.array_equal(env.states, before)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="num_envs"):
        SimpleCarVectorEnv(0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        SimpleCarVectorEnv(2, autoreset_mode="disabled")
    with pytest.raises(ValueError, match="goal_radus"):
        SimpleCarVectorEnv(2, goal_radus=3)


def test_observations_stay_in_the_space():
    env = SimpleCarVectorEnv(256, max_episode_steps=100)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        obs, *_ = env.step(rng.uniform(-1.2, 1.2, (256, 2)))
        assert env.observation_space.contains(obs)


def test_rgb_array_render_returns_a_frame_per_rendered_car():
    env = SimpleCarVectorEnv(4, render_mode="rgb_array")
    env.reset(seed=0)
    (frame,) = env.render()
    assert frame.shape == (512, 512, 3) and frame.dtype == np.uint8
    env.close()
    env = SimpleCarVectorEnv(4, render_mode="rgb_array", render_cars=2)
    env.reset(seed=0)
    frames = env.render()
    assert len(frames) == 2 and not np.array_equal(frames[0], frames[1])
    # Car 1's frame is the frame a single env seeded 1 draws.
    single = gym.make("SimpleCar-v0", render_mode="rgb_array")
    single.reset(seed=1)
    assert np.array_equal(frames[1], single.render())
    with pytest.raises(ValueError, match="render_cars"):
        SimpleCarVectorEnv(2, render_cars=3)


def test_metadata_declares_next_step_autoreset():
    env = gym.make_vec("SimpleCar-v0", 2, vectorization_mode="vector_entry_point")
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.max_episode_steps == 400


def test_parallel_kernel_equals_serial_bit_for_bit():
    from simplecar_env import reach

    n = 3000  # above PARALLEL_MIN_CARS
    env = SimpleCarVectorEnv(n)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    cars, p = np.hstack([env.states, env.goals]), reach.pack_params(env.config)
    for _ in range(20):
        a = rng.uniform(-1.5, 1.5, (n, 2))
        s1, s2 = cars.copy(), cars.copy()
        o1, o2 = np.empty(n * 8, np.float32), np.empty(n * 8, np.float32)
        r1, r2 = np.empty(reach.OUT_DIM * n), np.empty(reach.OUT_DIM * n)
        assert reach.transition(s1, a, p, o1, r1) == -1
        assert reach.transition_parallel(s2, a, p, o2, r2) == -1
        assert np.array_equal(s1, s2) and np.array_equal(o1, o2) and np.array_equal(r1, r2)
        cars = s1


def test_env_follows_dynamics_step_exactly():
    from simplecar_env.dynamics import step

    env = gym.make("SimpleCar-v0")
    env.reset(seed=4)
    cfg = env.unwrapped.config
    state = env.unwrapped.state
    rng = np.random.default_rng(4)
    for _ in range(50):
        a = rng.uniform(-1, 1, 2)
        _, _, term, _, info = env.step(a)
        state = step(state, [info["force"], info["torque"]], cfg.car)
        assert np.array_equal(env.unwrapped.state, state)
        if term:
            break
