"""Run folders survive kills and races; damage is named, not trained on; tools keep out."""

import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
import yaml
from helpers import ROOT, tiny

from agents import cli
from agents.atomic import atomic_open, write_text
from agents.layouts import CONFIG_FILE, RUN_MARKER, is_run_folder
from agents.sb3.config import TrainConfig
from agents.sb3.inference import PPOPolicy
from agents.sb3.model_io import MANIFEST, load_manifest
from agents.sb3.run import checkpoint_at, list_checkpoints, run_lock
from agents.sb3.train import train

# ---------------------------------------------------------------------------------------
# Atomic writes never follow a planted link


def test_a_planted_link_is_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "shared"
    out.mkdir()
    for pid in range(os.getpid() - 2, os.getpid() + 3):  # the old predictable names
        (out / f".summary.json.{pid}.tmp").symlink_to(victim)
    write_text(out / "summary.json", "{}")
    with atomic_open(out / "model.zip") as fh:
        fh.write(b"new")
    assert victim.read_text() == "precious"
    assert (out / "summary.json").read_text() == "{}" and not (out / "summary.json").is_symlink()
    # A link at the target itself is replaced, not written through.
    (out / "linked.txt").symlink_to(victim)
    write_text(out / "linked.txt", "mine")
    assert victim.read_text() == "precious" and (out / "linked.txt").read_text() == "mine"


# ---------------------------------------------------------------------------------------
# One writer per run folder


