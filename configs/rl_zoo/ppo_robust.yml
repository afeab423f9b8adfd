# rl-baselines3-zoo's PPO hyperparameters, an entry per task: configs/ppo_robust.yaml in rl-zoo's
# terms. Written by `python -m agents.shipped` from the TrainConfigs (agents/rl_zoo/entries.py); the
# module agents.rl_zoo.ppo_robust serves the same entries from any folder (a test holds the two
# equal), and this file is the copy to edit.
# rl-zoo reads one entry per env id in a file, so ppo_robust, a second PPO recipe for
# SimpleCarArrive-v0 beside ppo.yml's, has this file of its own.
#
# Each entry's command (--conf-file path/to/this/ppo_robust.yml takes this file):
# SimpleCarArrive-v0 (configs/ppo_robust.yaml, simplecar configs ppo_robust):
#   python -m rl_zoo3.train --algo ppo --env SimpleCarArrive-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo_robust \
#       --eval-env-kwargs 'config:{"randomize": {"mass": [0.4, 2.5], "inertia": [0.4, 2.5]}}'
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
# evaluations use its own seeds. env_kwargs is the train config's env (the fields it sets apart from
# the task's defaults), the config every training env is made with. rl-zoo gives its evaluation env
# only --eval-env-kwargs, so the command passes the same: `simplecar train` evaluates on the cars it
# trains on. The strings are evaluated by rl-zoo.
SimpleCarArrive-v0:
  n_envs: 8
  n_timesteps: 2000000.0
  policy: agents.sb3.networks.MirrorPolicy
  env_kwargs:
    config:
      randomize:
        mass: [0.4, 2.5]
        inertia: [0.4, 2.5]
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
