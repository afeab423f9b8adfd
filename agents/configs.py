"""``simplecar configs``: the shipped configs, by name, from any install.

Every config the project ships lives inside the package, in ``agents/data/`` (so a wheel has
them); the repository's ``configs/`` holds the same files for a clone's user to open and edit,
and a test keeps the two equal. :data:`SHIPPED` names each one, says which command takes it
and what it is.

``simplecar configs`` lists them; ``simplecar configs NAME`` prints one, so that
``simplecar configs ppo_arrive > my.yaml`` gives a file to edit. A command's ``--config``
takes a path or a shipped name (:func:`resolve`): an existing path wins; else a name, with or
without ``.yaml``, of a shipped config of that command; else a one-line error naming the
missing file and the valid names. So ``simplecar train --config ppo_arrive`` trains the shipped
``SimpleCarArrive-v0`` model's recipe from any folder.
"""

from __future__ import annotations

import argparse
import difflib
import sys
import textwrap
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

__all__ = ["DATA_DIR", "KINDS", "SHIPPED", "ShippedConfig", "add_arguments", "config_text",
           "listing", "lookup", "resolve", "run"]  # fmt: skip

# The package's data folder (the controller presets are read from it too): a plain folder in
# a wheel's install and in the checkout.
DATA_DIR = Path(str(resources.files("agents").joinpath("data")))

# kind -> (the listing's FOR column, whose or what a config of this kind is, for messages)
KINDS: dict[str, tuple[str, str]] = {
    "train": ("train", "simplecar train's"),
    "compare": ("compare", "simplecar compare's"),
    "env": ("--env", "an env config (a copy of it is an --env FILE or a train config's env)"),
    "presets": ("--policy", "a presets file (a copy is --policy controller:FILE.yaml:NAME)"),
    "planner": ("--policy", "the planner's presets file (a copy is --policy mpc:FILE.yaml:NAME)"),
    "rl-zoo": ("rl_zoo3", "rl-baselines3-zoo's hyperparameters (--conf-file FILE)"),
}


@dataclass(frozen=True)
class ShippedConfig:
    """One shipped config: its file under ``agents/data/``, its kind, its task, what it is."""

    file: str
    kind: str
    task: str  # an rl-zoo file's first entry's
    about: str
    more_tasks: tuple[str, ...] = ()  # an rl-zoo file's other entries' (one per env id)

    @property
    def tasks(self) -> tuple[str, ...]:
        """Every task the file is for: an rl-zoo file holds an entry for each."""
        return (self.task, *self.more_tasks)

    @property
    def path(self) -> Path:
        return DATA_DIR / self.file


def _recipe(algo: str, task: str, about: str, model: str | None) -> tuple[str, str]:
    """(task, description) of a train config; ``model``: the shipped model it trained."""
    shipped = f": the shipped {model} model's recipe" if model else ""
    return task, f"{algo} on {task}{about}{shipped}"


_TRAIN = {
    "ppo": _recipe("PPO", "SimpleCar-v0", ", the defaults", "ppo"),
    "ppo_arrive": _recipe("PPO", "SimpleCarArrive-v0", " (reach and stop)", "ppo"),
    "ppo_tour": _recipe("PPO", "SimpleCarTour-v0", " (waypoints in order)", "ppo"),
    "ppo_obstacles": _recipe("PPO", "SimpleCarObstacles-v0", " (range rays)", "ppo"),
    "ppo_robust": _recipe("PPO", "SimpleCarArrive-v0", ", a random car each episode", "ppo:robust"),
    "sac_her": _recipe("SAC + HER", "SimpleCarGoal-v0", ", sparse reward", "sac"),
    "tqc_her": _recipe("TQC + HER", "SimpleCarGoal-v0", ": sac_her with TQC's critics", None),
}
_PRESETS = {
    "controller": "SimpleCar-v0",
    "controller_arrive": "SimpleCarArrive-v0",
    "controller_tour": "SimpleCarTour-v0",
    "controller_obstacles": "SimpleCarObstacles-v0",
}
# rl-zoo file -> the train configs it holds, each its task's entry (agents.rl_zoo.entries
# writes them from the suite; a test holds the two equal)
_RL_ZOO = {
    "ppo": ("ppo", "ppo_arrive", "ppo_tour", "ppo_obstacles"),
    "ppo_robust": ("ppo_robust",),
    "sac": ("sac_her",),
    "tqc": ("tqc_her",),
}


def _and(names: tuple[str, ...]) -> str:
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


