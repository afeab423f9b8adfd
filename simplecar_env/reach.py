"""The reach task, SimpleCar-v0: drive to a goal point. Its outputs, row kernel and spec.

Everything else it is made of is the engine kit's (:mod:`simplecar_env.kernel`): the car row,
the base observation, the shared reward terms and the starts. Every other task of the suite is
this one with something added; its :data:`SPEC` has the tables they refer to.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env.config import EnvConfig
from simplecar_env.schema import OutputSchema
from simplecar_env.settings import limits_table
from simplecar_env.task import GX, GY

__all__ = ["OUTPUTS", "REWARD_TERMS", "SPEC", "TASK", "pack_params"]

OUTPUTS = OutputSchema(
    terms=(kernel.PROGRESS, kernel.TIME, kernel.CONTROL, kernel.SUCCESS, kernel.LEAVING),
    values=kernel.VALUES,
    flags=(kernel.IS_SUCCESS, kernel.OUT_OF_BOUNDS),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success"),  # what a reset's info carries
)
REWARD_TERMS = OUTPUTS.terms.names
OUT_DIM = OUTPUTS.width
# The kernel's columns (numba reads module-level tuples as compile-time constants).
FINISH = kernel.finish_columns(OUTPUTS)


def pack_params(config: EnvConfig) -> np.ndarray:
    """Car and task constants in the float64 row the kernels read (``P_*`` then ``T_*``)."""
    return kernel.pack_fields(config, kernel.BASE_PARAMS)


@numba.njit(cache=True, inline="always")
def _transition_row(cars, act, p, obs, out, i):
    gx = cars[i, GX]
    gy = cars[i, GY]
    d_prev = kernel.target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    kernel.observe_base(x, y, c, s, v, w, gx, gy, obs, i * kernel.OBS_DIM)
    dx = gx - x
    dy = gy - y
    d = math.sqrt(dx * dx + dy * dy)
    arena = p[kernel.T_ARENA]
    success = d <= p[kernel.T_GOAL_RADIUS]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    j = i * OUT_DIM
    terms = kernel.base_terms(d_prev, d, a_f, a_t, success, out_of_bounds, p)  # OUTPUTS' order
    kernel.finish_row(out, j, FINISH, terms, d, force, torque, success, out_of_bounds)


# The two drivers every task repeats: see simplecar_env.kernel's docstring for why.
@numba.njit(cache=True)
def transition(cars, action, p, obs, out):
    """Step ``cars`` (N, 7: the state, then the goal) in place under the normalised ``action``.

    ``action`` holds N·2 values, (N, 2) or flat (a single env passes its (2,) action as is);
    it is clipped to [-1, 1] here and scaled by the force and torque limits. ``p`` is the
    (N, P) parameter array, a row per car. Observations go to ``obs`` (N·8,) and the other
    results to ``out`` (OUT_DIM·N,). Returns -1, or, if any action is NaN or inf, the first
    such car's index, having changed nothing.
    """
    act, bad, n = kernel.checked(action, cars)
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, i)
    return bad


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` with the cars split over threads; the same results, bit for bit."""
    act, bad, n = kernel.checked(action, cars)
    for i in numba.prange(n):
        _transition_row(cars, act, p[i], obs, out, i)
    return bad


