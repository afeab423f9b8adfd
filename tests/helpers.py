"""Helpers the test modules share (``tests/`` is on pytest's ``pythonpath``)."""

from __future__ import annotations

import base64
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np


def at_rest_obs(goal, config=None):
    """SimpleCar-v0's first observation with the car at rest at the origin, facing +x, and
    the goal at ``goal`` (``config``: the env's, default EnvConfig())."""
    import gymnasium as gym

    import simplecar_env  # noqa: F401  (registers SimpleCar-v0)

    env = gym.make("SimpleCar-v0", config=config)
    obs, _ = env.reset(options={"start": [0, 0, 0, 0, 0], "goal": goal})
    return obs


def assert_identical(got, want, path="info"):
    """Equal in structure, key order, types, dtypes, shapes and bits (so -0.0 is not 0.0)."""
    assert type(got) is type(want), (path, type(got), type(want))
    if isinstance(want, dict):
        assert list(got) == list(want), (path, list(got), list(want))
        for key in want:
            assert_identical(got[key], want[key], f"{path}[{key!r}]")
    elif isinstance(want, tuple):  # what reset returns
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_identical(g, w, f"{path}[{i}]")
    elif isinstance(want, np.ndarray):
        assert (got.dtype, got.shape) == (want.dtype, want.shape), (path, got.dtype, want.dtype)
        if want.dtype == object:
            for i, (g, w) in enumerate(zip(got, want, strict=True)):
                assert (g is None) == (w is None), (path, i)
                if w is not None:
                    assert_identical(g, w, f"{path}[{i}]")
        else:
            assert got.tobytes() == want.tobytes(), (path, got, want)
    else:
        assert got == want, path


def assert_seeded_episodes(result, episodes, task=None):
    """``result`` (an EvalResult) holds ``episodes`` real episodes of ``task``: episode k starts
    where ``reset(seed=result.seed + k)`` does, and each ended for a reason the env gives
    (success, leaving the arena, a collision, or the time limit) within the limit."""
    import gymnasium as gym

    import simplecar_env  # noqa: F401

    env = gym.make(task or result.task)
    limit = env.spec.max_episode_steps
    assert result.episodes == episodes, (result.episodes, episodes)
    for k in sorted({0, episodes - 1}):
        env.reset(seed=result.seed + k)
        assert np.array_equal(result.starts[k], env.unwrapped.state), k
    ended = result.success | result.out_of_bounds | (result.steps == limit)
    if result.collision is not None:
        ended |= result.collision
    assert ended.all(), result.steps
    assert np.all((result.steps >= 1) & (result.steps <= limit)), result.steps


def require_installed(module):
    """Skip (a failure under CI: tests/ci_skips.py) unless ``module`` is installed, without
    importing it in this process (rl_zoo3's import patches Gymnasium for good)."""
    import importlib.util

    import pytest

    if importlib.util.find_spec(module) is None:
        pytest.skip(f"could not import {module!r}: it is not installed")


# ---------------------------------------------------------------------------------------
# Crafted zips and the memory they cost (tests/sb3/test_*_file_limits.py)


