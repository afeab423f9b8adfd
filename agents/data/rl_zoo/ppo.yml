# rl-baselines3-zoo hyperparameters for SimpleCar-v0: configs/ppo.yaml in rl-zoo's terms, with
# one change. The same entry ships as the module agents.rl_zoo.ppo (computed from TrainConfig; a
# test keeps this file equal to it), which works from any folder; this file is the copy to edit:
#   python -m rl_zoo3.train --algo ppo --env SimpleCar-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.ppo          # or --conf-file path/to/this/ppo.yml
# The change: 8 envs × 512 steps instead of 64 × 64. rl-zoo's -optimize samples n_steps per env
# (32 to 4096) and keeps n_envs, and a trial always collects a full rollout, so with 64 envs a
# trial ran 65k steps on average (up to 262k) whatever --n-timesteps said; with 8, at most 32k.
# The rollout (4,096 transitions), minibatches, epochs and schedule are unchanged; plain training
# is slower for it (8-9.5k frames/s against 13-14k on 2 cores, and 100 % eval success after
# 102k-184k steps against 61k-82k): `--hyperparams n_envs:64 n_steps:64` when not tuning.
# -optimize also replaces policy_kwargs whole, so its trials scale observations by their bounds,
# and it tunes a constant learning rate. rl-zoo steps a DummyVecEnv of single envs, so it learns
# what `simplecar train` learns, more slowly, and its evaluations use its own seeds. The strings
# are evaluated by rl-zoo.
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
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]))