SPEC = (
    r"""Drive a rigid disk that always moves along its own heading to a goal point.

    ## Description
    The "simple car" that ``docs/model.md`` derives: a disk
    of mass ``m`` and inertia ``I`` in the XY plane, pushed by a force ``f`` along its
    heading and turned by a torque ``τ`` about z, integrated with the model's explicit Euler
    scheme (see :mod:`simplecar_env.dynamics`). The task is to reach a goal point.

    ## Action space
    ``Box(-1, 1, (2,), float32)``, the normalised control u = [f, τ]:

    | idx | action | physical value                 | unit        |
    |-----|--------|--------------------------------|-------------|
    | 0   | force  | ``u[0] · car.max_force`` (200)  | kg·cm/s²    |
    | 1   | torque | ``u[1] · car.max_torque`` (40)  | kg·cm²/s²   |

    Out-of-range actions are clipped to [-1, 1]; NaN/inf or a shape other than (2,) raise
    ``ValueError``. The physical (f, τ) applied are in ``info["force"]``, ``info["torque"]``.
    Lists, ints and floats of any precision or byte order are converted (a float32/float64
    ndarray is the fast path); bools, complex numbers, strings (numeric ones too), datetimes,
    timedeltas and objects raise ``ValueError`` naming the dtype, instead of being coerced.

    ## Observation space
    ``Box(-high, high, (8,), float32)``; every bound holds on every step:

    | idx | observation    | bound (defaults)                      | unit  |
    |-----|----------------|---------------------------------------|-------|
    | 0   | x              | L + v_max·dt (510)                    | cm    |
    | 1   | y              | L + v_max·dt (510)                    | cm    |
    | 2   | cos θ          | 1                                     |       |
    | 3   | sin θ          | 1                                     |       |
    | 4   | v              | car.max_speed (200)                   | cm/s  |
    | 5   | ω              | car.max_turn_rate (4)                 | rad/s |
    | 6   | goal dx (body) | √2·(2L + v_max·dt) (1428)             | cm    |
    | 7   | goal dy (body) | √2·(2L + v_max·dt) (1428)             | cm    |

    (dx, dy) is the goal relative to the car in the car's own frame: +dx ahead, +dy left.

    ## Rewards
    ``reward = progress + time + control + success + out_of_bounds``, each term in
    ``info["reward_terms"]``:

    - progress = ``progress_weight · (d_{t-1} − d_t)``, potential-based shaping on the
      distance d to the goal (0.01 per cm);
    - time = ``−time_penalty`` every step (−0.01);
    - control = ``−control_weight · ‖u‖²`` of the clipped normalised action (≤ 0.002);
    - success = ``+success_bonus`` on the step that reaches the goal (+10);
    - out_of_bounds = ``−out_of_bounds_penalty`` on the step that leaves the arena (−10).

    ## Starting state
    At rest (v = ω = 0) at a uniform position in the spawn square
    ``[-(L − spawn_margin), L − spawn_margin]²`` (±400 cm) with a uniform heading in
    [-π, π); the goal is uniform over the points of the same square at least
    ``min_goal_distance`` (100 cm) away: drawn by rejection at most 64 times, then
    constructed directly, so every reset takes bounded time.
    ``reset(options={"start": [x, y, θ, v, ω], "goal": [gx, gy]})`` sets either or both
    exactly (start inside the arena, |v| ≤ max_speed, |ω| ≤ max_turn_rate; a heading outside
    [-π, π) is wrapped into it; a start with no such goal is refused). A refused ``reset``
    raises ``ValueError`` and changes nothing, not even the RNG that ``seed`` would have
    reseeded.

    ## Episode end
    - terminated, success: distance ≤ ``goal_radius`` (20 cm); ``info["is_success"]`` is
      True on that step and False on every other;
    - terminated, failure: |x| or |y| > L (500 cm), with the out-of-bounds penalty;
    - truncated: by the registered ``max_episode_steps`` (400 steps = 20 s); this class
      itself never truncates. ``gym.make("SimpleCar-v0", max_episode_steps=N)`` changes it.

    ## Arguments
    ``gym.make("SimpleCar-v0", render_mode=None, config=None, **overrides)``: ``config`` is
    an :class:`~simplecar_env.config.EnvConfig`, a mapping or a YAML path (e.g.
    ``configs/env.yaml``); ``overrides`` are EnvConfig fields (``car`` may be a partial
    mapping), e.g. ``gym.make("SimpleCar-v0", goal_radius=30, car={"mass": 2.0})``.
    Unknown keys and bad values raise ``ValueError``. ``render_mode`` is ``"human"`` or
    ``"rgb_array"`` (uint8 H×W×3, H = W = ``screen_size``).

    Limits, beyond which a value is refused naming the field and the limit: they keep every
    observation bound finite and resolved to 1/8 cm or better in float32, and a frame small.

"""
    + limits_table(EnvConfig, indent="    ")
    + r"""

    ``min_goal_distance`` must stay below √2·(L − spawn_margin) (566 cm by default): from a
    start at the centre of the spawn square, no point of it is farther than a corner.

    ## Model mismatch (every task; all off by default, see :mod:`simplecar_env.randomize`)
    - ``randomize={"mass": [lo, hi], "inertia": …, "max_force": …, "max_torque": …}``:
      factors of the nominal ``car``'s fields in [0.01, 100], drawn log-uniformly per
      episode at reset from the env's generator, after the start (so the starts and goals
      are the nominal ones); ``[f, f]`` fixes a factor and draws nothing. The drawn car is
      ``info["car"]`` at reset (its CarParams fields); the observation does not show it.
    - ``observation_noise={"x": 2.0, "v": 5.0, …}``: Gaussian noise of that standard
      deviation on those observation entries, in their units, clipped to the observation
      space; reward and termination see the true state.
    - ``action_delay=k`` (≤ 1000): each action acts k steps after it is given; the first k
      steps of an episode apply none. ``info["force"]``, ``info["torque"]`` and the control
      cost are those of the applied action.

    ## Info
    ``distance`` [cm], ``force``, ``torque`` (physical), ``is_success``, ``out_of_bounds``,
    ``reward_terms``. ``reset`` returns ``distance`` and ``is_success`` (False), and with
    ``randomize`` the episode's ``car``.

    ## Version history
    - v0: initial release.
    """
)

TASK = kernel.car_task(
    "SimpleCar-v0",
    EnvConfig,
    OUTPUTS,
    pack_params,
    (transition, transition_parallel),
    spec=SPEC,
    small_config={"arena_half_size": 200.0, "spawn_margin": 50.0, "goal_radius": 30.0},
)
