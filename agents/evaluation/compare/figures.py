"""The comparison's pictures: ``trajectories.png``, ``time_to_goal.png`` and ``compare.gif``.

Colours and preset names come from :mod:`agents.plotting`, so they match every other figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.compare.config import ComparePlan
from agents.evaluation.compare.metrics import PolicyRun, gif_picks, goal_bearings
from agents.evaluation.specs import inference_threads
from agents.plotting import policy_colors, save_figure
from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import THETA, X, Y

__all__ = ["plot_time_to_goal", "plot_trajectories", "write_compare_gif"]

GOAL_COLOR = "#2ea043"
CAR_COLOR = "#333333"
WALL_COLOR = "#3c3c3c"
PANEL_COLOR = "#fbfaf7"
GRID_COLOR = "#e4e1d8"

GIF_SCREEN_SIZE = 320  # [px] per view in compare.gif; the README loop stays small
GIF_FRAME_STEP = 2  # keep every 2nd frame at half the fps: the same real-time speed
GIF_MAX_SECONDS = 8.0  # [s] of each episode shown at most before its last frame
GIF_HOLD_MS = 1200.0  # the last frame of each episode stays this long, to show how it ended


def _describe_bearing(deg: float) -> str:
    a = abs(deg)
    if a < 5.0:
        return "ahead"
    if a > 175.0:
        return "behind"
    return f"{a:.0f}° {'left' if deg > 0 else 'right'}"


def _line_widths(runs: Sequence[PolicyRun]) -> list[float]:
    """The laws' paths often coincide: earlier ones are drawn wider so each stays visible
    under the next; PPO's and the planner's paths go on top at a middle width."""
    laws = [pr.spec.kind == "controller" for pr in runs]
    n_laws = sum(laws)
    law_widths = iter(np.linspace(2.8, 1.4, n_laws) if n_laws > 1 else [2.0])
    return [float(next(law_widths)) if law else 2.0 for law in laws]


def plot_trajectories(
    path: Path,
    runs: Sequence[PolicyRun],
    showcase: Sequence[tuple[str, int]],
    env_config: EnvConfig,
) -> Path:
    """Small multiples: each showcase episode's start and goal, and every policy's path."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    first = runs[0].result
    colors = policy_colors([pr.spec for pr in runs])
    widths = _line_widths(runs)
    n = len(showcase)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.5 * ncols, 3.55 * nrows + 0.55), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    bearings = goal_bearings(first.starts, first.goals)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, (_, k) in zip(axes.flat, showcase, strict=False):
        _draw_panel(ax, k, runs, colors, widths, env_config)
        start, goal = first.starts[k], first.goals[k]
        d = float(np.hypot(*(goal - start[[X, Y]])))
        ax.set_title(f"episode {k}: goal {_describe_bearing(bearings[k])}, {d:.0f} cm",
                     fontsize=9)  # fmt: skip
    handles = [Line2D([], [], color=c, lw=2.2) for c in colors]
    handles += [
        Line2D([], [], marker="o", color=CAR_COLOR, ls="none", ms=6),
        Line2D([], [], marker="o", mfc="none", color=GOAL_COLOR, ls="none", ms=8, mew=1.5),
    ]
    labels = [pr.label for pr in runs] + ["start (arrow: heading)", "goal (radius)"]
    fig.legend(handles, labels, loc="outside upper center", ncol=min(len(labels), 4),
               frameon=False, fontsize=9)  # fmt: skip
    fig.supxlabel("x [cm]", fontsize=9)
    fig.supylabel("y [cm]", fontsize=9)
    return save_figure(fig, path)