# name -> the shipped config, in the listing's order (a command's own first)
SHIPPED: dict[str, ShippedConfig] = {
    **{
        name: ShippedConfig(f"{name}.yaml", "train", task, about)
        for name, (task, about) in _TRAIN.items()
    },
    "compare": ShippedConfig(
        "compare.yaml", "compare", "SimpleCar-v0",
        "simplecar compare's defaults, each key explained",
    ),
    "env": ShippedConfig(
        "env.yaml", "env", "SimpleCar-v0",
        "SimpleCar-v0's car and episode constants (EnvConfig); a copy is an --env FILE",
    ),
    **{
        name: ShippedConfig(
            f"{name}.yaml", "presets", task,
            f"the law's gain presets on {task}; a copy is --policy controller:FILE.yaml:NAME",
        )
        for name, task in _PRESETS.items()
    },
    "planner": ShippedConfig(
        "planner.yaml", "planner", "SimpleCar-v0",
        "the planner's presets (mpc, every task); a copy is --policy mpc:FILE.yaml:NAME",
        ("SimpleCarArrive-v0", "SimpleCarTour-v0", "SimpleCarObstacles-v0"),
    ),
    **{
        f"rl_zoo/{file}": ShippedConfig(
            f"rl_zoo/{file}.yml", "rl-zoo", _TRAIN[recipes[0]][0],
            f"{_and(recipes)} in rl-baselines3-zoo's terms"
            f"{', an entry per task' if len(recipes) > 1 else ''} (--conf-file FILE)",
            tuple(_TRAIN[name][0] for name in recipes[1:]),
        )
        for file, recipes in _RL_ZOO.items()
    },
}  # fmt: skip


def _name(text: str) -> str:
    """A config's name as typed, without its ``.yaml``/``.yml``."""
    for suffix in (".yaml", ".yml"):
        if text.endswith(suffix):
            return text[: -len(suffix)]
    return text


def _nearest_first(word: str, names: list[str]) -> list[str]:
    close = difflib.get_close_matches(word, names, n=len(names), cutoff=0.5)
    return close + [n for n in names if n not in close]


def lookup(name: str) -> ShippedConfig:
    """The shipped config ``name`` (``.yaml`` optional); ``ValueError`` listing the valid
    names, the nearest first."""
    entry = SHIPPED.get(_name(name))
    if entry is None:
        names = ", ".join(_nearest_first(_name(name), list(SHIPPED)))
        raise ValueError(f"unknown config {name!r}; the shipped ones: {names}")
    return entry


def config_text(name: str) -> str:
    """The text of the shipped config ``name``, as the file holds it."""
    return lookup(name).path.read_text(encoding="utf-8")


def resolve(value: str | Path, kind: str, *, flag: str = "--config") -> Path:
    """The file ``--config VALUE`` of a ``kind`` command (``"train"``, ``"compare"``) names.

    An existing path wins; else the shipped config of that name, which must be of ``kind``;
    else ``ValueError``, one line naming the missing file and ``kind``'s shipped names.
    """
    text = str(value)
    if text and Path(text).is_file():  # a folder named like a shipped config is no file
        return Path(text)
    own = [name for name, entry in SHIPPED.items() if entry.kind == kind]
    entry = SHIPPED.get(_name(text))
    if entry is not None and entry.kind == kind:
        return entry.path
    stem = _name(Path(text).name)
    valid = (
        f"the shipped {kind} configs: {', '.join(_nearest_first(stem, own))}"
        if own
        else f"simplecar {kind} has no shipped config"
    )
    if entry is not None:
        raise ValueError(
            f"{flag} {text}: the shipped {_name(text)} is {KINDS[entry.kind][1]}, not a {kind} "
            f"config; {valid}"
        )
    hint = (
        f" (a wheel has no configs/ folder: the same file ships as {flag} {stem})"
        if stem in own and Path(text).parent.name == "configs"  # a clone's path, in a wheel
        else ""
    )
    raise ValueError(f"{flag} {text}: no such file, nor a shipped config{hint}; {valid}")


def listing(width: int = 80) -> str:
    """The table ``simplecar configs`` prints: name, the command that takes it, what it is."""
    name_w = max(len(n) for n in SHIPPED)
    for_w = max(len(label) for label, _ in KINDS.values())
    indent = " " * (name_w + for_w + 4)
    lines = [f"{'NAME'.ljust(name_w)}  {'FOR'.ljust(for_w)}  WHAT"]
    for name, entry in SHIPPED.items():
        head = f"{name.ljust(name_w)}  {KINDS[entry.kind][0].ljust(for_w)}  "
        lines += textwrap.wrap(entry.about, width, initial_indent=head, subsequent_indent=indent,
                               break_on_hyphens=False)  # fmt: skip
    footer = (
        "simplecar configs NAME prints one (simplecar configs NAME > my.yaml: a copy to edit); "
        "--config takes a NAME as well as a file: simplecar train --config ppo_arrive."
    )
    return "\n".join([*lines, "", *textwrap.wrap(footer, width)])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "name", nargs="?", metavar="NAME",
        help="print this shipped config's file (default: list them all)",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    if args.name is None:
        print(listing())
    else:
        sys.stdout.write(config_text(args.name))
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["configs", *sys.argv[1:]]))
