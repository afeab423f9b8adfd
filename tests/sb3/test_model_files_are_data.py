"""Model files are data: nothing read from a file runs, and a crafted one is refused."""

import io
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest
from helpers import PRETRAINED, Payload, plant_payload

from agents import cli
from agents.layouts import CONFIG_FILE
from agents.sb3.config import TrainConfig
from agents.sb3.inference import PPOPolicy
from agents.sb3.model_io import MANIFEST, UntrustedFileError, load_manifest
from agents.sb3.run import list_checkpoints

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
# Statistics, manifests and weights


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