def _draw_layout(ax: Any, first: Any, k: int, env_config: EnvConfig) -> None:
    """A task's layout of episode ``k``: a tour's numbered waypoints, the obstacles."""
    from matplotlib.patches import Circle

    from simplecar_env.obstacles import ObstaclesConfig
    from simplecar_env.tour import TourConfig

    if first.layouts is None or not first.layouts.shape[1]:
        return
    row = first.layouts[k]
    if isinstance(env_config, TourConfig):  # the waypoint index, then the waypoints
        points = row[1:].reshape(-1, 2)
        ax.plot(points[:, 0], points[:, 1], color=GOAL_COLOR, lw=0.8, ls=":", zorder=2)
        for j, (wx, wy) in enumerate(points):
            ax.add_patch(Circle((wx, wy), env_config.goal_radius, fill=False, ec=GOAL_COLOR,
                                lw=1.0, zorder=2))  # fmt: skip
            ax.text(wx, wy, str(j + 1), color=GOAL_COLOR, fontsize=7, ha="center",
                    va="center", zorder=2)  # fmt: skip
    elif isinstance(env_config, ObstaclesConfig):
        for ox, oy, r in row.reshape(-1, 3):
            if r > 0:
                ax.add_patch(Circle((ox, oy), r, fc=WALL_COLOR, alpha=0.45, ec="none", zorder=2))


def _draw_panel(
    ax: Any,
    k: int,
    runs: Sequence[PolicyRun],
    colors: Sequence[str],
    widths: Sequence[float],
    env_config: EnvConfig,
) -> None:
    """Episode ``k``: the arena, the goal, every policy's path and outcome, the start."""
    from matplotlib.patches import Circle, Rectangle

    first = runs[0].result
    start, goal = first.starts[k], first.goals[k]
    paths = []
    for pr in runs:
        traj = pr.result.trajectories
        if traj is None:
            raise ValueError(f"{pr.label} was evaluated without trajectories")
        paths.append(traj[k][~np.isnan(traj[k][:, 0])])
    pts = np.vstack([start[None, [X, Y]], goal[None], *paths])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center, half = (lo + hi) / 2.0, max(hi - lo) / 2.0
    half = max(half * 1.15, half + 45.0, 80.0)
    L, radius = env_config.arena_half_size, env_config.goal_radius
    ax.set_facecolor(PANEL_COLOR)
    ax.add_patch(Rectangle((-L, -L), 2 * L, 2 * L, fill=False, ec=WALL_COLOR, lw=1.8))
    ax.add_patch(Circle(goal, radius, fc=GOAL_COLOR, alpha=0.22, ec="none", zorder=2))
    ax.add_patch(Circle(goal, radius, fill=False, ec=GOAL_COLOR, lw=1.4, zorder=2))
    _draw_layout(ax, first, k, env_config)
    for i, (pr, xy, color, lw) in enumerate(zip(runs, paths, colors, widths, strict=True)):
        r = pr.result
        z = 3.0 if pr.spec.kind == "controller" else 3.5
        ax.plot(xy[:, 0], xy[:, 1], color=color, lw=lw, alpha=0.95, zorder=z,
                solid_capstyle="round")  # fmt: skip
        if r.success[k]:
            text = f"{r.time[k]:.2f} s"
        else:
            text = "left the arena" if r.out_of_bounds[k] else "timed out"
            if r.collision is not None and r.collision[k]:
                text = "hit an obstacle"
            if len(xy):
                ax.plot(*xy[-1], marker="x", color=color, ms=7, mew=2, zorder=4)
        ax.text(0.03, 0.97 - 0.075 * i, text, transform=ax.transAxes, color=color,
                fontsize=7.5, va="top", ha="left", fontweight="bold", zorder=6)  # fmt: skip
    theta = start[THETA]
    ax.plot(*start[[X, Y]], "o", color=CAR_COLOR, mec="white", mew=0.8, ms=7, zorder=5)
    tip = start[[X, Y]] + 0.32 * half * np.array([math.cos(theta), math.sin(theta)])
    ax.annotate(
        "",
        xy=tip,
        xytext=start[[X, Y]],
        arrowprops={"arrowstyle": "-|>", "color": CAR_COLOR, "lw": 1.6, "shrinkA": 0,
                    "shrinkB": 0, "mutation_scale": 12},
        zorder=5,
    )  # fmt: skip
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7, length=2)
    ax.grid(True, color=GRID_COLOR, lw=0.6)


