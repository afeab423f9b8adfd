# Gains of the proportional-damping control law (agents/policies/law.py) for SimpleCarTour-v0: the
# law on the current waypoint, unchanged; the same preset names and meaning as controller.yaml.
#   f = m·k_v1·(v_d − v)          k_v1 [1/s]: speed loop, time constant 1/k_v1
#   τ = I·(k_p·e − k_v2·ω)        k_p [1/s²]: ω_n = √k_p;  k_v2 [1/s]: ζ = k_v2 / (2√k_p)
#
# v_d = ‖p_d − p‖ slows the car towards every waypoint; a slow speed loop, k_v1 = 0.75 /s, keeps
# more speed through them and is the best of the grid search
# `python -m agents.experiments.tune_law --task SimpleCarTour-v0` on seeds 10000..10299
# (k_v1 in 0.3..6, k_p in 25..400, ζ in 0.7..1).
# Measured with agents.evaluate.evaluate(controller, 1000, seed=0, task="SimpleCarTour-v0"):
#   critically_damped 100 % success, mean time to goal 13.796 s
#   underdamped       99.6 %, 14.220 s
#   oscillating       100 %, 19.721 s
#   tuned             100 %, 13.796 s

critically_damped:  # ζ = 1 heading loop (k_v2 = 2·√k_p)
  k_v1: 0.75
  k_p: 225.0
  k_v2: 30.0

underdamped:  # ζ = 0.35 heading loop
  k_v1: 0.75
  k_p: 25.0
  k_v2: 3.5

oscillating:  # ζ = 0 heading loop (k_v2 = 0)
  k_v1: 0.75
  k_p: 25.0
  k_v2: 0.0

tuned:  # the best of this law on seeds 10000..10299: ties critically_damped
  k_v1: 0.75
  k_p: 225.0
  k_v2: 30.0
