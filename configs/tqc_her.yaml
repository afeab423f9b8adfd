# simplecar train --config configs/tqc_her.yaml: TQC (sb3-contrib) + Hindsight Experience
# Replay on SimpleCarGoal-v0, sparse reward: configs/sac_her.yaml with TQC's truncated quantile
# critics (rl-zoo's choice for parking-v0). Every key is a TrainConfig field
# (agents/ppo/config.py); unknown keys are refused. Flags override: --seed, --total-timesteps,
# --set KEY=VALUE (--set her.enabled=false: TQC without HER).
seed: 0
task: SimpleCarGoal-v0
algo: tqc
total_timesteps: 100000   # [timesteps]: the issue's budget
n_envs: 1                 # one car: one gradient step per env step
env: null                 # GoalConfig: null (sparse reward, the defaults), a YAML path, a mapping
sac:                      # sb3_contrib.TQC arguments
  learning_rate: 1.0e-3
  buffer_size: 200000     # holds the whole run
  learning_starts: 1000   # random actions first
  batch_size: 256
  tau: 0.05
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  n_critics: 2
  n_quantiles: 25         # TQC only
  top_quantiles_to_drop_per_net: 2  # TQC only
her:                      # stable_baselines3.HerReplayBuffer
  enabled: true
  n_sampled_goal: 4       # 4 relabelled goals per real one
  goal_selection_strategy: future
policy:
  net_arch: [256, 256]    # actor and each critic
  activation: relu
  mirror: false           # MirrorPolicy is PPO's, on Box tasks
  # GoalFeatures (agents/ppo/networks.py) divides (x, y, cos, sin, v, ω, goal dx, goal dy) by
  # these; it recomputes (dx, dy) from the (relabelled) goals.
  obs_scale: [250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]
eval_freq: 5000           # [timesteps]: the learning curve's resolution
n_eval_episodes: 200      # seeds 1,000,000 + k, disjoint from evaluate()'s test seeds
checkpoint_freq: 10000    # [timesteps], each with its replay buffer
device: cpu
torch_threads: 1
progress_bar: true
verbose: 0
