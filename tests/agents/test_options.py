"""Each CLI option is written once, as a config field; the parsers are derived from them."""

import argparse
import re

import pytest

from agents import cli
from agents.evaluation.compare.config import CompareConfig
from agents.evaluation.record import RecordConfig
from agents.evaluation.response import ResponseArgs
from agents.evaluation.specs import parse_policy_spec, unique_labels
from agents.options import OptionSpec, add_options, given
from agents.plotting import PRESET_COLORS, policy_colors, preset_color
from simplecar_env.settings import declared


def option_fields(cls):
    return [f for f, spec in declared(cls) if isinstance(spec, OptionSpec) and spec.cli]


@pytest.mark.parametrize("cls", [CompareConfig, RecordConfig, ResponseArgs])
def test_every_option_field_is_a_flag_with_its_help(cls):
    parser = argparse.ArgumentParser()
    add_options(parser, cls)
    by_dest = {a.dest: a for a in parser._actions}
    for f in option_fields(cls):
        action = by_dest[f.name]
        assert f.metadata["setting"].help in action.help
        assert action.default is None  # an omitted flag never overrides a YAML value


def test_given_returns_only_what_was_passed():
    parser = argparse.ArgumentParser()
    add_options(parser, CompareConfig)
    assert given(parser.parse_args([]), CompareConfig) == {}
    args = parser.parse_args(
        ["--episodes", "7", "--no-gif", "--policy", "controller", "--policy", "ppo"]
    )
    assert given(args, CompareConfig) == {
        "episodes": 7,
        "gif": False,
        "policies": ("controller", "ppo"),
    }


def test_the_real_parsers_accept_every_derived_flag():
    parser = cli.build_parser("compare")
    args = parser.parse_args(["compare", "--trajectory-panels", "3", "--bootstrap-seed", "4"])
    assert (args.trajectory_panels, args.bootstrap_seed) == (3, 4)
    args = cli.build_parser("response").parse_args(
        ["response", "--presets", "tuned", "oscillating"]
    )
    assert ResponseArgs(**given(args, ResponseArgs)).presets == ("tuned", "oscillating")
    with pytest.raises(SystemExit):  # record's --policy has no default: required
        cli.build_parser("record").parse_args(["record"])


def test_labels_and_colours_have_one_home():
    assert unique_labels(["PPO", "tuned", "PPO", "PPO"]) == ["PPO", "tuned", "PPO #2", "PPO #3"]
    specs = [parse_policy_spec(f"controller:{name}") for name in PRESET_COLORS]
    assert policy_colors(specs) == [preset_color(name) for name in PRESET_COLORS]
    assert len(set(PRESET_COLORS.values())) == len(PRESET_COLORS)


@pytest.mark.parametrize("command", ["compare", "record"])
@pytest.mark.parametrize("trusted", [False, True])
def test_trust_pickle_is_a_flag_that_reaches_the_model_loader(
    tmp_path, monkeypatch, capsys, command, trusted
):
    from agents.evaluation.specs import PolicySpec

    model = tmp_path / "model.zip"
    model.write_bytes(b"")

    real_check, real_load = PolicySpec.check, PolicySpec.load

    def stop(real):  # the model's check (its manifest) comes first, then its load
        def spy(self, config=None, *, trust_pickle=False):
            if self.kind == "controller":  # compare's baseline
                return real(self, config, trust_pickle=trust_pickle)
            raise ValueError(f"load {self.target} trust_pickle={trust_pickle}")  # stop here

        return spy

    monkeypatch.setattr(PolicySpec, "check", stop(real_check))
    monkeypatch.setattr(PolicySpec, "load", stop(real_load))
    out = tmp_path / ("out" if command == "compare" else "out.gif")
    argv = [command, "--policy", f"ppo:{model}", "--out", str(out)]
    assert cli.main(argv + (["--trust-pickle"] if trusted else [])) == 2
    assert f"load {model} trust_pickle={trusted}" in capsys.readouterr().err


