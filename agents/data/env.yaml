# SimpleCar-v0 constants; every key is an EnvConfig / CarParams field (unknown keys are refused).
# Load with gym.make("SimpleCar-v0", config="configs/env.yaml") or EnvConfig.from_yaml(path).
# Written by `python -m agents.shipped` from the settings' declarations: edit those, not this
# file (a test holds the two equal).
car:                        # the car's physics (simplecar_env.dynamics)
  mass: 1.0                 # m [kg]; (0, 1e6]
  inertia: 1.0              # I about z [kg·cm²]; (0, 1e6]
  dt: 0.05                  # integration step Δt [s]; [1e-4, 1]
  max_force: 200.0          # |f| limit, scales the env's action [kg·cm/s²]; (0, 1e6]
  max_torque: 40.0          # |τ| limit, scales the env's action [kg·cm²/s²]; (0, 1e6]
  max_speed: 200.0          # |v| saturates here after each update [cm/s]; (0, 1e6]
  max_turn_rate: 4.0        # |ω| saturates here after each update [rad/s]; (0, 1e6]
arena_half_size: 500.0      # the arena is [-L, L]²; leaving it terminates [cm]; (0, 1e5]
# starts and goals keep this far inside the walls [cm]; [0, arena_half_size)
spawn_margin: 100.0
goal_radius: 20.0           # reached when distance <= this [cm]; (0, min_goal_distance)
# sampled goals are at least this far from the start [cm]; (0, √2·(arena_half_size − spawn_margin))
min_goal_distance: 100.0
max_episode_steps: 400      # truncation (TimeLimit / vector env's counter) [steps]; [1, 1e9]
progress_weight: 0.01       # reward per cm of distance closed [1/cm]; [0, 1e6]
time_penalty: 0.01          # paid every step [reward/step]; [0, 1e6]
control_weight: 0.001       # times ‖u‖² of the normalised action [reward/step]; [0, 1e6]
success_bonus: 10.0         # paid on the step that reaches the goal [reward]; [0, 1e6]
out_of_bounds_penalty: 10.0 # paid on the step that leaves the arena [reward]; [0, 1e6]
screen_size: 512            # rgb_array frames are screen_size² [px]; [16, 4096], a multiple of 16
# model mismatch (simplecar_env.randomize), off by default: the episode's car drawn per reset as
# factors [lo, hi] of the nominal one, log-uniformly ([f, f] fixes one)
randomize:
  mass: [1.0, 1.0]          # m = nominal m × factor [×]; [0.01, 100], lo <= hi
  inertia: [1.0, 1.0]       # I = nominal I × factor [×]; [0.01, 100], lo <= hi
  max_force: [1.0, 1.0]     # |f| limit = nominal × factor [×]; [0.01, 100], lo <= hi
  max_torque: [1.0, 1.0]    # |τ| limit = nominal × factor [×]; [0.01, 100], lo <= hi
# Gaussian noise per observation entry: {entry: std in its unit}, e.g. {x: 2.0}
observation_noise: {}
action_delay: 0             # the action of step t acts at step t + k [steps]; [0, 1000]
