"""The control law as policies: what SB3's models are measured against.

| module      | what it holds                                                               |
|-------------|-----------------------------------------------------------------------------|
| `law`       | ProportionalDampingController: the model's law (the reach law)              |
| `potential` | PotentialFieldController: the law bent around obstacles by the rays (Khatib) |
| `gains`     | Gains, the preset names, the law's presets files                            |
| `presets`   | a presets file (name -> settings) read and checked: the law's, the planner's |
| `analysis`  | the loops under explicit Euler: poles, stability bounds, critical car ratios |
| `mpc`       | the planner (privileged sampling MPC): presets, scenes, the Planner policy  |
| `mpc_search` | the planner's compiled search: rollouts through dynamics.integrate          |

A policy is anything with SB3's ``predict`` (:class:`agents.evaluate.Policy`). Which task runs
which law on which presets file is :mod:`agents.suite`'s; a trained model as a policy is
:mod:`agents.sb3.inference`'s (it needs SB3's model files). Nothing here imports torch.
"""
