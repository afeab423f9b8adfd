# Gains of the proportional-damping control law (agents/policies/law.py), one preset per key:
#   f = m·k_v1·(v_d − v)          k_v1 [1/s]: speed loop, time constant 1/k_v1
#   τ = I·(k_p·e − k_v2·ω)        k_p [1/s²]: ω_n = √k_p;  k_v2 [1/s]: ζ = k_v2 / (2√k_p)
# Every preset needs exactly k_v1, k_p, k_v2 (unknown or missing keys are refused). Load with
# agents.suite.load_gains(name) or ProportionalDampingController.from_preset(name).
#
# k_v1 = 1.125 /s, shared by all, is the best speed gain of a grid search on seeds
# 10000..10999. The heading gains barely matter in the env for k_p ≳ 50 (the torque limit
# 40 kg·cm²/s² saturates for |e| > 40/k_p rad), but explicit Euler at dt = 0.05 s takes
# k_p·dt of the damping away, so ζ < 1 needs a small k_p to stay what its name says:
# the under-damped and oscillating presets use k_p = 25 (analysis:
# agents.policies.analysis.analyze).
# Measured with agents.evaluate.evaluate(controller, 1000, seed=0), default SimpleCar-v0:
#   critically_damped 100 % success, mean time to goal 2.936 s
#   underdamped       100 %, 2.984 s
#   oscillating       100 %, 4.070 s (Euler-unstable; the turn-rate limit keeps it bounded)
#   tuned             100 %, 2.936 s

critically_damped:  # ζ = 1 (k_v2 = 2·√k_p); the best ζ = 1 gains; Euler keeps it ζ = 1 exactly
  k_v1: 1.125
  k_p: 225.0
  k_v2: 30.0

underdamped:  # ζ = 0.35 (0.23 under Euler at dt = 0.05 s): overshoots 31 % (48 % in the env)
  k_v1: 1.125
  k_p: 25.0
  k_v2: 3.5

oscillating:  # ζ = 0 (k_v2 = 0): never settles; Euler even grows it by 3 % per step
  k_v1: 1.125
  k_p: 25.0
  k_v2: 0.0

tuned:  # the best of this law on seeds 10000..10999 (grid over k_p, ζ, k_v1): ζ = 0.9
  k_v1: 1.125
  k_p: 225.0
  k_v2: 27.0
