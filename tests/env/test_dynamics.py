import math

import numpy as np
import pytest

from simplecar_env.dynamics import OMEGA, THETA, CarParams, V, X, Y, rollout, step


def test_seed_worked_example_to_the_digit():
    # shared/seed/2d-steering-model.md: m = I = 1, v = 10, θ = 30°, ω = 10°/s,
    # f = 5, τ = 10°/s², Δt = 1 → v = 15, θ = 40°, ω = 20°/s, p = (7.66, 6.43).
    params = CarParams(mass=1.0, inertia=1.0, dt=1.0, max_speed=1e3, max_turn_rate=1e3)
    state = np.array([0.0, 0.0, math.radians(30), 10.0, math.radians(10)])
    new = step(state, np.array([5.0, math.radians(10)]), params)
    assert round(new[V], 2) == 15.0
    assert round(math.degrees(new[THETA]), 2) == 40.0
    assert round(math.degrees(new[OMEGA]), 2) == 20.0
    assert round(new[X], 2) == 7.66
    assert round(new[Y], 2) == 6.43


def test_step_is_pure():
    state = np.array([1.0, 2.0, 0.3, 50.0, 0.5])
    action = np.array([10.0, 2.0])
    before = state.copy(), action.copy()
    step(state, action, CarParams())
    assert np.array_equal(state, before[0]) and np.array_equal(action, before[1])


def test_zero_action_keeps_a_straight_line_at_constant_speed():
    params = CarParams()
    theta = 0.7
    traj = rollout(np.array([10.0, -20.0, theta, 80.0, 0.0]), np.zeros((100, 2)), params)
    assert np.allclose(traj[:, V], 80.0)
    assert np.allclose(traj[:, THETA], theta)
    # Every point lies on the line through the start along the heading.
    offset = traj[:, :2] - traj[0, :2]
    cross = offset[:, 0] * math.sin(theta) - offset[:, 1] * math.cos(theta)
    assert np.max(np.abs(cross)) < 1e-9
    assert np.allclose(np.hypot(*offset[-1]), 80.0 * params.dt * 100)


def test_each_displacement_has_length_speed_times_dt():
    rng = np.random.default_rng(0)
    params = CarParams()
    actions = rng.uniform(-1, 1, (200, 2)) * [params.max_force, params.max_torque]
    traj = rollout(np.array([0.0, 0.0, 0.0, 30.0, 0.0]), actions, params)
    disp = np.hypot(*np.diff(traj[:, :2], axis=0).T)
    assert np.allclose(disp, np.abs(traj[:-1, V]) * params.dt)


def test_constant_force_gives_linear_speed():
    params = CarParams(mass=2.0, max_speed=1e6)
    v0, f, n = 5.0, 3.0, 50
    traj = rollout(np.array([0, 0, 0, v0, 0.0]), np.tile([f, 0.0], (n, 1)), params)
    t = np.arange(n + 1) * params.dt
    assert np.allclose(traj[:, V], v0 + f / params.mass * t)


def test_constant_torque_gives_linear_turn_rate():
    params = CarParams(inertia=0.5, max_turn_rate=1e6)
    w0, tau, n = 0.2, 0.4, 50
    traj = rollout(np.array([0, 0, 0, 0, w0]), np.tile([0.0, tau], (n, 1)), params)
    t = np.arange(n + 1) * params.dt
    assert np.allclose(traj[:, OMEGA], w0 + tau / params.inertia * t)


def test_saturation_comes_after_the_update():
    params = CarParams(max_speed=10.0, max_turn_rate=1.0)
    new = step(np.array([0, 0, 0, 10.0, 1.0]), np.array([1e4, 1e4]), params)
    assert new[V] == 10.0 and new[OMEGA] == 1.0
    # The displacement used the old speed (10), not anything the force produced.
    assert math.isclose(math.hypot(new[X], new[Y]), 10.0 * params.dt)


def test_heading_is_wrapped():
    params = CarParams(max_turn_rate=10.0)
    new = step(np.array([0, 0, 3.1, 0, 10.0]), np.zeros(2), params)
    assert -math.pi <= new[THETA] < math.pi
    assert math.isclose(new[THETA], 3.1 + 0.5 - 2 * math.pi)


def test_batch_equals_loop_and_broadcasts():
    rng = np.random.default_rng(1)
    params = CarParams()
    states = rng.normal(size=(4, 3, 5)) * [100, 100, 2, 50, 1]
    actions = rng.normal(size=(4, 3, 2)) * 50
    batch = step(states, actions, params)
    assert batch.shape == (4, 3, 5)
    for idx in np.ndindex(4, 3):
        assert np.array_equal(batch[idx], step(states[idx], actions[idx], params))
    shared = step(states, np.array([1.0, 2.0]), params)  # one action for all cars
    assert np.array_equal(shared[2, 1], step(states[2, 1], np.array([1.0, 2.0]), params))


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="state"):
        step(np.zeros(4), np.zeros(2), CarParams())
    with pytest.raises(ValueError, match="action"):
        step(np.zeros(5), np.zeros(3), CarParams())


@pytest.mark.parametrize(
    "field, value",
    [
        ("mass", -1.0),
        ("mass", 0.0),
        ("dt", 0.0),
        ("inertia", float("nan")),
        ("max_force", float("inf")),
        ("max_speed", "fast"),
    ],
)
def test_bad_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        CarParams(**{field: value})


def test_unknown_param_key_is_refused():
    with pytest.raises(ValueError, match="masss"):
        CarParams.from_dict({"masss": 1.0})


def test_params_are_frozen():
    with pytest.raises(AttributeError):
        CarParams().mass = 2.0  # type: ignore[misc]


@pytest.mark.slow
def test_large_batches_take_the_parallel_path_with_identical_results():
    from simplecar_env.dynamics import PARALLEL_MIN_CARS

    rng = np.random.default_rng(2)
    params = CarParams()
    n = PARALLEL_MIN_CARS + 7
    states = rng.normal(size=(n, 5)) * [100, 100, 2, 50, 1]
    actions = rng.normal(size=(n, 2)) * 50
    batch = step(states, actions, params)
    rows = np.stack([step(states[i], actions[i], params) for i in range(0, n, 97)])
    assert np.array_equal(batch[::97], rows)
