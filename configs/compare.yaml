# `simplecar compare` settings (agents/evaluation/compare/config.py: CompareConfig). These are the
# defaults: `simplecar compare --config FILE` with this file equals `simplecar compare`, and flags
# (every key is also a flag: --episodes, --policy, --no-gif, ...) override. A copy to edit:
# simplecar configs compare > my.yaml.
# Unknown keys are refused. --trust-pickle and --overwrite are flags only: no file can switch
# them on.
# Written by agents.shipped from the settings' declarations: edit those, not this file (a test
# holds the two equal).
# the env id to compare on: SimpleCar-v0, SimpleCarArrive-v0, SimpleCarTour-v0,
# SimpleCarObstacles-v0, SimpleCarGoal-v0, SimpleCarArriveGoal-v0
task: SimpleCar-v0
episodes: 1000              # episodes per policy; episode k is reset(seed=SEED + k); >= 1
# the first episode's seed, at most 2**63 - EPISODES (PPO training evaluates on other seeds); >= 0
seed: 0
# a policy spec, repeatable: controller[:PRESET], ppo[:PATH], sac[:PATH], tqc[:PATH], mpc[:PRESET];
# a kind alone is its default preset or the task's shipped model; none given: every law preset and
# the shipped models, `ppo` and where one ships `sac`
policies: []
# reference of the paired time comparison, a policy spec as --policy's (controller:tuned is added
# when in the set)
baseline: controller:critically_damped
out: results                # output folder
env: null                   # EnvConfig YAML (in a YAML config: a path, a mapping or null)
plots: true                 # write trajectories.png and time_to_goal.png
gif: true                   # write compare.gif
trajectory_panels: 9        # start/goal pairs in trajectories.png; [1, 9]
gif_episodes: 2             # episodes in compare.gif, taken from those pairs; [1, 9]
bootstrap_resamples: 2000   # resamples per bootstrap interval; >= 1
bootstrap_seed: 0           # the bootstrap's RNG seed: same data, same intervals; >= 0
