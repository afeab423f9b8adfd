"""Every user error of ``simplecar``: one line naming the culprit, exit 2, before any work."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import run_error

from agents import cli
from agents.evaluation.compare import CompareConfig
from agents.evaluation.record import RecordConfig
from agents.layouts import RUN_MARKER
from agents.options import MAX_SEED

FAST = ["--policy", "controller", "--no-plots", "--no-gif"]


@pytest.fixture
def files(tmp_path):
    """Bad inputs: a plain file, a deep YAML, a non-UTF-8 YAML, a run folder."""
    plain = tmp_path / "notes.txt"
    plain.write_text("not a folder\n")
    deep = tmp_path / "deep.yaml"
    deep.write_text("[" * 10_000 + "]" * 10_000)
    latin = tmp_path / "latin1.yaml"
    latin.write_bytes("screen_size: 128  # é\n".encode("latin-1"))
    run = tmp_path / "run"
    run.mkdir()
    (run / RUN_MARKER).write_text("")
    (run / "config.yaml").write_text("seed: 0\n")
    (run / "command.txt").write_text("simplecar train\n")
    return {"file": plain, "deep": deep, "latin": latin, "run": run, "tmp": tmp_path}


# -- compare ----------------------------------------------------------------------------------


def test_compare_out_an_existing_file_is_refused_before_evaluating(capsys, files, no_work):
    line = run_error(capsys, "compare", *FAST, "--out", str(files["file"]))
    assert str(files["file"]) in line and "not a folder" in line
    line = run_error(capsys, "compare", *FAST, "--out", str(files["file"] / "sub"))
    assert f"{files['file']} is not a folder" in line


def test_compare_refuses_to_write_over_a_run_folder(capsys, files, no_work):
    run = files["run"]
    before = {p.name: p.read_text() for p in run.iterdir()}
    line = run_error(capsys, "compare", *FAST, "--out", str(run))
    assert str(run) in line and "run folder" in line and "resume" in line
    assert {p.name: p.read_text() for p in run.iterdir()} == before
    with pytest.raises(ValueError, match="CompareConfig.out: .* run folder"):
        CompareConfig(out=str(run))
    model_only = files["tmp"] / "old-run"  # a run from before the marker: its model says it
    model_only.mkdir()
    (model_only / "model.zip").write_bytes(b"")
    with pytest.raises(ValueError, match="run folder"):
        CompareConfig(out=str(model_only))


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_compare_out_that_cannot_be_written_fails_before_evaluating(capsys, no_work):
    # /proc refuses new files even to root, for whom os.access always says yes.
    line = run_error(capsys, "compare", *FAST, "--out", "/proc/simplecar-test-out")
    assert "/proc/simplecar-test-out" in line


@pytest.mark.parametrize(
    "seed", [str(10**23), str(MAX_SEED), str(MAX_SEED - 1_000 + 2)], ids=["1e23", "max", "max-1e3"]
)
def test_compare_refuses_seeds_whose_episodes_overflow_int64(capsys, tmp_path, no_work, seed):
    line = run_error(capsys, "compare", *FAST, "--seed", seed, "--out", str(tmp_path / "o"))
    assert "seed" in line and "2**63" in line


def test_compare_takes_the_largest_seed_it_documents(tmp_path):
    out = tmp_path / "o"
    argv = ["compare", *FAST, "--episodes", "2", "--seed", str(MAX_SEED - 1), "--out", str(out)]
    assert cli.main(argv) == 0
    assert list(np.load(out / "episodes.npz")["seeds"]) == [MAX_SEED - 1, MAX_SEED]
    assert json.loads((out / "summary.json").read_text())["parameters"]["seed"] == MAX_SEED - 1


@pytest.mark.parametrize("value", ["1e23", "1.5", "ten", ""])
def test_a_non_int_seed_is_argparses_error_naming_the_flag(capsys, value):
    with pytest.raises(SystemExit) as info:
        cli.main(["compare", "--seed", value])
    assert info.value.code == 2
    assert "argument --seed: invalid int value" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--config", "--env"])
@pytest.mark.parametrize("kind", ["deep", "latin"])
def test_compare_bad_yaml_files_are_one_line(capsys, files, no_work, flag, kind):
    line = run_error(capsys, "compare", *FAST, flag, str(files[kind]))
    assert str(files[kind]) in line
    assert ("levels deep" if kind == "deep" else "not UTF-8") in line


def test_absurd_paths_in_a_config_give_short_lines(capsys, tmp_path, no_work):
    for key in ("out", "env"):
        config = tmp_path / f"{key}.yaml"
        config.write_text(f"{key}: {'x' * 5000}\n")  # too long a name for any file system
        line = run_error(capsys, "compare", *FAST, "--config", str(config))
        assert str(config) in line and len(line) < 600, line[:700]


# -- record -----------------------------------------------------------------------------------


def test_record_out_a_folder_or_under_a_file_is_refused_before_rendering(capsys, files, no_work):
    folder = files["tmp"] / "video.mp4"
    folder.mkdir()
    line = run_error(capsys, "record", "--policy", "controller", "--out", str(folder))
    assert str(folder) in line and "is a folder" in line
    under = files["file"] / "x.gif"
    line = run_error(capsys, "record", "--policy", "controller", "--out", str(under))
    assert f"{files['file']} is not a folder" in line


def test_record_bad_seed_and_env_are_one_line(capsys, files, no_work):
    out = str(files["tmp"] / "x.gif")
    seed = str(10**23)
    line = run_error(capsys, "record", "--policy", "controller", "--seed", seed, "--out", out)
    assert "seed" in line and "2**63" in line
    for kind in ("deep", "latin"):
        line = run_error(
            capsys, "record", "--policy", "controller", "--env", str(files[kind]), "--out", out
        )
        assert str(files[kind]) in line
    with pytest.raises(ValueError, match="seed must be at most"):
        RecordConfig(policy="controller", episodes=3, seed=MAX_SEED - 1)


# -- response ---------------------------------------------------------------------------------


def test_response_bad_out_and_sizes_are_one_line_before_computing(capsys, files, no_work):
    folder = files["tmp"] / "plot.png"
    folder.mkdir()
    assert "is a folder" in run_error(capsys, "response", "--out", str(folder))
    under = files["file"] / "plot.png"
    assert "is not a folder" in run_error(capsys, "response", "--out", str(under))
    line = run_error(capsys, "response", "--duration", "1e300", "--dt", "1e-300")
    assert "too many" in line  # inf steps: round() of it used to raise OverflowError
    for kind in ("deep", "latin"):
        assert str(files[kind]) in run_error(capsys, "response", "--config", str(files[kind]))


# -- train: only what agents/cli.py and the config files decide ---------------------------------


def test_train_bad_config_files_are_one_line(capsys, files):
    pytest.importorskip("stable_baselines3")
    for kind in ("deep", "latin"):
        line = run_error(
            capsys, "train", "--config", str(files[kind]), "--run-dir", str(files["tmp"] / "r")
        )
        assert str(files[kind]) in line
    assert not (files["tmp"] / "r").exists()
