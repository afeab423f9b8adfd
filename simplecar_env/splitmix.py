"""SplitMix64 (Steele, Lea & Flood 2014) in compiled code: the suite's counter-based streams.

A stream is a 64-bit state; each step adds the golden-ratio increment and mixes it, so the
n-th output of a stream is a pure function of its seed and n. The obstacles' layouts draw
from it (a stream per reset, seeded from the car's PCG64), and so does the observation noise
(:mod:`simplecar_env.randomize`: a stream per episode, indexed by step and entry), in the
kernels, for every car at once. It passes BigCrush.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["GOLDEN", "splitmix_uniform"]

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 2.0**-53


@numba.njit(cache=True, inline="always")
def splitmix_uniform(state):
    """(next state, a uniform in [0, 1) from its top 53 bits): one SplitMix64 step."""
    state = state + GOLDEN
    z = state
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    z = z ^ (z >> np.uint64(31))
    return state, float(z >> np.uint64(11)) * _TO_UNIT
