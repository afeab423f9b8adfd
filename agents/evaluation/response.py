"""``simplecar response``: the control law's heading step response for each gain preset.

The model's three regimes (critically damped, under-damped, pure oscillation), computed. The
car starts at rest at the origin heading θ = 0, with the goal fixed at bearing θ_d; the force
is held at 0 so v stays 0 and only the heading loop acts:

    θ̈ = k_p (θ_d − θ) − k_v2 θ̇

Each response is simulated by :class:`~simplecar_env.env.SimpleCarEnv` itself (its step is
:func:`simplecar_env.dynamics.integrate`, the one copy of the physics), the torque coming from
the controller's own :meth:`~agents.policies.law.ProportionalDampingController.predict`. The
figure has two panels:

- **linear**: a fine dt (default 0.5 ms) with torque and turn-rate limits far out of reach
  (``linear_config``), i.e. the law's continuous-time regimes. Explicit Euler still grows an
  undamped oscillation by about exp(π√k_p·dt) per period (2.4 % at k_p = 225, dt = 0.5 ms).
- **SimpleCar-v0**: the env's dt = 0.05 s, |τ| ≤ 40 and |ω| ≤ 4 rad/s. Saturation makes the
  loop bang-bang while |k_p·e| > max_torque, and caps the turn rate; an undamped law then
  settles into a limit cycle instead of growing.

Overshoot is in percent of θ_d; the settling time is the 2 % one (the first time after which
|θ − θ_d| stays within 2 % of |θ_d|; ``inf`` if it never does within the duration).

Usage: ``simplecar response [--out results/step_response.png] [--theta-d 1.0] [--duration 3]
[--config MY_PRESETS.yaml] [--presets NAME ...]``, or ``python -m agents.evaluation.response ...``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.options import add_options, check_output_path, given, option, probe_folder
from agents.outputs import check_file_fresh, overwrite_option
from agents.plotting import preset_color, preset_label, save_figure
from agents.policies.analysis import analyze
from agents.policies.gains import REGIMES, Gains
from agents.policies.law import ProportionalDampingController
from agents.suite import load_gains
from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import THETA, CarParams
from simplecar_env.env import SimpleCarEnv
from simplecar_env.settings import check_settings
from simplecar_env.validate import echo, number

DEFAULT_OUT = Path("results/step_response.png")
SETTLING_BAND = 0.02  # the 2 % settling criterion
GOAL_DISTANCE = 100.0  # the fixed goal's distance from the car [cm]; the car never moves
UNSATURATED_LIMIT = 1e6  # max_torque and max_turn_rate of the linear panel, never reached


def linear_config(dt: float = 5e-4) -> EnvConfig:
    """SimpleCar-v0's config with step ``dt`` [s] and torque/turn-rate limits out of reach."""
    car = CarParams(dt=dt, max_torque=UNSATURATED_LIMIT, max_turn_rate=UNSATURATED_LIMIT)
    return EnvConfig(car=car)


@dataclass(frozen=True)
class StepResponse:
    """θ(t) of one heading step, with its overshoot and settling time."""

    name: str
    gains: Gains
    theta_d: float  # the fixed desired heading [rad]
    t: np.ndarray  # (T + 1,) times [s]
    theta: np.ndarray  # (T + 1,) heading, unwrapped [rad]

    @property
    def overshoot(self) -> float:
        """Peak excursion past θ_d, in percent of θ_d (0 if it never passes it)."""
        return overshoot_percent(self.theta, self.theta_d)

    @property
    def settling_time(self) -> float:
        """2 % settling time [s]; ``inf`` if θ is outside the band at the end."""
        return settling_time(self.t, self.theta, self.theta_d)

    @property
    def peak_time(self) -> float:
        """Time of the largest excursion past θ_d [s] (of the closest approach if none)."""
        return float(self.t[np.argmax((self.theta - self.theta_d) * np.sign(self.theta_d))])


def overshoot_percent(theta: np.ndarray, theta_d: float) -> float:
    """100 · max(θ − θ_d) / θ_d for a step toward ``theta_d`` from 0, at least 0 [%]."""
    excess = (np.asarray(theta) - theta_d) * np.sign(theta_d)
    return float(max(0.0, np.max(excess)) / abs(theta_d) * 100.0)


def settling_time(t: np.ndarray, theta: np.ndarray, theta_d: float) -> float:
    """First time after which |θ − θ_d| <= 2 % of |θ_d| for good [s]; inf if never."""
    outside = np.flatnonzero(np.abs(np.asarray(theta) - theta_d) > SETTLING_BAND * abs(theta_d))
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < len(t) else math.inf


