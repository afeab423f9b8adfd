# `simplecar compare` settings (agents/compare/config.py: CompareConfig). These are the defaults;
# `simplecar compare --config configs/compare.yaml` equals `simplecar compare`, and flags
# (every key is also a flag: --episodes, --policy, --no-gif, ...) override.
# Unknown keys are refused. --trust-pickle is a flag only: no file can switch it on.

episodes: 1000          # episodes per policy; episode k is reset(seed=seed + k)
seed: 0                 # first episode's seed (PPO training evaluates on other seeds)
policies: []            # policy specs; [] = the four law presets and `ppo` (the shipped model):
                        #   controller:critically_damped, controller:underdamped,
                        #   controller:oscillating, controller:tuned, ppo
baseline: controller:critically_damped  # reference of the paired time comparison
                        # (controller:tuned is added as a second one when in the set)
out: results            # output folder
env: null               # EnvConfig YAML path or mapping; null = SimpleCar-v0's defaults
plots: true             # trajectories.png and time_to_goal.png
gif: true               # compare.gif (baseline beside PPO, or beside another preset)
trajectory_panels: 9    # start/goal pairs in trajectories.png (1-9)
gif_episodes: 2         # episodes in compare.gif (1-9), taken from those pairs
bootstrap_resamples: 2000  # resamples per percentile-bootstrap interval
bootstrap_seed: 0       # the bootstrap's fixed RNG seed: same data, same intervals
