import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from helpers import assert_identical

import simplecar_env  # noqa: F401
from simplecar_env.reach import OUTPUTS
from simplecar_env.vector import SimpleCarVectorEnv

KEYS = ("is_success", "distance", "out_of_bounds")
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)
DISABLED = AutoresetMode.DISABLED


def native_and_sync(n, mode=AutoresetMode.NEXT_STEP, **kwargs):
    native = gym.make_vec(
        "SimpleCar-v0", n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )
    sync = gym.make_vec(
        "SimpleCar-v0", n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode},
        **kwargs,
    )  # fmt: skip
    return native, sync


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


# Model mismatch on: a car drawn per episode, noise and a delay; the vector env must still be
# N single envs, info["car"] included.
MISMATCH = {
    "randomize": {"mass": [0.5, 2.0], "inertia": [0.5, 2.0], "max_torque": [0.5, 1.5]},
    "observation_noise": {"x": 2.0, "v": 4.0, "sin_theta": 0.1, "goal_dy_body": 3.0},
    "action_delay": 2,
}


@pytest.mark.parametrize("mismatch", [{}, MISMATCH], ids=["nominal", "mismatch"])
@pytest.mark.parametrize("n", [1, 3, 10])
def test_native_and_sync_equal_single_envs_across_autoresets(n, mismatch):
    seed, steps = 100, 400
    kwargs = {"max_episode_steps": 60, **mismatch}  # short: every car autoresets many times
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
        assert_identical(got_n[4], got_y[4])  # the whole info, masks included
        done = expected[2] | expected[3]
        resets += done.sum()
    assert resets >= 5 * n


# Small arena, big goal: episodes end by success, by leaving and by truncation, mixed.
MIXED = {
    "arena_half_size": 200.0,
    "spawn_margin": 50.0,
    "goal_radius": 50.0,
    "min_goal_distance": 60.0,
    "max_episode_steps": 40,
}


def partial_reset(native, sync, rng, mask):
    """The same partial reset of both envs, with a random seed and options; their results."""
    n = len(mask)
    seed = [
        None,
        int(rng.integers(1000)),
        [int(s) if s < 500 else None for s in rng.integers(1000, size=n)],
    ][rng.integers(3)]
    start = [*rng.uniform(-150, 150, 2), rng.uniform(-4, 4), 0.0, 0.0]  # θ wraps, both ways
    extra = [{}, {"goal": rng.uniform(-150, 150, 2)}, {"start": start}][rng.integers(3)]
    # Fresh dicts: sync pops the mask from the one it is given.
    got = native.reset(seed=seed, options={"reset_mask": mask.copy(), **extra})
    want = sync.reset(seed=seed, options={"reset_mask": mask.copy(), **extra})
    return got, want