def heading_step_response(
    controller: ProportionalDampingController,
    theta_d: float = 1.0,
    duration: float = 3.0,
    name: str = "",
) -> StepResponse:
    """Simulate the heading step of ``controller`` in its own env config (see module doc).

    Args:
        controller: the law; its ``config`` sets dt and the limits (``linear_config`` for the
            unsaturated regimes, ``EnvConfig()`` for SimpleCar-v0's).
        theta_d: desired heading [rad], 0 < |θ_d| < π.
        duration: simulated time [s].
        name: a label for the result.
    """
    _check_theta_d(theta_d)
    cfg = controller.config
    steps = _check_duration(duration, cfg.car.dt)
    env = SimpleCarEnv(config=cfg)
    goal = GOAL_DISTANCE * np.array([math.cos(theta_d), math.sin(theta_d)])
    obs, _ = env.reset(options={"start": [0.0, 0.0, 0.0, 0.0, 0.0], "goal": goal})
    theta = np.empty(steps + 1)
    theta[0] = 0.0
    action = np.zeros(2, dtype=np.float32)
    for k in range(steps):
        action[1] = controller.predict(obs)[0][1]  # action[0] = 0: f = 0 holds v at 0
        obs, *_ = env.step(action)
        theta[k + 1] = env.state[THETA]
    env.close()
    return StepResponse(
        name=name,
        gains=controller.gains,
        theta_d=float(theta_d),
        t=np.arange(steps + 1) * cfg.car.dt,
        theta=np.unwrap(theta),
    )


def _check_theta_d(theta_d: Any) -> float:
    theta_d = number("theta_d", theta_d)
    if not 0.0 < abs(theta_d) < math.pi:
        raise ValueError(f"theta_d must satisfy 0 < |theta_d| < pi rad, got {theta_d!r}")
    return theta_d


def _check_duration(duration: Any, dt: float) -> int:
    duration = number("duration", duration, gt=0.0)
    ratio = duration / dt
    if ratio > 2_000_000:  # as a float first: 1e300 / 1e-300 is inf, which round() refuses
        raise ValueError(f"duration / dt = {ratio:.3g} steps is too many (at most 1,000,000)")
    steps = round(ratio)
    if steps < 2:
        raise ValueError(f"duration ({duration} s) must span at least 2 steps of dt = {dt} s")
    if steps > 1_000_000:
        raise ValueError(f"duration / dt = {steps:,} steps is too many (at most 1,000,000)")
    return steps


# ---------------------------------------------------------------------------------------
# The figure


@dataclass(frozen=True)
class ResponseArgs:
    """Options of ``simplecar response``; every field is a flag."""

    out: Path = option(DEFAULT_OUT, "PNG to write", metavar="PNG")
    theta_d: float = option(1.0, "the fixed desired heading", unit="rad")
    duration: float = option(3.0, "simulated time", unit="s")
    config: Path | None = option(
        None,
        "a controller YAML holding the presets, or a shipped one by name (controller_arrive); "
        "default: the shipped presets",
        metavar="NAME|YAML",
    )
    dt: float = option(5e-4, "integration step of the linear panel", unit="s", gt=0.0)
    presets: tuple[str, ...] = option(REGIMES, "presets to plot", metavar="NAME", many=True)
    overwrite: bool = overwrite_option()

    _field_label = ""  # messages name a field bare: "dt must be > 0"

    def __post_init__(self) -> None:
        object.__setattr__(self, "theta_d", _check_theta_d(self.theta_d))
        if self.config is not None:  # a shipped presets file's name, or a path
            from agents.configs import resolve

            object.__setattr__(self, "config", resolve(self.config, "presets"))
        check_settings(self)  # every declared setting (dt), in declaration order
        _check_duration(self.duration, self.dt)
        _check_duration(self.duration, EnvConfig().car.dt)
        if not self.presets:
            raise ValueError("presets must name at least one preset")
        for name in self.presets:  # the file and the names, before anything is simulated
            load_gains(name, self.config)
        if Path(self.out).suffix.lower() != ".png":
            raise ValueError(f"out must be a .png path, got {echo(str(self.out))}")
        check_output_path("out", self.out, folder=False)


def compute_responses(
    args: ResponseArgs,
) -> tuple[list[StepResponse], list[StepResponse]]:
    """The (linear, SimpleCar-v0) step responses of every preset in ``args``."""
    linear: list[StepResponse] = []
    env: list[StepResponse] = []
    for name in args.presets:
        gains = load_gains(name, args.config)
        for cfg, results in ((linear_config(args.dt), linear), (EnvConfig(), env)):
            ctrl = ProportionalDampingController(gains, cfg)
            results.append(heading_step_response(ctrl, args.theta_d, args.duration, name))
    return linear, env


