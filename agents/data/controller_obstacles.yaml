# Gains of the proportional-damping control law (agents/policies/law.py) for
# SimpleCarObstacles-v0, where it runs as agents.policies.potential.PotentialFieldController:
# the control law (docs/model.md) with θ_d and v_d bent by a repulsive field from the range
# readings (Khatib 1986; Avoidance's defaults, repulsion 1.5, influence 60 cm, brake 1 /s).
# The same preset names and meaning as controller.yaml.
#   f = m·k_v1·(v_d − v)          k_v1 [1/s]: speed loop, time constant 1/k_v1
#   τ = I·(k_p·e − k_v2·ω)        k_p [1/s²]: ω_n = √k_p;  k_v2 [1/s]: ζ = k_v2 / (2√k_p)
#
# The best of the grid search
# `python -m agents.experiments.tune_law --task SimpleCarObstacles-v0` on seeds
# 10000..10299: first the gains (k_v1 in 0.3..6, k_p in 25..400, ζ in 0.7..1), then the field
# (repulsion 0.5..2.5, influence 40..120 cm, brake 0.5..2 /s). The field, not the gains, sets
# the pace: the brake, the speed allowed per cm of clearance ahead, caps v_d.
# Measured with agents.evaluate.evaluate(controller, 1000, seed=0, task="SimpleCarObstacles-v0"):
#   critically_damped 98.9 % success, mean time to goal 7.234 s
#   underdamped       90.2 %, 8.573 s (it swings into obstacles)
#   oscillating       54.0 %, 11.911 s
#   tuned             99.7 %, 7.660 s

critically_damped:  # ζ = 1 heading loop (k_v2 = 2·√k_p)
  k_v1: 6.0
  k_p: 225.0
  k_v2: 30.0

underdamped:  # ζ = 0.35 heading loop
  k_v1: 6.0
  k_p: 25.0
  k_v2: 3.5

oscillating:  # ζ = 0 heading loop (k_v2 = 0)
  k_v1: 6.0
  k_p: 25.0
  k_v2: 0.0

tuned:  # the best of this law on seeds 10000..10299 (100 %): a slower, ζ = 1 heading loop
  k_v1: 6.0
  k_p: 25.0
  k_v2: 10.0