@pytest.mark.parametrize("mismatch", [{}, MISMATCH], ids=["nominal", "mismatch"])
@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("n", [1, 3, 10])
def test_every_info_is_identical_to_the_sync_vector_envs(n, mode, mismatch):
    native, sync = native_and_sync(n, mode, **MIXED, **mismatch)
    got, want = native.reset(seed=7), sync.reset(seed=7)
    assert_identical(got[0], want[0], "obs")
    assert_identical(got[1], want[1], "reset info")
    rng = np.random.default_rng(n)
    seen = {"success": 0, "out_of_bounds": 0, "truncated": 0, "some": 0, "all": 0, "car 0": 0}
    seen |= {"partial": 0, "pending kept": 0, "pending reset": 0}
    for t in range(600):
        # At rest first, so that every car is truncated on the same step; then mostly full
        # ahead, so that cars reach goals and walls within the short episodes.
        actions = rng.uniform((0.2, -1.0), (1.0, 1.0), (n, 2)).astype(np.float32) * (t > 45)
        got, want = native.step(actions), sync.step(actions)
        for k, name in enumerate(("obs", "reward", "terminated", "truncated")):
            assert_identical(got[k], want[k], f"step {t}: {name}")
        assert_identical(got[4], want[4], f"step {t}: info")
        info = want[4]
        # Which cars were reset within this step: the keys a reset info lacks are masked.
        reset = ~info["_force"] if "force" in info else np.ones(n, bool)
        seen["some"] += 0 < reset.sum() < n
        seen["all"] += reset.all()
        seen["car 0"] += reset[0] and not reset.all()
        ended = info.get("final_info", info)
        seen["success"] += ended.get("is_success", np.zeros(n, bool)).sum()
        seen["out_of_bounds"] += ended.get("out_of_bounds", np.zeros(n, bool)).sum()
        seen["truncated"] += (want[3] & ~want[2]).sum()
        # Partial resets: of the finished cars where nothing else resets them, and now and
        # then of random cars (finished ones among them, under next-step autoreset).
        done = want[2] | want[3]
        masks = [done] if mode is DISABLED and done.any() else []
        if t > 45 and (t % 37 == 0 or (done.any() and t % 5 == 0)):  # after the rest
            mask = rng.random(n) < 0.4
            mask[rng.integers(n)] = True
            masks.append(mask)
            if mode is AutoresetMode.NEXT_STEP:
                seen["pending kept"] += (done & ~mask).any()
                seen["pending reset"] += (done & mask).any()
        for mask in masks:
            got, want = partial_reset(native, sync, rng, mask)
            assert_identical(got[0], want[0], f"step {t}: partial reset obs")
            assert_identical(got[1], want[1], f"step {t}: partial reset info")
            seen["partial"] += 1
    # Every layout of a step happened: the test saw what it checks.
    assert seen["success"] and seen["out_of_bounds"] and seen["truncated"] and seen["partial"]
    if mode is DISABLED:
        assert not seen["all"] and not seen["some"]  # step() never resets a car
    else:
        assert seen["all"]
        if n > 1:
            assert seen["some"] and seen["car 0"]
    if mode is AutoresetMode.NEXT_STEP and n > 1:
        assert seen["pending kept"] and seen["pending reset"]


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_masks_are_read_only_and_values_fresh_every_step(mode):
    env = SimpleCarVectorEnv(3, max_episode_steps=2, autoreset_mode=mode)
    env.reset(seed=0)
    first = env.step(np.zeros((3, 2)))[4]
    kept = first["distance"].copy()
    for t in range(5):
        if t in (1, 3):  # partial resets (masks of their own): disabled autoreset needs them
            mask = np.array([True, t == 1, True])
            info = env.reset(options={"reset_mask": mask})[1]
        else:
            info = env.step(np.ones((3, 2)))[4]
        assert {"_distance", "_is_success"} <= set(info)
        for key, value in info.items():
            if key.startswith("_"):
                assert not value.flags.writeable, key
                with pytest.raises(ValueError, match="read-only"):
                    value[0] = False
    assert np.array_equal(first["distance"], kept)  # later steps never write an earlier info


def test_same_step_mode_returns_final_obs():
    env = SimpleCarVectorEnv(2, max_episode_steps=5, autoreset_mode="same_step")
    env.reset(seed=0)
    for _t in range(5):
        obs, _, _, trunc, info = env.step(np.zeros((2, 2)))
    assert trunc.all()
    assert info["_final_obs"].all() and info["final_obs"].dtype == object
    final = np.stack(info["final_obs"])
    assert final.shape == (2, 8) and not np.array_equal(final, obs)  # obs is the new first
    assert set(info) == {"final_obs", "_final_obs", "final_info", "_final_info", *OUTPUTS.reset,
                         *(f"_{k}" for k in OUTPUTS.reset)}  # fmt: skip
    _, _, _, trunc, info = env.step(np.zeros((2, 2)))
    assert not trunc.any() and "final_obs" not in info