def plot_step_responses(
    linear: Sequence[StepResponse],
    env: Sequence[StepResponse],
    out: str | os.PathLike[str],
    linear_dt: float,
    env_config: EnvConfig | None = None,
) -> Path:
    """Draw both panels (see the module doc) and write the PNG atomically; returns its path."""
    from matplotlib.figure import Figure

    car = (env_config or EnvConfig()).car
    theta_d = linear[0].theta_d
    fig = Figure(figsize=(12.5, 5.6), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    panels = (
        (linear, linear_dt, f"the law, linear: dt = {linear_dt * 1e3:g} ms, τ and ω unlimited"),
        (
            env,
            car.dt,
            f"in SimpleCar-v0: dt = {car.dt * 1e3:g} ms, |τ| ≤ {car.max_torque:g} kg·cm²/s², "
            f"|ω| ≤ {car.max_turn_rate:g} rad/s",
        ),
    )
    for ax, (responses, dt, title) in zip(axes, panels, strict=True):
        band = SETTLING_BAND * abs(theta_d)
        ax.axhspan(theta_d - band, theta_d + band, color="0.85", zorder=0)
        ax.axhline(theta_d, color="0.3", lw=1.0, ls="--", zorder=1)
        for k, r in enumerate(responses):
            colour = preset_color(r.name, k)
            g = r.gains
            zeta = analyze(g, dt, warn=False).euler_damping_ratio
            ts = r.settling_time
            ts_text = f"settles in {ts:.2f} s" if math.isfinite(ts) else "never settles"
            label = (
                f"{preset_label(r.name)}: k_p = {g.k_p:g}, k_v2 = {g.k_v2:g}, "
                f"ζ = {g.damping_ratio:.2g}"
                + ("" if dt == linear_dt else f" (Euler: {zeta:.2f})")
                + f"\n    overshoot {r.overshoot:.1f} %, {ts_text}"
            )
            ax.plot(r.t, r.theta, color=colour, lw=1.8, label=label, zorder=3)
            if r.overshoot > 0.05:
                tp = r.peak_time
                peak = r.theta_d * (1 + r.overshoot / 100)
                ax.plot(tp, peak, "o", color=colour, ms=5, zorder=4)
                ax.annotate(
                    f"+{r.overshoot:.0f} %",
                    (tp, peak),
                    xytext=(0, 6),
                    textcoords="offset points",
                    ha="center",
                    color=colour,
                    fontsize=9,
                )
            if math.isfinite(ts):
                ax.plot(ts, r.theta_d, marker="v", color=colour, ms=9, mec="white", zorder=5)
        ax.set_title(title, fontsize=10.5)
        ax.set_xlabel("time t [s]")
        ax.set_xlim(0, responses[0].t[-1])
        ax.grid(alpha=0.3)
        ax.legend(
            loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=8.5, frameon=False, ncol=1
        )
    axes[0].set_ylabel("heading θ [rad]")
    everything = np.concatenate([r.theta for r in (*linear, *env)])
    lo, hi = min(0.0, float(everything.min())), float(everything.max())
    axes[0].set_ylim(lo - 0.05 * (hi - lo), hi + 0.12 * (hi - lo))
    axes[0].text(
        0.02,
        0.98,
        f"θ_d = {theta_d:g} rad (dashed), ±2 % band shaded\n▼ 2 % settling time   ● peak",
        transform=axes[0].transAxes,
        va="top",
        fontsize=9,
    )
    fig.suptitle(
        "Heading step response of τ = I·(k_p·(θ_d − θ) − k_v2·ω) from rest, "
        "force held at 0 so v = 0",
        fontsize=12,
    )
    return save_figure(fig, out)


# ---------------------------------------------------------------------------------------
# CLI


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_options(parser, ResponseArgs)


def run(args: argparse.Namespace) -> int:
    opts = ResponseArgs(**given(args, ResponseArgs))
    check_file_fresh(opts.out, overwrite=opts.overwrite)  # an earlier run's figure: kept
    probe_folder("out", Path(opts.out).parent)  # a folder we cannot write fails before the work
    linear, env = compute_responses(opts)
    path = plot_step_responses(linear, env, opts.out, opts.dt)
    print(f"{'preset':<18} {'zeta':>5} {'overshoot':>20} {'settling (2 %)':>22}")
    print(f"{'':<18} {'':>5} {'linear':>10}{'env':>10} {'linear':>11}{'env':>11}")
    for lin, e in zip(linear, env, strict=True):
        print(
            f"{lin.name:<18} {lin.gains.damping_ratio:5.2f} {lin.overshoot:9.1f}%"
            f"{e.overshoot:9.1f}% {_fmt_time(lin.settling_time):>11}"
            f"{_fmt_time(e.settling_time):>11}"
        )
    print(f"wrote {path}")
    return 0


def _fmt_time(t: float) -> str:
    return f"{t:.3f} s" if math.isfinite(t) else "never"


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["response", *sys.argv[1:]]))
