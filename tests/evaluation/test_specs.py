from pathlib import Path

import numpy as np
import pytest

from agents.evaluation import specs as policies
from agents.evaluation.specs import inference_threads, parse_policy_spec
from agents.policies.law import ProportionalDampingController
from agents.suite import SHIPPED_MODEL_DIR, load_presets


def test_controller_specs():
    spec = parse_policy_spec("controller")
    assert (spec.kind, spec.target, spec.label) == (
        "controller",
        "critically_damped",
        "critically_damped",
    )
    assert spec.spec == "controller:critically_damped" and str(spec) == spec.spec
    tuned = parse_policy_spec("  Controller:tuned ")
    assert tuned.spec == "controller:tuned" and tuned.path is None and tuned.exists()


def test_controller_spec_loads_the_preset():
    policy = parse_policy_spec("controller:oscillating").load()
    assert isinstance(policy, ProportionalDampingController)
    assert policy.gains == load_presets()["oscillating"]
    action, state = policy.predict(np.zeros((3, 8), dtype=np.float32) + [0, 0, 1, 0, 0, 0, 100, 50])
    assert action.shape == (3, 2) and state is None
    assert np.all(np.abs(action) <= 1.0)


def test_ppo_specs_and_labels():
    shipped = parse_policy_spec("ppo")
    assert shipped.shipped and shipped.spec == "ppo" and shipped.label == "PPO"
    assert Path(shipped.target) == SHIPPED_MODEL_DIR
    assert parse_policy_spec(f"ppo:{SHIPPED_MODEL_DIR}").shipped
    assert parse_policy_spec("ppo:runs/a/model.zip").label == "PPO (a)"
    assert parse_policy_spec("ppo:runs/a/best_model.zip").label == "PPO (best_model)"
    run = parse_policy_spec("ppo:runs/b/")
    assert run.label == "PPO (b)" and run.spec == "ppo:runs/b/" and not run.shipped


def test_unknown_kind_lists_the_valid_ones():
    with pytest.raises(ValueError, match="unknown policy kind 'ddpg'") as err:
        parse_policy_spec("ddpg:model.zip")
    for kind in ("controller", "ppo", "sac", "tqc"):
        assert kind in str(err.value)


def test_unknown_preset_lists_the_presets():
    with pytest.raises(ValueError, match="unknown controller preset 'nope'") as err:
        parse_policy_spec("controller:nope")
    for name in load_presets():
        assert name in str(err.value)


@pytest.mark.parametrize("bad", ["", "   ", "ppo:", "controller:", None, 3])
def test_malformed_specs(bad):
    with pytest.raises(ValueError):
        parse_policy_spec(bad)


def test_missing_model_is_an_error_naming_the_path(tmp_path):
    missing = tmp_path / "no-such-run"
    spec = parse_policy_spec(f"ppo:{missing}")  # parsing does not touch the disk
    assert not spec.exists()
    assert spec.model_file == missing  # not a folder (yet): taken as the model file itself
    with pytest.raises(FileNotFoundError, match=str(missing)):
        spec.load()
    zip_spec = parse_policy_spec(f"ppo:{tmp_path / 'model.zip'}")
    with pytest.raises(FileNotFoundError, match="model.zip"):
        zip_spec.load()


def test_ppo_folder_loads(tiny_ppo):
    spec = parse_policy_spec(f"ppo:{tiny_ppo}")
    assert spec.exists() and spec.model_file == tiny_ppo / "model.zip"
    policy = spec.load()
    action, _ = policy.predict(np.zeros((4, 8), dtype=np.float32))
    assert action.shape == (4, 2) and np.all(np.abs(action) <= 1.0)


def test_inference_threads_restores_the_torch_setting():
    import torch

    before = torch.get_num_threads()
    with inference_threads(1):
        assert torch.get_num_threads() == 1
    assert torch.get_num_threads() == before
    assert policies.KINDS == ("controller", "ppo", "sac", "tqc", "mpc")


def test_a_presets_file_is_a_policy_spec_as_tune_exports_it(tmp_path):
    from agents.cli import main

    best = tmp_path / "best.yaml"
    # What `simplecar tune --policy controller` writes: one preset named after the study.
    best.write_text("# simplecar tune, study law\nlaw:\n  k_v1: 2.0\n  k_p: 225.0\n  k_v2: 27.0\n")
    spec = parse_policy_spec(f"controller:{best}")
    assert (spec.spec, spec.label) == (f"controller:{best}:law", "law (best.yaml)")
    assert parse_policy_spec(f"controller:{best}:law") == spec
    law = spec.load()
    assert (law.gains.k_v1, law.gains.k_p, law.gains.k_v2) == (2.0, 225.0, 27.0)
    with pytest.raises(ValueError, match="no preset 'other' in .*; its presets: law"):
        parse_policy_spec(f"controller:{best}:other")
    two = tmp_path / "two.yml"
    two.write_text("a: {k_v1: 1, k_p: 4, k_v2: 4}\nb: {k_v1: 1, k_p: 9, k_v2: 6}\n")
    with pytest.raises(ValueError, match="holds 2 presets; name one"):
        parse_policy_spec(f"controller:{two}")
    with pytest.raises(FileNotFoundError, match="controller config file not found"):
        parse_policy_spec(f"controller:{tmp_path / 'none.yaml'}")
    out = tmp_path / "cmp"
    argv = ["compare", "--policy", f"controller:{best}", "--policy", "controller:tuned"]
    assert main([*argv, "--episodes", "20", "--no-plots", "--no-gif", "--out", str(out)]) == 0
    assert "law (best.yaml)" in (out / "summary.md").read_text()


def test_a_preset_name_ending_in_yaml_round_trips(tmp_path):
    odd = tmp_path / "weird.yaml"
    odd.write_text("x.yaml: {k_v1: 1, k_p: 4, k_v2: 4}\n")
    spec = parse_policy_spec(f"controller:{odd}")
    assert spec.spec == f"controller:{odd}:x.yaml"
    assert parse_policy_spec(spec.spec) == spec