def test_info_is_a_dict_of_arrays_with_reward_terms():
    env = SimpleCarVectorEnv(4)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.full((4, 2), 0.5))
    for key in ("distance", "force", "torque", "is_success", "out_of_bounds"):
        assert info[key].shape == (4,)
    terms = info["reward_terms"]
    assert np.allclose(sum(v for k, v in terms.items() if not k.startswith("_")), reward)
    assert all(info[f"_{key}"].all() for key in ("distance", "force", "reward_terms"))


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
    for mode in ("never", [], {"mode": "next_step"}):  # unhashable ones too: ValueError
        with pytest.raises(ValueError, match="autoreset_mode"):
            SimpleCarVectorEnv(2, autoreset_mode=mode)
    for mode in ("disabled", "Disabled", DISABLED):
        env = SimpleCarVectorEnv(2, autoreset_mode=mode)
        assert env.autoreset_mode is DISABLED and env.metadata["autoreset_mode"] is DISABLED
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
    frames = env.render()  # by default one per car, as Gymnasium's vector wrappers expect
    assert len(frames) == 4
    assert all(f.shape == (512, 512, 3) and f.dtype == np.uint8 for f in frames)
    env.close()
    env = SimpleCarVectorEnv(4, render_mode="rgb_array", render_cars=1)  # the fast look
    env.reset(seed=0)
    (frame,) = env.render()
    assert np.array_equal(frame, frames[0])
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


@pytest.mark.slow
def test_parallel_kernel_equals_serial_bit_for_bit():
    from simplecar_env import reach

    n = 3000  # above PARALLEL_MIN_CARS
    env = SimpleCarVectorEnv(n, randomize={"mass": [0.5, 2], "max_torque": [0.5, 2]})
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    cars, p = np.hstack([env.states, env.goals]), env._params.copy()  # a row per car
    assert p.shape == (n, len(reach.pack_params(env.config)))
    assert len(np.unique(p[:, 0])) == n  # every car its own mass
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


def test_frames_are_the_sync_vector_envs_across_autoresets():
    native, sync = native_and_sync(3, render_mode="rgb_array", max_episode_steps=4)
    native.reset(seed=2)
    sync.reset(seed=2)
    for _ in range(6):  # through an autoreset: trails restart with the episode
        native.step(np.full((3, 2), 0.8))
        sync.step(np.full((3, 2), 0.8))
        got, want = native.render(), sync.render()
        assert len(got) == len(want) == 3
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))


def vector_env_to_record(n):
    return gym.make_vec(
        "SimpleCar-v0", num_envs=n, vectorization_mode="vector_entry_point",
        render_mode="rgb_array", max_episode_steps=6,
    )  # fmt: skip


@pytest.mark.slow
def test_gymnasium_record_video_records_the_native_vector_env(tmp_path):
    pytest.importorskip("moviepy")  # comes with the dev extra (rl_zoo3)
    from gymnasium.wrappers.vector import RecordVideo

    folder = tmp_path / "videos"
    env = RecordVideo(
        vector_env_to_record(3), str(folder), episode_trigger=lambda k: True, disable_logger=True
    )
    env.reset(seed=0)
    for _ in range(15):
        env.step(np.zeros((3, 2), dtype=np.float32))
    env.close()
    videos = sorted(folder.glob("*.mp4"))
    assert len(videos) >= 2 and all(v.stat().st_size > 1000 for v in videos)


