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
