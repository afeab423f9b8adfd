"""``simplecar configs`` and ``--config NAME``: the shipped configs by name, from any folder."""

import argparse
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from helpers import ROOT, run_error

from agents import cli
from agents.configs import KINDS, SHIPPED, resolve
from agents.evaluation.compare.cli import config_from_args
from agents.evaluation.compare.config import CompareConfig
from agents.evaluation.specs import parse_policy_spec
from agents.extras import require
from agents.options import command, option
from agents.policies.mpc import read_planner_presets
from agents.sb3.config import TrainConfig
from agents.sb3.train import prepare
from agents.suite import SUITE, load_presets
from simplecar_env import EnvConfig
from simplecar_env.configfile import ConfigFile

DATA = ROOT / "agents" / "data"
TRAIN = [name for name, entry in SHIPPED.items() if entry.kind == "train"]


@pytest.fixture(scope="module", autouse=True)
def train_libraries():
    """Import what simplecar train needs once (torch, SB3 ...), not in the first test's time."""
    require(cli.SUBCOMMANDS["train"][2])


@pytest.fixture(autouse=True)
def elsewhere(tmp_path, monkeypatch):
    """Every test runs in an empty folder: no configs/ there, as for a wheel's user."""
    monkeypatch.chdir(tmp_path)


