"""The report's performance profile holds every run: its τ axis spans the scores."""

import numpy as np
import pytest

from agents.experiments.report import performance_profile


@pytest.mark.parametrize(
    "scores", [[0.08, 1.1, 1.2, 1.3], [1.0, 1.05], [0.9, 3.0, 1.2], [0.0, 1.1]]
)
def test_the_profile_spans_every_score(scores):
    scores = np.array(scores)
    prof = performance_profile(scores.reshape(-1, 1))
    tau, above = np.array(prof["tau"]), np.array(prof["fraction_above"])
    assert tau[0] <= min(0.5, scores.min()) and tau[-1] > max(1.5, scores.max())
    assert above[-1] == 0.0
    assert above[0] == np.mean(scores > tau[0]) and (above[0] == 1.0 or scores.min() == 0.0)
    assert np.all(np.diff(above) <= 0)  # a profile only falls


def test_the_old_fixed_axis_would_have_lost_a_low_run():
    prof = performance_profile(np.array([[0.08], [1.2]]))
    assert prof["tau"][0] < 0.08 < 0.5  # 0.5–1.5 drew this run nowhere
