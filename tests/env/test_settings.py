"""Each setting declared once: the declaration checks, names the flag, writes the spec's limits
table and the shipped YAML's comments."""

import argparse
from dataclasses import dataclass
from pathlib import Path

import pytest

from simplecar_env import EnvConfig
from simplecar_env.config import shipped_configs
from simplecar_env.configfile import ConfigFile
from simplecar_env.settings import declared, limits_table, setting, yaml_text
from simplecar_env.tasks import ALL_TASKS
from simplecar_env.tour import TourConfig

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Toy(ConfigFile):
    rate: float = setting(0.5, "a rate", unit="1/s", gt=0.0, le=1.0)
    steps: int = setting(3, "how many", ge=1, lt="limit", note="below limit")
    mode: str = setting("a", "which", choices=("a", "b"))
    on: bool = setting(True, "switch")
    cap: float | None = setting(None, "optional cap", kind=None)

    _field_label = "toy."


@dataclass(frozen=True)
class Child(Toy):
    steps: int = 5  # a new default; the declaration (and its check) is Toy's


def test_the_shipped_configs_are_what_the_declarations_write():
    for name, text in shipped_configs().items():
        assert (ROOT / "configs" / name).read_text() == text, (
            f"configs/{name} is generated: run python -m agents.shipped"
        )
    assert EnvConfig.from_yaml(ROOT / "configs" / "env.yaml") == EnvConfig()


def test_a_declared_field_is_checked_with_the_validators_messages():
    assert Toy(rate=1).rate == 1.0 and type(Toy(rate=1).rate) is float
    for kwargs, message in [
        ({"rate": 0.0}, r"toy.rate must be in \(0, 1\], got 0"),
        ({"rate": "x"}, "toy.rate must be a number, got the string 'x'"),
        ({"steps": 0}, "toy.steps must be >= 1, got 0"),
        ({"steps": 2.0}, "toy.steps must be an int, got 2.0"),
        ({"mode": "c"}, r"toy.mode must be one of \['a', 'b'\], got 'c'"),
        ({"on": 1}, "toy.on must be true or false, got 1"),
    ]:
        with pytest.raises(ValueError, match=message):
            Toy(**kwargs)
    assert Toy(steps=10**6).steps == 10**6  # a string bound is shown, never checked here


def test_a_redeclared_default_keeps_the_base_declaration():
    assert Child().steps == 5
    with pytest.raises(ValueError, match="toy.steps must be >= 1"):
        Child(steps=0)
    assert dict((f.name, s.help) for f, s in declared(Child))["steps"] == "how many"
    with pytest.raises(ValueError, match="TourConfig.max_episode_steps must be in"):
        TourConfig(max_episode_steps=0)  # TourConfig redeclares only its 800-step default


def test_the_limits_table_has_a_row_per_setting():
    table = limits_table(EnvConfig).splitlines()
    assert table[0].split("|")[1:-1] == [
        f" {h.ljust(len(c) - 2)} " for h, c in zip(
            ["setting", "default", "unit", "bounds", "meaning"], table[0].split("|")[1:-1],
            strict=True,
        )
    ]  # fmt: skip
    rows = {line.split("|")[1].strip(): line for line in table[2:]}
    assert len(rows) == len(table) - 2
    assert "``car.mass``" in rows and "``randomize.mass``" in rows and "``car``" not in rows
    assert (
        "(0, min_goal_distance)" in rows["``goal_radius``"] and "| cm " in rows["``goal_radius``"]
    )
    assert "(0, 1e5]" in rows["``arena_half_size``"]
    assert "[16, 4096], a multiple of 16" in rows["``screen_size``"]
    assert r"\|f\| limit" in rows["``car.max_force``"]  # a pipe in a cell is escaped
    assert all(line.count("|") - line.count(r"\|") == 6 for line in table)


def test_yaml_comments_say_help_unit_and_bounds():
    lines = yaml_text(Toy()).splitlines()
    assert lines == [
        "rate: 0.5".ljust(28) + "# a rate [1/s]; (0, 1]",
        "steps: 3".ljust(28) + "# how many; [1, limit), below limit",
        "mode: a".ljust(28) + "# which; a | b",
        "on: true".ljust(28) + "# switch",
        "cap: null".ljust(28) + "# optional cap",
    ]
    long = yaml_text(Toy(), width=40)  # a comment too long for the line goes above its key
    assert "# a rate [1/s]; (0, 1]\nrate: 0.5\n" in long


def test_option_fields_are_settings_and_nested_sections_get_dotted_flags():
    from agents.options import add_options, given, option

    @dataclass(frozen=True)
    class Section(ConfigFile):
        learning_rate: float = setting(3e-4, "step size", gt=0.0)
        net_arch: tuple[int, ...] = option((64, 64), "widths", many=True)

    parser = argparse.ArgumentParser()
    add_options(parser, Section, prefix="ppo.")
    args = parser.parse_args(["--ppo.learning-rate", "1e-4", "--ppo.net-arch", "32", "32"])
    assert given(args, Section, prefix="ppo.") == {
        "ppo.learning_rate": 1e-4,
        "ppo.net_arch": (32, 32),
    }
    help_text = parser.format_help()
    assert "step size (default 0.0003, > 0)" in " ".join(help_text.split())


@pytest.mark.parametrize("env_id", list(ALL_TASKS))
def test_each_task_spec_holds_its_configs_generated_limits_table(env_id):
    """A task's spec lists the settings its config adds (or re-defaults) as the declarations
    write them, so the table cannot drift from the checks; SimpleCar-v0's lists EnvConfig's
    every setting, the car's and the mismatch's included."""
    import gymnasium as gym

    # the nearest class that declares fields of its own (ArriveGoalConfig only combines two)
    mro = ALL_TASKS[env_id].config_class.__mro__
    own = next(c for c in mro if c.__dict__.get("__annotations__"))
    table = (
        limits_table(EnvConfig, indent="    ")
        if own is EnvConfig
        else limits_table(own, own=True, indent="    ")
    )
    env = gym.make(env_id)
    try:
        doc = type(env.unwrapped).__doc__ or ""
    finally:
        env.close()
    assert table in doc
    assert "## Arguments" in doc
