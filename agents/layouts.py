"""Folder layouts: the file names of a ``simplecar train`` run folder and of a
``simplecar compare`` results folder, and the tests that tell the two apart.

The writers (:mod:`agents.sb3.run`, :mod:`agents.evaluation.compare`) name their files from
here, and a tool that must not write over the other's folder (``compare --out`` a run, ``train
--run-dir`` a comparison) asks :func:`is_run_folder` or :func:`is_compare_folder`. One module
low in the house, importing nothing of the project, so that neither side imports the other.
"""

from __future__ import annotations

import os
from pathlib import Path

# -- a run folder (simplecar train) --------------------------------------------------------
CONFIG_FILE = "config.yaml"
COMMAND_FILE = "command.txt"
MODEL_FILE = "model.zip"
BEST_MODEL_FILE = "best_model.zip"
STATS_SUFFIX = ".npz"  # normalisation statistics; ".pkl" is the old, pickled format
BUFFER_SUFFIX = ".npz"  # an off-policy checkpoint's replay buffer
KEEP_BUFFERS = 2  # replay buffers kept: the newest checkpoint's and one to fall back to
LEGACY_STATS_SUFFIX = ".pkl"
VECNORMALIZE_FILE = "vecnormalize" + STATS_SUFFIX
BEST_VECNORMALIZE_FILE = "best_vecnormalize" + STATS_SUFFIX
EVALUATIONS_FILE = "evaluations.npz"
CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_PREFIX = "rl_model"  # SB3 CheckpointCallback's default, so its tools apply
BUFFER_GLOB = f"{CHECKPOINT_PREFIX}_replay_buffer_*_steps{BUFFER_SUFFIX}"
TENSORBOARD_DIR = "tb"
LEARNING_CURVE_FILE = "learning_curve.png"
RUN_FILES = (MODEL_FILE, BEST_MODEL_FILE, VECNORMALIZE_FILE, BEST_VECNORMALIZE_FILE)

RUN_MARKER = ".simplecar-run"  # written first into every run folder; names what it is


def is_run_folder(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is (or was begun as) a ``simplecar train`` run folder.

    A folder holding the marker, a checkpoints folder or a model counts, so that no other
    tool (``compare --out``, say) writes over a run, not even one killed before it saved.
    """
    path = Path(path)
    if not path.is_dir():
        return False
    return any((path / name).exists() for name in (RUN_MARKER, CHECKPOINT_DIR, *RUN_FILES))


# -- a results folder (simplecar compare) --------------------------------------------------
SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"
EPISODES_NPZ = "episodes.npz"
TRAJECTORIES_PNG = "trajectories.png"
TIME_TO_GOAL_PNG = "time_to_goal.png"
COMPARE_GIF = "compare.gif"
CONFIG_YAML = "config.yaml"
COMMAND_TXT = "command.txt"


def is_compare_folder(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` holds the results of a ``simplecar compare`` run (its summary.json)."""
    return (Path(path) / SUMMARY_JSON).is_file()
