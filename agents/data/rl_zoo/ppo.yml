# rl-baselines3-zoo's PPO hyperparameters, an entry per task: configs/ppo.yaml,
# configs/ppo_arrive.yaml, configs/ppo_tour.yaml, configs/ppo_obstacles.yaml in rl-zoo's terms.
# Written by `python -m agents.shipped` from the TrainConfigs (agents/rl_zoo/entries.py); the module
# agents.rl_zoo.ppo serves the same entries from any folder (a test holds the two equal), and this
# file is the copy to edit.
#
# Each entry's command (--conf-file path/to/this/ppo.yml takes this file):
# SimpleCar-v0 (configs/ppo.yaml, simplecar configs ppo):
#   python -m rl_zoo3.train --algo ppo --env SimpleCar-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo
# SimpleCarArrive-v0 (configs/ppo_arrive.yaml, simplecar configs ppo_arrive):
#   python -m rl_zoo3.train --algo ppo --env SimpleCarArrive-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo
# SimpleCarTour-v0 (configs/ppo_tour.yaml, simplecar configs ppo_tour):
#   python -m rl_zoo3.train --algo ppo --env SimpleCarTour-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo
# SimpleCarObstacles-v0 (configs/ppo_obstacles.yaml, simplecar configs ppo_obstacles):
#   python -m rl_zoo3.train --algo ppo --env SimpleCarObstacles-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo
#
# One change from each config: 8 envs × 512 steps instead of 64 × 64. rl-zoo's -optimize samples
# n_steps per env (32 to 4096) and keeps n_envs, and a trial always collects a full rollout, so with
# 64 envs a trial ran 65k steps on average (up to 262k) whatever --n-timesteps said; with 8, at most
# 32k. The rollout size (n_envs · n_steps), minibatches, epochs and schedule are each config's;
# plain training is slower for it (measured on SimpleCar-v0: 8-9.5k frames/s against 13-14k on 2
# cores, and 100 % eval success after 102k-184k steps against 61k-82k): `--hyperparams n_envs:64
# n_steps:64` when not tuning. policy_kwargs carries each task's divisors (obs_scale, then the
# observation's bounds) and MirrorPolicy's mirror of its observation. -optimize replaces
# policy_kwargs whole, so its trials scale observations by their bounds and use MirrorPolicy's
# default mirror, SimpleCar-v0's 8 entries: it tunes SimpleCar-v0 and SimpleCarArrive-v0, not the
# longer observations of Tour and Obstacles. It tunes a constant learning rate. rl-zoo steps a
# DummyVecEnv of single envs, so it learns what `simplecar train` learns, more slowly, and its
# evaluations use its own seeds. The strings are evaluated by rl-zoo.
SimpleCar-v0:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: agents.sb3.networks.MirrorPolicy
  learning_rate: lin_0.0003
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]), mirror=dict(permutation=[0, 1, 2, 3, 4, 5, 6, 7], signs=[1.0, 1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0]))
SimpleCarArrive-v0:
  n_envs: 8
  n_timesteps: 1000000.0
  policy: agents.sb3.networks.MirrorPolicy
  learning_rate: lin_0.0003
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]), mirror=dict(permutation=[0, 1, 2, 3, 4, 5, 6, 7], signs=[1.0, 1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0]))
SimpleCarTour-v0:
  n_envs: 8
  n_timesteps: 4000000.0
  policy: agents.sb3.networks.MirrorPolicy
  learning_rate: lin_0.0003
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0, 250.0, 250.0, 5.0]), mirror=dict(permutation=[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10], signs=[1.0, 1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0, -1.0, 1.0]))
SimpleCarObstacles-v0:
  n_envs: 8
  n_timesteps: 4000000.0
  policy: agents.sb3.networks.MirrorPolicy
  learning_rate: lin_0.0003
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]), mirror=dict(permutation=[0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23, 8, 9, 10, 11, 12, 13, 14, 15], signs=[1.0, 1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]))
