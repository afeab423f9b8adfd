"""Model files are data; run folders survive kills and races; damage is named, not trained on."""

import base64
import io
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents import cli
from agents.atomic import atomic_open, write_text
from agents.layouts import CONFIG_FILE, RUN_MARKER, is_run_folder
from agents.sb3.config import TrainConfig
from agents.sb3.inference import PPOPolicy
from agents.sb3.model_io import MANIFEST, UntrustedFileError, load_manifest
from agents.sb3.run import checkpoint_at, list_checkpoints, run_lock
from agents.sb3.train import train

ROOT = Path(__file__).resolve().parents[2]
PRETRAINED = ROOT / "agents" / "pretrained"
TINY = {
    "total_timesteps": 2048,
    "n_envs": 8,
    "ppo.n_steps": 64,
    "ppo.batch_size": 256,
    "ppo.n_epochs": 1,
    "eval_freq": 1024,
    "n_eval_episodes": 8,
    "checkpoint_freq": 512,
    "progress_bar": False,
}


def tiny(**changes: object) -> TrainConfig:
    return TrainConfig().override({**TINY, **changes})


class Payload:
    """Pickled, it creates ``marker`` when unpickled: proof that loading ran code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def plant_payload(model: Path, marker: Path, *, keep_manifest: bool) -> None:
    """Replace the pickled observation space in ``model``'s data with ``Payload(marker)``."""
    with zipfile.ZipFile(model) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    blob = base64.b64encode(pickle.dumps(Payload(marker))).decode()
    data["observation_space"] = {":type:": "<class 'x'>", ":serialized:": blob}
    entries["data"] = json.dumps(data).encode()
    if not keep_manifest:
        entries.pop(MANIFEST, None)
    with zipfile.ZipFile(model, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny finished run with VecNormalize statistics."""
    folder = tmp_path_factory.mktemp("runs") / "run"
    train(tiny(normalize=True, **{"policy.mirror": False}), folder)
    return folder


# ---------------------------------------------------------------------------------------
# Nothing from a file runs


def test_a_planted_payload_never_runs(run, tmp_path):
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil"
    shutil.copytree(run, evil)
    # With our manifest: the pickled data entry is never read, so the model loads and works.
    plant_payload(evil / "model.zip", marker, keep_manifest=True)
    policy = PPOPolicy.load(evil)
    assert policy.predict(np.zeros((3, 8), np.float32))[0].shape == (3, 2)
    # Without it (an SB3 or old-format file): refused, naming the opt-in flag.
    plant_payload(evil / "model.zip", marker, keep_manifest=False)
    with pytest.raises(UntrustedFileError, match="--trust-pickle"):
        PPOPolicy.load(evil)
    # Pickled statistics beside a model: refused too.
    (evil / "vecnormalize.npz").unlink()
    shutil.copy(run / "model.zip", evil / "model.zip")
    (evil / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    with pytest.raises(UntrustedFileError, match=r"vecnormalize.pkl.*--trust-pickle"):
        PPOPolicy.load(evil)
    assert not marker.exists()


def test_a_payload_in_the_parameters_is_refused_by_torch(run, tmp_path):
    import torch

    marker = tmp_path / "pwned"
    evil = tmp_path / "evil"
    shutil.copytree(run, evil)
    with zipfile.ZipFile(run / "model.zip") as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    buffer = io.BytesIO()
    torch.save({"weight": Payload(marker)}, buffer)
    entries["policy.pth"] = buffer.getvalue()
    with zipfile.ZipFile(evil / "model.zip", "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match="could not be read"):
        PPOPolicy.load(evil)
    assert not marker.exists()


def test_compare_record_and_resume_refuse_the_payload(run, tmp_path, capsys):
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil"
    shutil.copytree(run, evil)
    plant_payload(evil / "model.zip", marker, keep_manifest=False)
    for newest in list_checkpoints(evil)[-1:]:
        plant_payload(newest.model, marker, keep_manifest=False)
    out = tmp_path / "out"
    argv = ["compare", "--policy", f"ppo:{evil}", "--episodes", "3", "--out", str(out)]
    assert cli.main(argv) == 2
    assert cli.main(["record", "--policy", f"ppo:{evil}", "--out", str(tmp_path / "r.gif")]) == 2
    # a checkpoint that only pickle can read is refused, not silently skipped
    assert cli.main(["train", "--resume", str(evil), "--total-timesteps", "2560"]) == 2
    err = capsys.readouterr().err
    assert err.count("--trust-pickle") == 3 and "rl_model_2048_steps.zip" in err
    assert not marker.exists()


def test_trust_pickle_loads_an_old_format_model(tmp_path):
    from stable_baselines3 import PPO

    from agents.sb3.vec_env import SimpleCarVecEnv

    model = PPO("MlpPolicy", SimpleCarVecEnv(2), n_steps=8, batch_size=16, seed=0)
    model.save(tmp_path / "model.zip")
    with pytest.raises(UntrustedFileError):
        PPOPolicy.load(tmp_path)
    policy = PPOPolicy.load(tmp_path, trust_pickle=True)
    obs = np.ones((4, 8), np.float32)
    assert np.array_equal(
        policy.predict(obs)[0], np.clip(model.predict(obs, deterministic=True)[0], -1, 1)
    )


def test_the_shipped_model_is_data():
    manifest = load_manifest(PRETRAINED / "model.zip")
    assert manifest.policy == "agents.sb3.networks.MirrorPolicy"
    assert manifest.config == TrainConfig.from_yaml(PRETRAINED / "config.yaml")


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
# Found in review: each of these failed before its fix


def test_pickled_statistics_never_load_on_resume_without_trust(run, tmp_path):
    marker = tmp_path / "pwned"
    folder = tmp_path / "run"
    shutil.copytree(run, folder)
    for checkpoint in list_checkpoints(folder):
        checkpoint.vecnormalize.unlink()
        legacy = checkpoint.vecnormalize.with_suffix(".pkl")
        legacy.write_bytes(pickle.dumps(Payload(marker)))
    assert cli.main(["train", "--resume", str(folder), "--total-timesteps", "4096"]) == 2
    from agents.sb3.resume import plan_resume

    with pytest.raises(UntrustedFileError):
        cfg = TrainConfig.from_yaml(folder / CONFIG_FILE).override({"total_timesteps": 4096})
        plan_resume(folder, cfg, trust_pickle=False)
    assert not marker.exists()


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


@pytest.mark.parametrize(
    ("manifest_change", "message"),
    [
        ({"config": {}}, r"manifest's config is incomplete, missing \['seed'"),
        ({"config_env": "/etc/passwd"}, r"manifest's config is incomplete, missing \['env'\]"),
        ({"config_net_arch": [10**12]}, r"policy\.net_arch\[\] must be in \[1, 1024\]"),
        ({"policy": "builtins.eval"}, r"policy 'builtins\.eval' is not one of \['MlpPolicy'"),
    ],
)
def test_a_crafted_manifest_is_refused_before_anything_is_built(
    run, tmp_path, monkeypatch, manifest_change, message
):
    from agents.sb3 import model_io

    def built(*args, **kwargs):
        raise AssertionError("a network was built or its weights read before the refusal")

    # Spies, not stand-ins: reaching either means the manifest's check came too late.
    monkeypatch.setattr(model_io, "build_policy", built)
    monkeypatch.setattr(model_io, "load_parameters", built)
    folder = tmp_path / "m"
    shutil.copytree(run, folder)
    path = folder / "model.zip"
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    manifest = json.loads(entries[MANIFEST])
    if "config" in manifest_change:
        manifest["config"] = {}
    if "config_env" in manifest_change:
        manifest["config"]["env"] = manifest_change["config_env"]
    if "config_net_arch" in manifest_change:
        manifest["config"]["policy"]["net_arch"] = manifest_change["config_net_arch"]
    if "policy" in manifest_change:
        manifest["policy"] = manifest_change["policy"]
    entries[MANIFEST] = json.dumps(manifest).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match=message) as err:
        PPOPolicy.load(folder)
    assert str(path) in str(err.value)  # names the file
    assert "root:" not in str(err.value)  # and never echoes what a named path holds


def test_weights_only_predictions_equal_sb3s_loader(run):
    from stable_baselines3 import PPO

    ours = PPOPolicy.load(run)
    theirs = PPO.load(run / "model.zip", device="cpu")  # our own file: trusted here
    obs = np.random.default_rng(0).normal(0, 200, (500, 8)).astype(np.float32)
    normalised = ours.normalizer.normalize_obs(obs)
    assert np.array_equal(ours.policy.predict(normalised, deterministic=True)[0],
                          theirs.predict(normalised, deterministic=True)[0])  # fmt: skip
    shipped = PPOPolicy.load(PRETRAINED)
    theirs = PPO.load(PRETRAINED / "model.zip", device="cpu")
    assert np.array_equal(shipped.predict(obs)[0],
                          np.clip(theirs.predict(obs, deterministic=True)[0], -1, 1))  # fmt: skip


def test_compare_notes_a_model_trained_on_another_env(run, tmp_path):
    env = tmp_path / "env.yaml"
    env.write_text("goal_radius: 30.0\n")
    out = tmp_path / "out"
    argv = ["compare", "--policy", f"ppo:{run}", "--episodes", "2", "--env", str(env),
            "--no-plots", "--no-gif", "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    notes = json.loads((out / "summary.json").read_text())["notes"]
    assert any("trained on another env config" in n for n in notes)
