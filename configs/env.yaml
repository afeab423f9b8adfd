# SimpleCar-v0 constants; every key is an EnvConfig / CarParams field (unknown keys are refused).
# Load with gym.make("SimpleCar-v0", config="configs/env.yaml") or EnvConfig.from_yaml(path).
car:
  mass: 1.0            # [kg]
  inertia: 1.0         # [kg·cm²]
  dt: 0.05             # [s]
  max_force: 200.0     # [kg·cm/s²]
  max_torque: 40.0     # [kg·cm²/s²]
  max_speed: 200.0     # [cm/s]
  max_turn_rate: 4.0   # [rad/s]
arena_half_size: 500.0      # [cm]
spawn_margin: 100.0         # [cm]
goal_radius: 20.0           # [cm]
min_goal_distance: 100.0    # [cm]
max_episode_steps: 400      # [steps]
progress_weight: 0.01       # [1/cm]
time_penalty: 0.01          # [reward/step]
control_weight: 0.001       # [reward/step per ‖u‖²]
success_bonus: 10.0         # [reward]
out_of_bounds_penalty: 10.0 # [reward]
screen_size: 512            # [px]
# Model mismatch (simplecar_env.randomize), all off here. randomize: factors [lo, hi] of the
# car above, drawn log-uniformly per episode ([f, f] fixes one); observation_noise: {entry:
# standard deviation} of Gaussian noise, in the entry's unit; action_delay: steps between
# giving an action and its effect.
randomize:
  mass: [1.0, 1.0]
  inertia: [1.0, 1.0]
  max_force: [1.0, 1.0]
  max_torque: [1.0, 1.0]
observation_noise: {}       # e.g. {x: 2.0, y: 2.0, v: 5.0}
action_delay: 0             # [steps]
