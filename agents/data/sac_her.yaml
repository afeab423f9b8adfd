# simplecar train --config sac_her: SAC + Hindsight Experience Replay on SimpleCarGoal-v0,
# sparse reward (-1 a step until the goal). What trained the shipped model in
# agents/pretrained/goal/: 32 cars with 3 gradient steps of 512 after each of their steps (an
# update per ~11 transitions: ~6x plain SB3's one-car schedule, benchmarks/bench_sac.py), a buffer
# that holds the whole run, a 256 × 256 relu network whose GoalFeatures recompute (dx, dy) from
# the relabelled goals.
# Every key is a TrainConfig field (agents/sb3/config.py: sac_her_config()); unknown keys are
# refused. Flags override: --seed, --total-timesteps, --algo tqc, --set KEY=VALUE (--set
# her.enabled=false is the ablation's SAC without HER).
# Written by agents.shipped from the settings' declarations: edit those, not this file (a test
# holds the two equal).
# seeds python, numpy, torch and both envs; same seed, same run; [0, 4294967295]
seed: 0
# the env id to train on: SimpleCar-v0, SimpleCarArrive-v0, SimpleCarTour-v0, SimpleCarObstacles-v0,
# SimpleCarGoal-v0, SimpleCarArriveGoal-v0
task: SimpleCarGoal-v0
algo: sac                   # the algorithm: ppo, sac, or tqc (sb3-contrib's); ppo | sac | tqc
total_timesteps: 100000     # env steps to train for, summed over the cars [timesteps]; >= 1
n_envs: 32                  # cars stepped together by the native vector env [cars]; [1, 65536]
env: null                   # EnvConfig: null (the task's defaults), a YAML path, or a mapping
ppo:                        # stable_baselines3.PPO arguments (algo: ppo)
  learning_rate: 0.0003     # Adam step size (the initial one for a linear schedule); > 0
  lr_schedule: linear       # constant, or linear: decays to 0 at total_timesteps; constant | linear
  n_steps: 64               # steps per env per rollout (n_envs · n_steps a rollout); >= 1
  batch_size: 512           # minibatch size; must divide n_envs · n_steps; >= 2
  n_epochs: 10              # passes over each rollout; >= 1
  gamma: 0.99               # discount factor (also VecNormalize's); [0, 1]
  gae_lambda: 0.95          # GAE bias/variance trade-off; [0, 1]
  clip_range: 0.2           # PPO ratio clipping; > 0
  ent_coef: 0.0             # entropy bonus weight; >= 0
  vf_coef: 0.5              # value loss weight; >= 0
  max_grad_norm: 0.5        # gradient clipping; > 0
  target_kl: null           # stop an update early past this KL (null: never); > 0 or null
sac:                        # SAC's and TQC's arguments (algo: sac, tqc)
  learning_rate: 0.001      # Adam step size, constant; > 0
  buffer_size: 200000       # replay buffer capacity [transitions]; [1, 16777216]
  learning_starts: 12800    # random actions before the first update [timesteps]; >= 0
  batch_size: 512           # transitions per gradient step; >= 1
  tau: 0.05                 # soft target update rate; (0, 1]
  gamma: 0.98               # discount factor; [0, 1]
  train_freq: 1             # between updates [steps per car]; >= 1
  gradient_steps: 3         # updates each time (-1: as many as steps collected); >= 1, or -1
  ent_coef: auto            # entropy weight: a number, "auto" or "auto_<initial>"; > 0
  n_critics: 2              # Q networks; [1, 8]
  n_quantiles: 25           # TQC: quantiles per critic; [1, 1024]
  top_quantiles_to_drop_per_net: 2 # TQC: truncated quantiles per critic; [0, n_quantiles)
her:                        # HER for sac/tqc on a goal task
  enabled: true             # relabel with HER (--her); needs a goal-conditioned task
  n_sampled_goal: 4         # relabelled goals per real one (a fraction 4/5 of each batch); [1, 64]
  goal_selection_strategy: future # which goals relabel a transition; future | final | episode
policy:                     # the network: separate actor and critic MLPs
  # hidden layer widths, the same for actor and critic; [1, 1024], at most 8 layers
  net_arch: [256, 256]
  activation: relu          # hidden activation; tanh | relu
  log_std_init: 0.0         # initial log standard deviation of the Gaussian policy
  ortho_init: true          # orthogonal initialisation of the weights (SB3's default)
  mirror: false             # front/back-equivariant MirrorPolicy (needs normalize: false)
  # without VecNormalize the policy divides the first observation entries by these, the rest by
  # their bounds (null: every entry by its bound); > 0 or null
  obs_scale: [250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]
# VecNormalize the observations (stats saved beside models); false: obs_scale
normalize: false
normalize_reward: false     # VecNormalize also scales rewards (needs normalize)
clip_obs: 10.0              # VecNormalize clips normalised observations to ±this; > 0
eval_freq: 5000             # how often to evaluate (and at the end) [timesteps]; >= 1
n_eval_episodes: 200        # episodes per evaluation, a fixed seed block each time; [1, 65536]
checkpoint_freq: 10000      # how often to checkpoint, at rollout ends [timesteps]; >= 1
# torch device: cpu (fastest for this MLP), cuda or auto; cpu | cuda | auto
device: cpu
torch_threads: 1            # torch intra-op threads; fixed so runs are reproducible; [1, 256]
progress_bar: true          # show a tqdm/rich progress bar
verbose: 0                  # SB3 verbosity: 0 quiet, 1 prints a table per rollout; >= 0
