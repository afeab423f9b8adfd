"""The SB3 tests' shared fixture: one tiny finished run per session."""

import pytest
from helpers import tiny

from agents.sb3.train import train


@pytest.fixture(scope="session")
def run(tmp_path_factory):
    """A tiny finished run with VecNormalize statistics."""
    folder = tmp_path_factory.mktemp("runs") / "run"
    train(tiny(normalize=True, **{"policy.mirror": False}), folder)
    return folder
