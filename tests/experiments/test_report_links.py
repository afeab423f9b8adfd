"""``simplecar report`` writes its files through the project's atomic writer: a link planted
in a shared ``--out`` (at an output, or at the temporary name it once used) is replaced or
left alone, never written through."""

from __future__ import annotations

import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments.report import ReportConfig, report  # noqa: E402
from agents.experiments.storage import open_storage  # noqa: E402


def _study(path) -> None:
    from optuna.distributions import CategoricalDistribution, IntDistribution
    from optuna.trial import create_trial

    study = optuna.create_study(study_name="t", storage=open_storage(str(path)))
    law = {"success_rate": 1.0, "mean_time": 3.0, "objective": 3.0}
    for seed, value in enumerate([2.5, 3.0, 2.0]):
        study.add_trial(create_trial(
            params={"task": "SimpleCar-v0", "seed": seed},
            distributions={"task": CategoricalDistribution(["SimpleCar-v0"]),
                           "seed": IntDistribution(0, 2**32 - 1)},
            value=value, user_attrs={"law": law, "success_rate": 1.0, "mean_time": value},
        ))  # fmt: skip


def test_a_link_planted_in_the_output_folder_is_never_written_through(tmp_path):
    storage = tmp_path / "t.journal"
    _study(storage)
    out = tmp_path / "out"
    out.mkdir()
    planted = {
        ".report.png.tmp.png": tmp_path / "victim-tmp",  # the fixed name the figure used
        "report.png": tmp_path / "victim-png",
        "report.json": tmp_path / "victim-json",
        "report.md": tmp_path / "victim-md",
    }
    for name, victim in planted.items():
        victim.write_text("precious\n")
        (out / name).symlink_to(victim)
    with pytest.raises(ValueError, match="already holds an earlier run's output"):
        report(ReportConfig(studies=("t",), storages=(str(storage),), out=str(out), reps=50))
    report(ReportConfig(studies=("t",), storages=(str(storage),), out=str(out), reps=50,
                        overwrite=True), say=lambda _: None)  # fmt: skip
    for victim in planted.values():
        assert victim.read_bytes() == b"precious\n", victim
    for name in ("report.png", "report.json", "report.md"):
        assert not (out / name).is_symlink() and (out / name).is_file(), name
    assert (out / "report.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    # only the outputs and the planted link beside them: no temporary file left behind
    assert sorted(p.name for p in out.iterdir()) == sorted(planted)
