"""``simplecar compare``: the control law and PPO on the same seeded episodes, with statistics.

    simplecar compare                       # the four law presets and the shipped PPO model
    simplecar compare --policy controller:tuned --policy ppo:runs/my-run --episodes 200
    python -m agents.evaluation.compare --no-gif       # the same, without the simplecar script

Every policy drives the identical episodes: episode k is what ``SimpleCar-v0`` produces after
``reset(seed=seed + k)`` (``seed`` 0 by default; PPO training evaluates on other seeds), all
of them at once on the native vector env, deterministically (:func:`agents.evaluate.evaluate`).

Per policy (:mod:`agents.evaluation.compare.stats`; 95 % intervals):

- success rate, Wilson interval;
- time to goal over successes [s]: mean and median, percentile bootstrap intervals;
- path-length ratio over successes: path driven / the straight line from the start to the
  goal circle (start-to-goal distance − goal radius), so 1 is the shortest possible path;
- control effort: the mean over episodes of each episode's mean ‖u‖² (normalised action);
- final distance to the goal over failures [cm] ("—" when there are none);
- paired time difference against the baseline (``controller:critically_damped`` unless
  ``--baseline``) and against ``controller:tuned`` when it is in the set: policy − baseline
  over the episodes both solve, mean and bootstrap interval (negative = faster), overall and
  by where the goal starts relative to the car (ahead: |bearing| ≤ 45°, side, behind: > 135°).

Output folder (``--out``, default ``results/``)::

    summary.json       every metric with its interval, per policy; parameters; versions
    summary.md         the table (and the by-bearing table), ready to paste into a README
    episodes.npz       per-episode outcomes, one array per policy and quantity
    trajectories.png   the same few start/goal pairs driven by every policy
    time_to_goal.png   the time-to-goal distribution of every policy
    compare.gif        PPO vs the baseline (or two presets) side by side, a short loop
    config.yaml        the resolved CompareConfig (env and policy list spelled out):
                       ``simplecar compare --config results/config.yaml`` reruns it
    command.txt        the command line

Settings come from :class:`CompareConfig` (``--config YAML``, e.g. ``configs/compare.yaml``);
flags override it.

| module    | what it holds                                                            |
|-----------|--------------------------------------------------------------------------|
| `config`  | CompareConfig (every setting, its YAML key and its flag), file names;    |
|           | ComparePlan: the config resolved once (`resolve`), read as data below    |
| `metrics` | per-policy and paired metrics, goal bearings, the showcase episodes      |
| `stats`   | Wilson and bootstrap intervals, paired differences                       |
| `report`  | the summary dict, summary.json / summary.md / episodes.npz, the terminal |
| `figures` | trajectories.png, time_to_goal.png, compare.gif                          |
| `runner`  | :func:`compare`: resolve, load, evaluate, write                          |
| `cli`     | ``simplecar compare``'s flags                                            |
"""

from agents.evaluation.compare.config import CompareConfig
from agents.evaluation.compare.runner import CompareRun, compare

__all__ = ["CompareConfig", "CompareRun", "compare"]
