# rl-baselines3-zoo hyperparameters for SimpleCar-v0, equivalent to configs/ppo.yaml
# (a test keeps the two equal; regenerate with agents.ppo.config.rl_zoo_hyperparams):
#   python -m rl_zoo3.train --algo ppo --env SimpleCar-v0 --gym-packages simplecar_env \
#       --conf-file configs/rl_zoo/ppo.yml
# rl-zoo steps a DummyVecEnv of single envs, so it learns the same thing as `simplecar train`,
# more slowly, and its evaluations use its own seeds. The strings are evaluated by rl-zoo.
SimpleCar-v0:
  n_envs: 64
  n_timesteps: 2000000.0
  policy: agents.ppo.networks.MirrorPolicy
  learning_rate: lin_0.0003
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=0.0, ortho_init=True, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]))