def plot_time_to_goal(path: Path, runs: Sequence[PolicyRun], episodes: int) -> Path:
    """Time to goal per policy: violins over successes, and the share solved by time t."""
    from matplotlib.figure import Figure

    colors = policy_colors([pr.spec for pr in runs])
    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    ax_v, ax_c = fig.subplots(1, 2, width_ratios=[1.15, 1.0])
    times = [pr.result.time[pr.result.success] for pr in runs]
    positions = [i for i, t in enumerate(times) if len(t) > 1]
    if positions:
        parts = ax_v.violinplot([times[i] for i in positions], positions=positions, widths=0.8,
                                showextrema=False)  # fmt: skip
        for body, i in zip(parts["bodies"], positions, strict=True):
            body.set_facecolor(colors[i])
            body.set_edgecolor(colors[i])
            body.set_alpha(0.35)
    for i, t in enumerate(times):
        if len(t) == 0:
            continue
        q1, med, q3 = np.percentile(t, [25, 50, 75])
        ax_v.vlines(i, q1, q3, color=colors[i], lw=5)
        ax_v.plot(i, med, "o", color="white", mec=colors[i], ms=6, zorder=3)
        ax_v.hlines(np.mean(t), i - 0.22, i + 0.22, color="black", lw=1.4, zorder=4)
    ax_v.set_xticks(range(len(runs)), [pr.label for pr in runs], rotation=15, fontsize=9)
    ax_v.set_ylabel("time to goal [s] (successful episodes)")
    ax_v.set_title("distribution (bar: quartiles, ○ median, — mean)", fontsize=10)
    ax_v.grid(True, axis="y", color=GRID_COLOR)
    ax_v.set_ylim(bottom=0)

    t_max = max((float(t.max()) for t in times if len(t)), default=1.0)
    for pr, t, color in zip(runs, times, colors, strict=True):
        t = np.sort(t)
        rate = len(t) / episodes
        xs = np.concatenate([[0.0], t, [t_max * 1.05]])
        ys = np.concatenate([[0.0], np.arange(1, len(t) + 1) / episodes, [rate]])
        ax_c.step(xs, ys, where="post", color=color, lw=1.8,
                  label=f"{pr.label} ({100 * rate:.1f} %)")  # fmt: skip
    ax_c.set_xlim(0, t_max * 1.05)
    ax_c.set_ylim(0, 1.02)
    ax_c.set_xlabel("time t [s]")
    ax_c.set_ylabel("share of episodes at the goal by t")
    ax_c.set_title(f"reached by time t ({episodes} episodes; legend: success rate)", fontsize=10)
    ax_c.grid(True, color=GRID_COLOR)
    ax_c.legend(loc="lower right", fontsize=8.5, frameon=False)
    return save_figure(fig, path)


def write_compare_gif(
    path: Path,
    runs: Sequence[PolicyRun],
    plan: ComparePlan,
    showcase: Sequence[tuple[str, int]],
) -> Path:
    """The baseline beside PPO (else beside the first other policy) on a couple of episodes."""
    from agents.evaluation.record import Recorder, write_gif

    config = plan.config
    base = next(pr for pr in runs if pr.spec.spec == plan.baseline)
    others = [pr for pr in runs if pr is not base]
    other = next((pr for pr in others if pr.spec.learned), others[0] if others else None)
    pair = [base] if other is None else [base, other]
    recorder = Recorder(
        [(pr.label, pr.policy) for pr in pair],
        plan.env_config.replace(screen_size=GIF_SCREEN_SIZE),
        config.task,
    )
    frames: list[np.ndarray] = []
    durations: list[float] = []
    step_ms = 1000.0 * GIF_FRAME_STEP / recorder.fps
    try:
        for k in gif_picks(showcase, config.gif_episodes):
            with inference_threads(1):
                episode = list(recorder.episode(config.seed + k))
            # At most GIF_MAX_SECONDS of it, so a policy that times out keeps the loop short;
            # the last frame always shows how it ended.
            shown = min(len(episode) - 1, round(GIF_MAX_SECONDS * recorder.fps))
            keep = list(range(0, shown, GIF_FRAME_STEP)) + [len(episode) - 1]
            frames += [episode[i] for i in keep]
            durations += [step_ms] * (len(keep) - 1) + [GIF_HOLD_MS]
    finally:
        recorder.close()
    write_gif(path, frames, durations=durations)
    return path