def zeros_deflated(size: int) -> bytes:
    """A raw deflate stream of ``size`` zero bytes (whole MiB), built in a few KB of work.

    A full flush resets the compressor, so the block that one MiB of zeros compresses to may
    be repeated; a final empty block ends the stream.
    """
    import zlib

    mib = 1 << 20
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = c.compress(bytes(mib)) + c.flush(zlib.Z_FULL_FLUSH)
    return block * (size // mib) + zlib.compressobj(9, zlib.DEFLATED, -15).flush()


def raw_zip(entries, declared=None) -> bytes:
    """A zip of ``(name, method, data as written, size given, crc given)``: the headers say
    what they are told, whatever the data inflates to. ``declared``: the entry count its end
    record gives (by default the true one; zipfile reads the directory, not this count)."""
    import struct

    local = struct.Struct("<4s5H3L2H")  # a local file header, before the name
    central = struct.Struct("<4s6H3L5H2L")  # a central directory record, before the name
    end = struct.Struct("<4s4H2LH")  # the end of the central directory
    dos_date = 0x21  # 1980-01-01
    out, directory = bytearray(), bytearray()
    for name, method, data, size, crc in entries:
        encoded, offset = name.encode(), len(out)
        sizes = (crc, len(data), size, len(encoded))
        out += local.pack(b"PK\x03\x04", 20, 0, method, 0, dos_date, *sizes, 0) + encoded + data
        directory += central.pack(b"PK\x01\x02", 20, 20, 0, method, 0, dos_date, *sizes,
                                  0, 0, 0, 0, 0, offset) + encoded  # fmt: skip
    n = len(entries) if declared is None else declared
    return bytes(out + directory + end.pack(b"PK\x05\x06", 0, 0, n, n, len(directory), len(out), 0))


def peak_growth(action):
    """How far the resident memory's peak rises while ``action()`` runs [bytes], and what it
    returned or raised. Linux resets the peak (VmHWM) on request; elsewhere the process's
    peak so far is the baseline, which only hides growth below it."""
    import re
    import resource
    from pathlib import Path

    def status(field):
        try:
            found = re.search(rf"{field}:\s+(\d+) kB", Path("/proc/self/status").read_text())
        except OSError:
            return None
        return int(found[1]) * 1024 if found else None

    def peak():
        return status("VmHWM") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    try:
        Path("/proc/self/clear_refs").write_text("5")  # the peak is now what is resident
    except OSError:
        pass
    before = status("VmRSS") or peak()
    try:
        result = action()
    except Exception as exc:  # noqa: BLE001 - the caller asserts what it was
        result = exc
    return peak() - before, result


def extra_distributions(extra):
    """The distributions (canonical names) that ``pip install simplecar[extra]`` brings by
    name, through the nested ``simplecar[...]`` extras: read from the installed metadata."""
    from importlib.metadata import requires

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    lines = [Requirement(line) for line in requires("simplecar") or []]

    def expand(name):
        names = set()
        for req in lines:
            if req.marker is None or not req.marker.evaluate({"extra": name}):
                continue
            if req.name == "simplecar":
                names |= set().union(*(expand(e) for e in req.extras))
            else:
                names.add(canonicalize_name(req.name))
        return names

    return expand(extra)


def ship(monkeypatch, task, folder, kind="ppo"):
    """Point ``task``'s shipped ``kind`` model at ``folder`` (its agents.suite entry), for one
    test."""
    from dataclasses import replace

    from agents import suite

    entry = suite.suite_entry(task)
    monkeypatch.setitem(suite.SUITE, task, replace(entry, models={**entry.models, kind: folder}))


# ---------------------------------------------------------------------------------------
# Tiny SB3 runs and a planted pickle payload (tests/sb3: model files, run folders)

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"
TINY = {
    "total_timesteps": 2048,
    "n_envs": 8,
    "ppo.n_steps": 64,
    "ppo.batch_size": 256,
    "ppo.n_epochs": 1,
    "eval_freq": 1024,
    "n_eval_episodes": 8,
    "checkpoint_freq": 512,
    "progress_bar": False,
}


def tiny(**changes: object):
    """The shipped TrainConfig cut to a run of seconds (:data:`TINY`), with ``changes``."""
    from agents.sb3.config import TrainConfig

    return TrainConfig().override({**TINY, **changes})


class Payload:
    """Pickled, it creates ``marker`` when unpickled: proof that loading ran code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def plant_payload(model: Path, marker: Path, *, keep_manifest: bool) -> None:
    """Replace the pickled observation space in ``model``'s data with ``Payload(marker)``."""
    from agents.sb3.model_io import MANIFEST

    with zipfile.ZipFile(model) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    blob = base64.b64encode(pickle.dumps(Payload(marker))).decode()
    data["observation_space"] = {":type:": "<class 'x'>", ":serialized:": blob}
    entries["data"] = json.dumps(data).encode()
    if not keep_manifest:
        entries.pop(MANIFEST, None)
    with zipfile.ZipFile(model, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)


def run_error(capsys, *argv):
    """Run ``simplecar argv``; assert exit 2 and one ``simplecar CMD: error:`` line; return it."""
    from agents import cli

    code = cli.main(list(argv))
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"simplecar {argv[0]}: error: "), err
    return lines[0]


def steer(obs, rng=None, noise=0.6):
    """A law-like driver for env tests: towards the target (entries 6, 7), slowing near it;
    (N, 2) actions. With ``rng``, noisy enough to crash and leave the arena."""
    obs = np.atleast_2d(obs).astype(np.float64)
    dx, dy, v, w = obs[:, 6], obs[:, 7], obs[:, 4], obs[:, 5]
    f = 2.0 * (np.hypot(dx, dy) - v) / 200.0
    tau = (16.0 * np.arctan2(dy, dx) - 8.0 * w) / 40.0
    action = np.stack([f, tau], axis=1)
    if rng is not None:
        action += rng.normal(0.0, noise, action.shape)
    return np.clip(action, -1.0, 1.0).astype(np.float32)


def assert_threaded_kernel_agrees(env_id, config, n, steps, drive=steer):
    """The task's threaded kernel steps ``n`` cars of ``config`` exactly as the serial one,
    for ``steps`` steps of ``drive(obs)`` from ``reset(seed=2)``."""
    import gymnasium as gym

    from simplecar_env.tasks import task_of

    env = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", config=config)
    threaded = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", config=config)
    threaded.unwrapped._transition = task_of(env_id).transition_parallel
    obs, _ = env.reset(seed=2)
    threaded.reset(seed=2)
    for t in range(steps):
        actions = drive(obs)
        got, want = threaded.step(actions), env.step(actions)
        assert_identical(got, want, f"step {t}")
        obs = want[0]


def assert_checkers_silent(env_id, config, monkeypatch, frames=()):
    """Gymnasium's and SB3's checkers pass ``config``'s env with no warning, rendering
    included; each seed of ``frames`` resets it and draws a frame of the screen's size."""
    import warnings

    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, config=config, render_mode="rgb_array")
        check_env(env.unwrapped, skip_render_check=False)
        for seed in frames:
            env.reset(seed=seed)
            assert env.render().shape == (config.screen_size, config.screen_size, 3)
        env.close()
        sb3_check_env(gym.make(env_id, config=config).unwrapped, warn=True)


def native_and_sync(env_id, n, mode, **kwargs):
    """(native vector env, Gymnasium's sync vector env) of ``n`` cars in autoreset ``mode``,
    both made with ``kwargs`` (config, max_episode_steps): the pair every equality test
    steps side by side."""
    import gymnasium as gym

    native = gym.make_vec(
        env_id, n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )
    sync = gym.make_vec(
        env_id, n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kwargs
    )
    return native, sync