def run_ok(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def train_args(*argv):
    return cli.build_parser("train").parse_args(["train", *argv])


# ---------------------------------------------------------------------------------------
# simplecar configs


def test_the_listing_names_every_config_and_its_command_in_80_columns(capsys):
    lines = run_ok(capsys, "configs").splitlines()
    assert max(len(line) for line in lines) <= 80
    assert lines[0].split() == ["NAME", "FOR", "WHAT"]
    rows = {line.split()[0]: line for line in lines[1:] if line[:1].strip()}
    assert set(SHIPPED) <= set(rows)  # each a row of its own (continuations are indented)
    assert rows["ppo_arrive"].split()[1] == "train" and "SimpleCarArrive-v0" in rows["ppo_arrive"]
    assert rows["ppo_robust"].split()[1] == "train"
    assert rows["compare"].split()[1] == "compare"
    assert rows["env"].split()[1] == "--env"
    assert rows["controller_tour"].split()[1] == "--policy"
    assert rows["rl_zoo/sac"].split()[1] == "rl_zoo3"
    assert "--config ppo_arrive" in " ".join(lines)  # the footer says how to use one


def test_a_name_prints_the_file_as_it_ships(capsys):
    for name, entry in SHIPPED.items():
        assert run_ok(capsys, "configs", name) == (DATA / entry.file).read_text(), name
    arrive = run_ok(capsys, "configs", "ppo_arrive.yaml")  # the file name works too
    assert arrive == (ROOT / "configs" / "ppo_arrive.yaml").read_text()  # = the clone's copy
    assert run_ok(capsys, "configs", "rl_zoo/tqc.yml") == (DATA / "rl_zoo" / "tqc.yml").read_text()


def test_a_printed_config_is_a_file_to_edit_and_train_from(capsys):
    text = run_ok(capsys, "configs", "ppo_arrive")
    assert "\nseed: 0\n" in text
    Path("my.yaml").write_text(text.replace("\nseed: 0\n", "\nseed: 7\n"))
    cfg, _, _ = prepare(train_args("--config", "my.yaml", "--run-dir", "run"))
    assert (cfg.task, cfg.seed) == ("SimpleCarArrive-v0", 7)


def test_an_unknown_name_lists_the_valid_ones_nearest_first(capsys):
    line = run_error(capsys, "configs", "ppo_arive")
    assert "unknown config 'ppo_arive'" in line
    names = line.split("the shipped ones: ", 1)[1].split(", ")
    assert names[0] == "ppo_arrive" and sorted(names) == sorted(SHIPPED)
    assert run_error(capsys, "configs", "contrller").split(": ")[-1].startswith("controller")


# ---------------------------------------------------------------------------------------
# --config NAME


@pytest.mark.parametrize("name", ["ppo_arrive", "ppo_arrive.yaml"])
def test_train_takes_a_shipped_name_with_or_without_its_suffix(name):
    cfg, run_dir, resume = prepare(train_args("--config", name, "--run-dir", "run"))
    assert cfg == TrainConfig.from_yaml(ROOT / "configs" / "ppo_arrive.yaml").resolved()
    assert (run_dir, resume) == (Path("run"), False)
    # the flags override it as they override a file
    cfg, _, _ = prepare(train_args("--config", name, "--total-timesteps", "2048",
                                   "--set", "n_eval_episodes=8", "--run-dir", "run"))  # fmt: skip
    assert (cfg.task, cfg.total_timesteps, cfg.n_eval_episodes) == ("SimpleCarArrive-v0", 2048, 8)


def test_an_existing_path_wins_over_a_shipped_name():
    Path("ppo_arrive").write_text("seed: 5\n")  # a file of the same name, here
    assert resolve("ppo_arrive", "train") == Path("ppo_arrive")
    cfg, _, _ = prepare(train_args("--config", "ppo_arrive", "--run-dir", "run"))
    assert (cfg.task, cfg.seed) == ("SimpleCar-v0", 5)  # the file, not the shipped recipe
    assert resolve("ppo_arrive.yaml", "train") == DATA / "ppo_arrive.yaml"  # no such file here


def test_a_missing_file_is_named_with_the_shipped_train_configs(capsys):
    line = run_error(capsys, "train", "--config", "ppo_arive.yaml")
    assert "--config ppo_arive.yaml: no such file, nor a shipped config" in line
    names = line.split("the shipped train configs: ", 1)[1].split(", ")
    assert names[0] == "ppo_arrive" and sorted(names) == sorted(TRAIN)
    # A clone's path, typed where there is no clone, is told the name it ships under.
    line = run_error(capsys, "train", "--config", "configs/ppo_tour.yaml")
    assert "the same file ships as --config ppo_tour" in line
    assert "ships as" not in run_error(capsys, "train", "--config", "elsewhere/ppo_tour.yaml")
    assert not Path("runs").exists()  # refused before any run folder


@pytest.mark.parametrize("name", [name for name, entry in SHIPPED.items() if entry.kind != "train"])
def test_a_config_of_another_command_is_refused_naming_whose_it_is(capsys, name):
    line = run_error(capsys, "train", "--config", name)
    whose = KINDS[SHIPPED[name].kind][1]
    assert f"--config {name}: the shipped {name} is {whose}, not a train config" in line
    assert "the shipped train configs: " in line


def test_a_command_file_option_resolves_names_of_its_own_command(capsys):
    """options.command's --config (robustness's): a file, a name of its own, or refused."""

    @dataclass(frozen=True)
    class Toy(ConfigFile):
        episodes: int = option(3, "how many", ge=1)

    got = []
    add_arguments, run = command(Toy, got.append, config_file=True)
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    Path("toy.yaml").write_text("episodes: 9\n")
    run(parser.parse_args(["--config", "toy.yaml", "--episodes", "4"]))
    run(parser.parse_args(["--config", "toy.yaml"]))
    assert got == [Toy(episodes=4), Toy(episodes=9)]
    with pytest.raises(ValueError, match="the shipped compare is simplecar compare's, not a Toy"):
        run(parser.parse_args(["--config", "compare"]))
    line = run_error(capsys, "robustness", "--config", "ppo")
    assert "the shipped ppo is simplecar train's, not a robustness config" in line
    assert "simplecar robustness has no shipped config" in line


# ---------------------------------------------------------------------------------------
# Every shipped config works where it belongs


@pytest.mark.parametrize("name", list(SHIPPED))
def test_every_shipped_config_loads_in_the_command_it_belongs_to(name):
    entry = SHIPPED[name]
    if entry.kind == "train":
        cfg, _, _ = prepare(train_args("--config", name, "--run-dir", "run"))
        assert cfg.task == entry.task
        assert cfg == TrainConfig.from_yaml(ROOT / "configs" / entry.file).resolved()
    elif entry.kind == "compare":
        args = cli.build_parser("compare").parse_args(["compare", "--config", str(entry.path)])
        assert config_from_args(args) == CompareConfig()
    elif entry.kind == "env":
        assert EnvConfig.from_yaml(entry.path) == EnvConfig()
        cfg, _, _ = prepare(train_args("--set", f"env={entry.path}", "--run-dir", "run"))
        assert cfg.env_config() == EnvConfig()
    elif entry.kind == "presets":  # the task's law reads these very presets
        assert load_presets(entry.path, task=entry.task) == load_presets(task=entry.task)
    elif entry.kind == "planner":  # mpc reads these very presets, on each of its tasks
        assert read_planner_presets(entry.path) == read_planner_presets()
        for task in entry.tasks:
            spec = parse_policy_spec(f"mpc:{entry.path}:default", task)
            assert spec.load().settings == read_planner_presets()["default"]
    else:
        assert entry.kind == "rl-zoo"
        assert list(yaml.safe_load(entry.path.read_text())) == list(entry.tasks)


def test_the_suite_lists_the_train_configs_the_catalogue_names():
    named = {}
    for task, suite_entry in SUITE.items():
        for path in suite_entry.train_configs:  # configs/<name>.yaml, the clone's copy
            named[Path(path).stem] = task
            assert (ROOT / path).read_text() == (DATA / Path(path).name).read_text()
    assert named == {name: SHIPPED[name].task for name in TRAIN}


def test_compare_tune_and_response_take_a_shipped_name():
    from agents.evaluation.response import ResponseArgs
    from agents.experiments.tune import TuneConfig

    args = argparse.Namespace(config="compare")
    assert config_from_args(args) == CompareConfig.from_yaml(SHIPPED["compare"].path)
    task = "SimpleCarArrive-v0"
    tune = TuneConfig(
        policy="ppo", study="s", task=task, config="ppo_arrive", overrides=("seed=3",)
    )
    base, recipe = tune.base_train_config(), TrainConfig.from_yaml(SHIPPED["ppo_arrive"].path)
    assert base.task == task and base.seed == 3 and base.ppo == recipe.ppo
    assert ResponseArgs(config="controller_arrive").config == SHIPPED["controller_arrive"].path
    with pytest.raises(ValueError, match="the shipped ppo is simplecar train's, not a presets"):
        ResponseArgs(config="ppo")
    with pytest.raises(ValueError, match="--config ppo_nope: no such file.*ppo_arrive"):
        TuneConfig(policy="ppo", study="s", config="ppo_nope")


def test_a_folder_named_like_a_shipped_config_does_not_shadow_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ppo_arrive").mkdir()
    assert resolve("ppo_arrive", "train") == SHIPPED["ppo_arrive"].path