@pytest.mark.slow
def test_a_second_writer_is_refused_at_once(tmp_path):
    folder = tmp_path / "run"
    with run_lock(folder):
        done = subprocess.run(
            [sys.executable, "-m", "agents.sb3.train", "--run-dir", str(folder),
             "--total-timesteps", "512", "--no-progress-bar"],
            cwd=ROOT, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "in use by another simplecar train" in done.stderr
    assert done.stderr.count("\n") == 1  # one line, no traceback
    assert not (folder / CONFIG_FILE).exists()  # it wrote nothing
    with run_lock(folder):  # released once its holder is gone
        pass


# ---------------------------------------------------------------------------------------
# Every kill window resumes


@pytest.mark.slow
def test_killed_before_the_first_checkpoint_resumes_from_zero(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / RUN_MARKER).write_text("")
    cfg = tiny().resolved()
    write_text(folder / CONFIG_FILE, cfg.to_yaml())  # as far as a killed run got
    (folder / "tb" / "PPO_1").mkdir(parents=True)
    argv = ["train", "--config", str(ROOT / "configs" / "ppo.yaml"), "--run-dir", str(folder)]
    assert cli.main(argv) == 2  # a fresh start says: resume it
    assert cli.main(["train", "--resume", str(folder)]) == 0
    assert PPOPolicy.load(folder).num_timesteps >= cfg.total_timesteps
    assert [p.name for p in (folder / "tb").iterdir()] == ["PPO_1"]


def test_killed_after_the_last_checkpoint_finishes(run, tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    for name in ("model.zip", "vecnormalize.npz", "learning_curve.png"):
        (folder / name).unlink()
    assert cli.main(["compare", "--policy", f"ppo:{folder}", "--out", str(tmp_path / "c")]) == 2
    assert cli.main(["train", "--resume", str(folder)]) == 0
    assert "finishing the run" in capsys.readouterr().out
    policy = PPOPolicy.load(folder)
    assert policy.num_timesteps == list_checkpoints(folder)[-1].timesteps
    assert (folder / "learning_curve.png").is_file()
    assert cli.main(["train", "--resume", str(folder)]) == 2  # now it is done


# ---------------------------------------------------------------------------------------
# A damaged run folder is refused, and a refusal writes nothing


@pytest.mark.parametrize(
    "damage",
    [
        "",
        "seed: 0\n",
        "env:\n  max_episode_steps: 4\n",
        None,  # the real file with one env key dropped
    ],
)
def test_a_damaged_run_config_is_refused_naming_it(run, tmp_path, damage):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    if damage is None:
        data = yaml.safe_load((folder / CONFIG_FILE).read_text())
        del data["env"]["car"]["inertia"]
        damage = yaml.safe_dump(data)
    (folder / CONFIG_FILE).write_text(damage)
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    assert cli.main(["train", "--resume", str(folder), "--total-timesteps", "4096"]) == 2
    with pytest.raises(ValueError, match=r"config.yaml: damaged run config, missing"):
        train(tiny(total_timesteps=4096), folder, resume=True)
    after = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    assert after == before


def test_a_refused_resume_changes_nothing(run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    changed = TrainConfig.from_yaml(folder / CONFIG_FILE).override({"n_envs": 16})
    with pytest.raises(ValueError, match=r"\['n_envs'\] differ"):
        train(changed, folder, resume=True)
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before


def test_a_corrupt_newest_checkpoint_falls_back_to_the_one_before(run, tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    newest = list_checkpoints(folder)[-1]
    newest.model.write_bytes(newest.model.read_bytes()[:300])  # torn by a disk fault
    checkpoint_at(folder, newest.timesteps - 512).vecnormalize.write_bytes(b"junk")
    assert cli.main(["train", "--resume", str(folder), "--total-timesteps", "3072"]) == 0
    out = capsys.readouterr().out
    assert f"checkpoint {newest.model.name} is unusable" in out
    assert "rl_model_1536_steps.zip is unusable" in out  # its statistics were junk
    assert PPOPolicy.load(folder).num_timesteps == 3072


# ---------------------------------------------------------------------------------------
# Tools do not write over each other's folders


def test_train_refuses_a_compare_folder_and_compare_a_run_folder(run, tmp_path):
    results = tmp_path / "results"
    assert cli.main(["compare", "--episodes", "2", "--no-plots", "--no-gif", "--policy",
                     "controller", "--out", str(results)]) == 0  # fmt: skip
    before = {p: p.read_bytes() for p in results.iterdir()}
    argv = ["train", "--run-dir", str(results), "--total-timesteps", "512"]
    assert cli.main(argv) == 2
    assert {p: p.read_bytes() for p in results.iterdir()} == before
    assert is_run_folder(run) and not is_run_folder(results)


# ---------------------------------------------------------------------------------------
# A finished, edited or damaged run is not retrained


def test_a_finished_run_with_a_damaged_checkpoint_is_not_retrained(run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    list_checkpoints(folder)[-1].model.write_bytes(b"junk")
    model = (folder / "model.zip").read_bytes()
    assert cli.main(["train", "--resume", str(folder)]) == 2  # same total: done is done
    assert (folder / "model.zip").read_bytes() == model


@pytest.mark.parametrize(
    "change", [{"ppo": {"learning_rate": 1.0e-3}}, {"policy": {"net_arch": [32, 32]}}]
)
def test_an_edited_run_config_does_not_train_other_weights(run, tmp_path, change):
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    data = yaml.safe_load((folder / CONFIG_FILE).read_text())
    for section, values in change.items():
        data[section].update(values)
    (folder / CONFIG_FILE).write_text(yaml.safe_dump(data))
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    argv = ["train", "--resume", str(folder), "--total-timesteps", "4096"]
    assert cli.main(argv) == 2
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before


def test_refusals_leave_no_trace(run, tmp_path):
    results = tmp_path / "results"
    results.mkdir()
    (results / "summary.json").write_text("{}")
    with pytest.raises(ValueError, match="results of simplecar compare"):
        train(tiny(), results)
    assert sorted(p.name for p in results.iterdir()) == ["summary.json"]  # no marker
    with pytest.raises(ValueError, match="torch_threads must be in"):
        tiny(torch_threads=10**10)
    # A link planted at command.txt is refused, and what it points to is never copied.
    secret = tmp_path / "secret"
    secret.write_text("do not copy")
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "command.txt").symlink_to(secret)
    argv = ["train", "--run-dir", str(fresh), "--total-timesteps", "512"]
    assert cli.main(argv) == 2
    assert not (fresh / CONFIG_FILE).exists()


def test_damaged_files_raise_a_clean_error_and_a_checkpoint_falls_back(run, tmp_path, capsys):
    from agents.sb3.stats_io import load_stats

    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    newest = list_checkpoints(folder)[-1]
    with zipfile.ZipFile(newest.model) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    entries[MANIFEST] = b"[" * 200_000 + b"]" * 200_000  # deep JSON: RecursionError
    with zipfile.ZipFile(newest.model, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match="corrupt"):
        load_manifest(newest.model)
    assert cli.main(["train", "--resume", str(folder), "--total-timesteps", "2560"]) == 0
    assert f"checkpoint {newest.model.name} is unusable" in capsys.readouterr().out
    stats = tmp_path / "stats.npz"
    good = dict(np.load(folder / "vecnormalize.npz"))
    for broken in ({**good, "obs_mean": good["obs_mean"][:1]},
                   {k: v for k, v in good.items() if k != "clip_obs"},
                   {**good, "obs_var": good["obs_var"].astype(complex)},
                   {**good, "epsilon": np.array([1e-8, 1e-8])}):  # fmt: skip
        np.savez(stats, **broken)
        with pytest.raises(ValueError, match="normalisation statistics are corrupt"):
            load_stats(stats)