def test_gymnasium_human_rendering_shows_the_native_vector_env():
    """Each car's frame, scaled by the real OpenCV (the render extra's), in its own tile."""
    import cv2
    import pygame
    from gymnasium.wrappers.vector import HumanRendering

    env = HumanRendering(vector_env_to_record(4))
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros((4, 2), dtype=np.float32))
    frames = env.env.render()  # what the window was drawn from, the state unchanged since
    shown = pygame.surfarray.array3d(env.window)  # (x, y, rgb), as the wrapper indexes it
    width, height = env.scaled_subenv_size
    assert env.num_rows * env.num_cols >= 4
    tiles = []
    for i in range(4):
        x = (i % env.num_cols) * width
        y = (i // env.num_cols) * height
        tile = shown[x : x + width, y : y + height].transpose(1, 0, 2)  # as (rows, columns)
        assert np.array_equal(tile, cv2.resize(frames[i], (width, height))), i
        tiles.append(tile)
    assert not np.array_equal(tiles[0], tiles[1])  # four cars, four different pictures
    env.close()


def test_a_nan_action_of_a_car_being_autoreset_is_ignored_as_sync_ignores_it():
    # All cars start facing a goal 30 cm ahead; car 1 drives to it, the others back away.
    native, sync = native_and_sync(3)
    options = {"start": [0, 0, 0, 0, 0], "goal": [30, 0]}
    native.reset(seed=0, options=options)
    sync.reset(seed=0, options=options)
    drive = np.array([[-1, 0], [1, 0], [-1, 0]], dtype=np.float32)
    for _ in range(20):
        got, want = native.step(drive), sync.step(drive)
        if want[2][1]:
            break
    assert want[2].tolist() == [False, True, False]
    nan = drive.copy()
    nan[1] = np.nan  # car 1 is reset on this step: its action is ignored
    got, want = native.step(nan), sync.step(nan)
    for k in range(4):
        assert_identical(got[k], want[k])
    assert_identical(got[4], want[4])
    assert np.isnan(nan[1]).all()  # the caller's array is left alone
    before = native.states
    nan = drive.copy()
    nan[0, 1] = np.nan  # car 0 is live: still an error
    with pytest.raises(ValueError, match="env 0"):
        native.step(nan)
    assert np.array_equal(native.states, before)


# -- partial resets and disabled autoreset ----------------------------------------------------


@pytest.mark.parametrize(
    "mask, error",
    [
        ([True, False, True], TypeError),  # not an ndarray
        (np.ones(2, bool), ValueError),  # the wrong shape
        (np.ones(3, int), TypeError),  # not bools
        (np.zeros(3, bool), ValueError),  # resets no car
    ],
    ids=["list", "shape", "dtype", "none"],
)
def test_a_bad_reset_mask_is_refused_as_sync_refuses_it_changing_nothing(mask, error):
    native, sync = native_and_sync(3)
    twin = SimpleCarVectorEnv(3)
    for env in (native, sync, twin):
        env.reset(seed=0)
    with pytest.raises(error, match="reset_mask"):
        sync.reset(seed=5, options={"reset_mask": mask})
    with pytest.raises(error, match="reset_mask"):
        native.reset(seed=5, options={"reset_mask": mask})
    assert np.array_equal(native.states, twin.states)
    actions = np.full((3, 2), 0.5)
    assert_identical(native.step(actions)[0], twin.step(actions)[0])  # generators untouched
    assert np.array_equal(native.reset()[0], twin.reset()[0])


def test_a_partial_reset_needs_a_full_one_first_and_leaves_the_callers_options_alone():
    env = SimpleCarVectorEnv(2)
    with pytest.raises(RuntimeError, match="full reset"):
        env.reset(options={"reset_mask": np.array([True, False])})
    env.reset(seed=0)
    before = env.states
    options = {"reset_mask": np.array([False, True]), "goal": [10.0, 20.0]}
    obs, info = env.reset(seed=3, options=options)
    assert list(options) == ["reset_mask", "goal"]  # sync would have popped the mask
    assert np.array_equal(env.states[0], before[0]) and np.array_equal(env.goals[1], [10, 20])
    assert info["_distance"].tolist() == [False, True] and info["distance"][0] == 0.0


def test_disabled_autoreset_refuses_to_step_a_finished_car_as_sync_does():
    native, sync = native_and_sync(2, DISABLED, max_episode_steps=3)
    native.reset(seed=0)
    sync.reset(seed=0)
    actions = np.zeros((2, 2), dtype=np.float32)
    for _ in range(3):
        got, want = native.step(actions), sync.step(actions)
        for g, w in zip(got, want, strict=True):
            assert_identical(g, w)
    assert want[3].all()  # both truncated, neither reset
    before = native.states
    # sync refuses too, with an assert (which python -O removes), so only ours is checked
    with pytest.raises(RuntimeError, match=r"env\(s\) \[0, 1\].*reset_mask"):
        native.step(actions)
    assert np.array_equal(native.states, before)
    got = native.reset(options={"reset_mask": np.array([True, False])})
    want = sync.reset(options={"reset_mask": np.array([True, False])})
    assert_identical(got, want)
    with pytest.raises(RuntimeError, match=r"env\(s\) \[1\]"):
        native.step(actions)  # car 1 is still finished (sync would step car 0, then refuse)
    got = native.reset(seed=[None, 9], options={"reset_mask": np.array([False, True])})
    want = sync.reset(seed=[None, 9], options={"reset_mask": np.array([False, True])})
    assert_identical(got, want)
    for t in range(3):  # both run new episodes of 3 steps, counted from their resets
        got, want = native.step(actions), sync.step(actions)
        for g, w in zip(got, want, strict=True):
            assert_identical(g, w)
        assert want[3].all() == (t == 2)


def test_an_integer_seed_of_any_kind_seeds_the_envs_own_generator():
    env, twin = SimpleCarVectorEnv(2), SimpleCarVectorEnv(2)
    env.reset(seed=np.int64(5))
    twin.reset(seed=5)
    assert env.np_random_seed == twin.np_random_seed == 5  # as VectorEnv.reset seeds it
    assert env.np_random.bit_generator.state == twin.np_random.bit_generator.state
    assert np.array_equal(env.states, twin.states)


# -- copies, pickles and frames -----------------------------------------------------------------


def pickled(env):
    return pickle.loads(pickle.dumps(env))


def step_and_reset_finished(env, actions):
    """A step; under disabled autoreset, then a partial reset of the cars that finished."""
    result = env.step(actions)
    done = result[2] | result[3]
    if env.autoreset_mode is DISABLED and done.any():
        env.reset(options={"reset_mask": done})
    return result


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("clone", [copy.deepcopy, pickled], ids=["deepcopy", "pickle"])
def test_a_copy_or_a_pickle_carries_on_exactly_as_the_original(clone, mode):
    env = SimpleCarVectorEnv(3, render_mode="rgb_array", autoreset_mode=mode, **MIXED)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(25):
        step_and_reset_finished(env, rng.uniform((0.2, -1.0), (1.0, 1.0), (3, 2)))
    env.render()  # its renderers hold pygame objects: the copy makes its own
    twin = clone(env)
    env.close_extras()  # the copy's trails start afresh, so for comparing frames, these too
    for t in range(80):
        actions = rng.uniform((0.2, -1.0), (1.0, 1.0), (3, 2))
        if t == 30:  # a partial reset, from the last observation each one kept
            mask = np.array([False, True, False])
            got = twin.reset(seed=8, options={"reset_mask": mask})
            want = env.reset(seed=8, options={"reset_mask": mask})
            assert_identical(got, want)
        got, want = step_and_reset_finished(twin, actions), step_and_reset_finished(env, actions)
        for k, name in enumerate(("obs", "reward", "terminated", "truncated", "info")):
            assert_identical(got[k], want[k], f"step {t}: {name}")
        for key, value in got[4].items():
            if key.startswith("_"):  # the shared mask is read-only in the copy too
                assert not value.flags.writeable, key
        assert np.array_equal(twin.states, env.states) and np.array_equal(twin.goals, env.goals)
        if t % 9 == 0:
            frames, expected = twin.render(), env.render()
            assert all(np.array_equal(f, e) for f, e in zip(frames, expected, strict=True))


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_trails_restart_with_each_episode_however_seldom_frames_are_drawn(mode):
    native, sync = native_and_sync(3, mode, render_mode="rgb_array", max_episode_steps=7)
    native.reset(seed=2)
    sync.reset(seed=2)
    actions = np.full((3, 2), 0.8, dtype=np.float32)
    for t in range(1, 31):
        got, want = step_and_reset_finished(native, actions), step_and_reset_finished(sync, actions)
        assert_identical(got[0], want[0])
        if t % 5 == 0:  # never on a step that resets (7 and 5 are coprime)
            frames, expected = native.render(), sync.render()
            assert all(np.array_equal(f, e) for f, e in zip(frames, expected, strict=True)), t
