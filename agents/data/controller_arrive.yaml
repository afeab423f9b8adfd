# Gains of the proportional-damping control law (agents/policies/law.py) for SimpleCarArrive-v0,
# reach the goal and stop there: the same preset names and meaning as controller.yaml.
#   f = m·k_v1·(v_d − v)          k_v1 [1/s]: speed loop, time constant 1/k_v1
#   τ = I·(k_p·e − k_v2·ω)        k_p [1/s²]: ω_n = √k_p;  k_v2 [1/s]: ζ = k_v2 / (2√k_p)
#
# With v_d = ‖p_d − p‖ the approach along the line to the goal is ẍ + k_v1·ẋ + k_v1·x = 0, a
# second-order loop with ζ = √k_v1 / 2: SimpleCar-v0's k_v1 = 1.125 (ζ = 0.53) overshoots and
# comes back, 6.40 s on average. k_v1 = 3 /s (ζ = 0.87) is the best of the grid search
# `python -m agents.experiments.tune_law --task SimpleCarArrive-v0` on seeds 10000..10999
# (k_v1 in 0.3..6, k_p in 25..400, ζ in 0.7..1); the heading gains barely matter, as on
# SimpleCar-v0.
# Measured with agents.evaluate.evaluate(controller, 1000, seed=0, task="SimpleCarArrive-v0"):
#   critically_damped 100 % success, mean time to goal 3.891 s
#   underdamped       100 %, 3.956 s
#   oscillating       100 %, 5.451 s
#   tuned             100 %, 3.891 s

critically_damped:  # ζ = 1 heading loop (k_v2 = 2·√k_p)
  k_v1: 3.0
  k_p: 225.0
  k_v2: 30.0

underdamped:  # ζ = 0.35 heading loop
  k_v1: 3.0
  k_p: 25.0
  k_v2: 3.5

oscillating:  # ζ = 0 heading loop (k_v2 = 0)
  k_v1: 3.0
  k_p: 25.0
  k_v2: 0.0

tuned:  # the best of this law on seeds 10000..10999: ties critically_damped
  k_v1: 3.0
  k_p: 225.0
  k_v2: 30.0
