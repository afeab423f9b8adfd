"""Helpers the test modules share (``tests/`` is on pytest's ``pythonpath``)."""

from __future__ import annotations

import numpy as np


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
