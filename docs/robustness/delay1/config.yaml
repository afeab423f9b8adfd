task: SimpleCarArrive-v0
policies:
- controller:tuned
- ppo
- ppo:robust
grid:
- mass=0.5,1,2
- inertia=0.5,1,2
episodes: 1000
seed: 0
out: /tmp/rb_a_delay1
env:
  car:
    mass: 1.0
    inertia: 1.0
    dt: 0.05
    max_force: 200.0
    max_torque: 40.0
    max_speed: 200.0
    max_turn_rate: 4.0
  arena_half_size: 500.0
  spawn_margin: 100.0
  goal_radius: 20.0
  min_goal_distance: 100.0
  max_episode_steps: 400
  progress_weight: 0.01
  time_penalty: 0.01
  control_weight: 0.001
  success_bonus: 10.0
  out_of_bounds_penalty: 10.0
  screen_size: 512
  randomize:
    mass:
    - 1.0
    - 1.0
    inertia:
    - 1.0
    - 1.0
    max_force:
    - 1.0
    - 1.0
    max_torque:
    - 1.0
    - 1.0
  observation_noise: {}
  action_delay: 1
  stop_speed: 10.0
  stop_weight: 0.02
  slow_radius: 100.0
plots: false
