seed: 0
task: SimpleCarGoal-v0
algo: sac
total_timesteps: 100000
n_envs: 32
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
  out_of_bounds_penalty: 100.0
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
  action_delay: 0
  reward_type: sparse
ppo:
  learning_rate: 0.0003
  lr_schedule: linear
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
sac:
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 12800
  batch_size: 512
  tau: 0.05
  gamma: 0.98
  train_freq: 1
  gradient_steps: 3
  ent_coef: auto
  n_critics: 2
  n_quantiles: 25
  top_quantiles_to_drop_per_net: 2
her:
  enabled: true
  n_sampled_goal: 4
  goal_selection_strategy: future
policy:
  net_arch:
  - 256
  - 256
  activation: relu
  log_std_init: 0.0
  ortho_init: true
  mirror: false
  obs_scale:
  - 250.0
  - 250.0
  - 1.0
  - 1.0
  - 200.0
  - 4.0
  - 250.0
  - 250.0
normalize: false
normalize_reward: false
clip_obs: 10.0
eval_freq: 5000
n_eval_episodes: 200
checkpoint_freq: 10000
device: cpu
torch_threads: 1
progress_bar: false
verbose: 0