def test_trust_pickle_is_off_by_default_and_only_a_flag(tmp_path):
    assert CompareConfig().trust_pickle is False
    assert RecordConfig(policy="controller").trust_pickle is False
    with pytest.raises(ValueError, match="CompareConfig.trust_pickle must be true or false"):
        CompareConfig(trust_pickle="yes")
    # A config file someone sent cannot switch on code execution, nor is it written with it.
    sent = tmp_path / "sent.yaml"
    sent.write_text("episodes: 5\ntrust_pickle: true\n")
    with pytest.raises(ValueError, match=r"can only be set on the command line \(--trust-pickle\)"):
        CompareConfig.from_yaml(sent)
    assert "trust_pickle" not in CompareConfig(trust_pickle=True).to_yaml()


def test_train_flags_come_from_the_settings_nested_sections_included(tmp_path):
    from agents.sb3.train import _overrides, prepare

    parser = cli.build_parser("train")
    argv = ["train", "--ppo.learning-rate", "1e-4", "--sac.buffer-size", "5000"]
    argv += ["--her.n-sampled-goal", "3", "--sac.ent-coef", "auto_0.1", "--sac.ent-coef", "0.2"]
    argv += ["--policy.net-arch", "32", "32", "--no-policy.mirror", "--seed", "3", "--her"]
    argv += ["--set", "ppo.n_epochs=4", "--set", "sac.buffer_size=9"]  # a flag beats --set
    assert _overrides(parser.parse_args(argv)) == {
        "ppo.n_epochs": 4,
        "sac.buffer_size": 5000,
        "seed": 3,
        "ppo.learning_rate": 1e-4,
        "sac.ent_coef": 0.2,
        "her.n_sampled_goal": 3,
        "policy.net_arch": (32, 32),
        "policy.mirror": False,
        "her.enabled": True,
    }
    old = ["train", "--total-timesteps", "5", "--n-envs", "2", "--algo", "sac", "--no-progress-bar"]
    assert _overrides(parser.parse_args(old)) == {
        "total_timesteps": 5,
        "n_envs": 2,
        "algo": "sac",
        "progress_bar": False,
    }
    resume = parser.parse_args(["train", "--resume", str(tmp_path), "--ppo.gamma", "0.9"])
    with pytest.raises(
        ValueError, match=r"--resume continues a run as configured; drop --ppo\.gamma"
    ):
        prepare(resume)


@pytest.mark.parametrize(
    ("flags", "dropped"),
    [
        (["--device", "cuda"], "--device"),
        (["--no-normalize", "--clip-obs", "5"], "--normalize, --clip-obs"),
        (["--torch-threads", "2", "--eval-freq", "10"], "--eval-freq, --torch-threads"),
        (["--n-envs", "2", "--her"], "--n-envs, --her"),
    ],
)
def test_every_top_level_train_setting_is_a_flag_and_resume_refuses_the_run_changing_ones(
    tmp_path, flags, dropped
):
    from agents.sb3.config import TrainConfig
    from agents.sb3.train import prepare

    parser = cli.build_parser("train")
    (train,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    dests = {a.dest for a in train.choices["train"]._actions}
    assert {f.name for f, s in declared(TrainConfig) if s.cli} <= dests
    with pytest.raises(ValueError, match="drop " + re.escape(dropped) + "$"):
        prepare(parser.parse_args(["train", "--resume", str(tmp_path), *flags]))


def test_resume_takes_the_flags_a_resume_may_change(tmp_path):
    from agents.sb3.train import prepare

    parser = cli.build_parser("train")
    argv = ["--total-timesteps", "9", "--verbose", "1", "--no-progress-bar"]
    with pytest.raises(FileNotFoundError, match="not a run folder"):  # past the flag check
        prepare(parser.parse_args(["train", "--resume", str(tmp_path), *argv]))
