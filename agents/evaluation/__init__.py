"""Policies on seeded episodes: the tools that run them and what they write.

| module             | what it holds                                                        |
|--------------------|----------------------------------------------------------------------|
| `specs`            | ``controller:NAME`` / ``ppo:PATH`` / ``sac`` … strings -> policies      |
| `compare/`         | ``simplecar compare``: every policy on the same episodes, statistics |
| `benchmark`        | ``simplecar benchmark``: every task's tuned law and shipped model    |
| `robustness`       | ``simplecar robustness``: the policies on cars they were not built for |
| `robustness_plots` | its figures                                                          |
| `record`           | ``simplecar record``: rollouts rendered to MP4                       |
| `response`         | ``simplecar response``: the law's heading step response per preset   |

The one evaluator they share is :func:`agents.evaluate.evaluate` (SB3's training callbacks use
it too, so it stands below this layer).
"""
