# Presets of the sampling model-predictive planner (agents/policies/mpc.py), one per key;
# the policy spec mpc:NAME drives with preset NAME; mpc alone is the task's own preset
# (agents/suite.py: quick on SimpleCar-v0 and Arrive, long on Tour, default on Obstacles).
# Every key is optional (the defaults of PlannerSettings); unknown keys are refused.
#   horizon [steps]     how far each candidate looks ahead
#   samples             candidate action sequences per car per iteration
#   iterations          sample-and-update rounds per step
#   noise               std of the candidates around the plan (normalised action)
#   temperature [s]     MPPI's λ: a candidate weighs exp(−(cost − best) / λ)
#   collision_cost, out_of_bounds_cost [s]   added when a candidate touches or leaves
#   heading_weight      weight of the time to turn to the target in the cost to go
#   control_weight [s]  cost of ‖u‖² per second
# A candidate's cost is its predicted time to finish [s]: the steps it drives, then a
# straight-line time to go (full force, braking where the task needs a stop) over the rest
# of the route. Cost per decision: samples · horizon · iterations car steps per car.

default:  # SimpleCarObstacles-v0's: going round an obstacle needs the second iteration
  horizon: 30
  samples: 128
  iterations: 2

quick:  # SimpleCar-v0's and SimpleCarArrive-v0's: a quarter of default's cost, as fast (0.6 %)
  horizon: 30
  samples: 64
  iterations: 1

long:  # SimpleCarTour-v0's (agents/suite.py): a tour's turns need the longer look ahead
  horizon: 50
  samples: 128
  iterations: 1
  heading_weight: 0.3

thorough:  # the strongest search here, 13× long's car steps (8× its wall time): the tightest reference for a tour
  horizon: 80
  samples: 512
  iterations: 2
  heading_weight: 0.3
