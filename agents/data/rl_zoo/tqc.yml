# rl-baselines3-zoo's TQC + HER hyperparameters, an entry per task: configs/tqc_her.yaml in rl-zoo's
# terms. Written by `python -m agents.shipped` from the TrainConfigs (agents/rl_zoo/entries.py); the
# module agents.rl_zoo.tqc serves the same entries from any folder (a test holds the two equal), and
# this file is the copy to edit.
#
# Each entry's command (--conf-file path/to/this/tqc.yml takes this file):
# SimpleCarGoal-v0 (configs/tqc_her.yaml, simplecar configs tqc_her):
#   python -m rl_zoo3.train --algo tqc --env SimpleCarGoal-v0 --gym-packages simplecar_env \
#       --conf-file agents.rl_zoo.tqc
#
# rl-zoo steps a DummyVecEnv of single envs and evaluates on its own seeds; the policy is the
# project's GoalTQCPolicy (GoalFeatures: the goal offset recomputed from the relabelled goals). The
# strings are evaluated by rl-zoo.
SimpleCarGoal-v0:
  n_envs: 32
  n_timesteps: 100000.0
  policy: agents.sb3.networks.GoalTQCPolicy
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 12800
  batch_size: 512
  tau: 0.05
  gamma: 0.98
  train_freq: 1
  gradient_steps: 3
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: dict(goal_selection_strategy='future', n_sampled_goal=4)
  policy_kwargs: dict(net_arch=[256, 256], activation_fn=nn.ReLU, n_critics=2, n_quantiles=25, features_extractor_kwargs=dict(divisors=[250.0, 250.0, 1.0, 1.0, 200.0, 4.0, 250.0, 250.0]))
