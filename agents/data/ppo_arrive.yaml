# simplecar train --config ppo_arrive: PPO on SimpleCarArrive-v0 (reach the goal and stop).
# The same hyperparameters as ppo.yaml (simplecar configs ppo), which documents each key; the
# task and the budget differ. Flags override: --seed, --total-timesteps, --n-envs, --set KEY=VALUE.
seed: 0
task: SimpleCarArrive-v0
total_timesteps: 1000000  # [timesteps] over all cars
n_envs: 64                # cars in the native vector env
env: null                 # EnvConfig: null (SimpleCar-v0 defaults), a YAML path, or a mapping
ppo:                      # stable_baselines3.PPO arguments
  learning_rate: 3.0e-4
  lr_schedule: linear     # constant | linear (to 0 at total_timesteps)
  n_steps: 64             # per car: rollouts of 64 × 64 = 4096 transitions
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
policy:                   # separate actor and critic MLPs
  net_arch: [64, 64]
  activation: tanh        # tanh | relu
  log_std_init: 0.0
  ortho_init: true
  # MirrorPolicy (agents/sb3/networks.py): exactly equivariant under the car's front/back
  # symmetry, so it reverses to goals behind instead of turning round (~0.25 s faster there).
  mirror: true
  # Fixed divisors of (x, y, cos, sin, v, ω, goal dx, goal dy) when normalize is false.
  obs_scale: [250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]
normalize: false          # no VecNormalize: the mirror needs raw observations (see policy)
normalize_reward: false
clip_obs: 10.0
eval_freq: 20000          # [timesteps]
n_eval_episodes: 200      # seeds 1,000,000 + k, disjoint from evaluate()'s test seeds
checkpoint_freq: 102400   # [timesteps]: 25 rollouts
device: cpu
torch_threads: 1
progress_bar: true
verbose: 0
