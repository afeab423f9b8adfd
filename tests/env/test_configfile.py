"""Every config file is read strictly: duplicate keys, alias bombs and wrong files are refused
at once, with one short line that names the file."""

import tracemalloc
from pathlib import Path

import pytest
import yaml

from simplecar_env.config import EnvConfig
from simplecar_env.configfile import (
    MAX_ALIAS_NODES,
    MAX_FILE_BYTES,
    parse_yaml,
    read_yaml,
)
from simplecar_env.validate import MAX_ECHO

ROOT = Path(__file__).resolve().parents[2]


def bomb(levels=9, key="car"):
    """The "billion laughs": level k is nine aliases of level k - 1 (9**levels leaves)."""
    names = [chr(ord("a") + k) for k in range(levels)]
    lines = ["a: &a [" + ",".join(["lol"] * 9) + "]"]
    for prev, name in zip(names, names[1:], strict=False):
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + f"\n{key}: *{names[-1]}\n"


def refused(text, source="cfg.yaml"):
    with pytest.raises(ValueError) as info:
        parse_yaml(text, source)
    message = str(info.value)
    assert message.startswith(f"{source}: ") and "\n" not in message
    return message


@pytest.mark.parametrize(
    ("text", "key", "line"),
    [
        ("car:\n  mass: 2.0\ncar:\n  dt: 0.1\n", "'car'", 3),  # a second block drops the first
        ("car:\n  mass: 2.0\n  dt: 0.1\n  mass: 3.0\n", "'mass'", 4),  # nested
        ("- a: 1\n  b: 2\n  a: 3\n", "'a'", 3),  # in a list item
        ("x: {k: 1, k: 2}\n", "'k'", 1),  # flow style
        ("1: a\n0x1: b\n", "1", 2),  # the same key spelt twice
    ],
)
def test_duplicate_keys_are_refused_naming_the_key_and_its_line(text, key, line):
    message = refused(text)
    assert f"duplicate key {key} at line {line}" in message


def test_a_duplicate_key_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "env.yaml"
    path.write_text("goal_radius: 20.0\ncar: {mass: 2.0}\ncar: {dt: 0.1}\n")
    with pytest.raises(ValueError, match=r"env\.yaml: .*duplicate key 'car' at line 3"):
        EnvConfig.from_yaml(path)


def test_merge_keys_may_still_override_and_aliases_still_share():
    data = parse_yaml("base: &b {x: 1, y: 2}\nd: {<<: *b, x: 3}\ne: *b\n", "m.yaml")
    assert data == {"base": {"x": 1, "y": 2}, "d": {"x": 3, "y": 2}, "e": {"x": 1, "y": 2}}


def test_an_alias_bomb_fails_fast_and_names_the_file():
    text = bomb()
    assert len(text) < 400
    # Memory, not time (the machines are shared): expanded, this bomb is billions of nodes.
    tracemalloc.start()
    message = refused(text, "bomb.yaml")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20_000_000, peak
    assert "alias" in message and len(message) < 300


def test_an_alias_bomb_under_a_config_key_is_refused_before_the_config_sees_it(tmp_path):
    path = tmp_path / "env.yaml"
    path.write_text(bomb(levels=5))  # 59,049 leaves: already past the bound
    with pytest.raises(ValueError, match=r"env\.yaml: refused YAML: .*alias") as info:
        EnvConfig.from_yaml(path)
    assert len(str(info.value)) < 300


def test_a_few_aliases_stay_allowed():
    text = "a: &a [1, 2, 3]\n" + "".join(f"k{i}: *a\n" for i in range(50))
    assert parse_yaml(text, "ok.yaml")["k49"] == [1, 2, 3]
    assert MAX_ALIAS_NODES >= 1000


def test_a_recursive_alias_is_refused():
    assert "itself" in refused("a: &a [1, *a]\n")


@pytest.mark.parametrize(
    "text",
    [
        "[" * 10_000 + "]" * 10_000,
        "- " * 10_000 + "x\n",
        "{a: " * 5_000 + "1" + "}" * 5_000,
    ],
    ids=["flow-list", "block-list", "flow-mapping"],
)
def test_nesting_deeper_than_the_parser_follows_is_one_line(text):
    assert "levels deep" in refused(text, "deep.yaml")


def test_nesting_a_config_never_needs_is_read_as_written():
    # No depth limit of its own (0.3.0 had one, at 100): what the parser can follow is data.
    nested = 1
    for _ in range(150):
        nested = [nested]
    assert parse_yaml("[" * 150 + "1" + "]" * 150, "deep.yaml") == nested


def test_aliases_stacked_deep_cost_nodes_and_meet_the_alias_limit():
    chain = "a0: &a0 [1]\n" + "".join(f"a{k}: &a{k} [*a{k - 1}]\n" for k in range(1, 200))
    assert "alias" in refused(chain)  # 200 levels stacked expand to ~20,000 nodes
    short = "a0: &a0 [1]\n" + "".join(f"a{k}: &a{k} [*a{k - 1}]\n" for k in range(1, 20))
    assert parse_yaml(short, "ok.yaml")["a3"] == [[[[1]]]]


def test_a_non_utf8_file_is_a_clean_error(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("goal_radius: 20.0  # é\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin1\.yaml: .*not UTF-8 .*byte 0xe9"):
        EnvConfig.from_yaml(path)


def test_a_folder_a_device_and_a_huge_file_are_refused(tmp_path):
    # What open() and the size cap give: no special-file checks of its own since 0.4.
    with pytest.raises(ValueError, match="cannot read env config: Is a directory"):
        read_yaml(tmp_path, "env config")
    if Path("/dev/zero").exists():  # endless: the size cap stops the read
        with pytest.raises(ValueError, match="env config is larger than 64 KiB"):
            read_yaml("/dev/zero", "env config")
    big = tmp_path / "big.txt"
    big.write_text(("x" * 999 + "\n") * (MAX_FILE_BYTES // 1000 + 1))
    with pytest.raises(ValueError, match=r"big\.txt: env config is larger than 64 KiB"):
        read_yaml(big, "env config")
    with pytest.raises(FileNotFoundError, match="env config not found"):
        read_yaml(tmp_path / "missing.yaml", "env config")


def test_errors_stay_short_whatever_the_file_holds(tmp_path):
    """A config that points at some other file (or at nothing) never prints that file."""
    text = tmp_path / "notes.txt"
    text.write_text("".join(f"line {k}: {'secret ' * 20}\n" for k in range(5000)))
    long_tag = tmp_path / "tag.yaml"
    long_tag.write_text(f"goal_radius: !<tag:{'x' * 5000}> 1\n")
    cases = [
        {"env": str(text)},  # a text file that happens to be YAML of a sort
        {"env": str(long_tag)},  # the parser's message quotes the tag
        {"env": "y" * 5000},  # a path too long for the file system
    ]
    from agents.evaluation.compare.config import CompareConfig

    for case in cases:
        with pytest.raises(ValueError) as info:
            CompareConfig.from_dict(case)
        message = str(info.value)
        assert len(message) < 3 * MAX_ECHO + 200 and "\n" not in message, message[:500]


def test_a_syntax_error_is_one_line_with_where():
    message = refused("a: [1, 2\nb: 3\n", "bad.yaml")
    assert message.startswith("bad.yaml: not valid YAML:") and "line 2" in message
    assert "day is out of range" in refused("2001-02-30: x\n", "date.yaml")


def test_the_shipped_configs_read_as_before():
    for path in sorted((ROOT / "configs").rglob("*.y*ml")):
        assert read_yaml(path, "config") == yaml.safe_load(path.read_text()), path


def test_a_float_too_large_for_python_is_a_clean_error(tmp_path):
    path = tmp_path / "env.yaml"
    path.write_text("arena_half_size: " + ":".join(["1"] + ["0"] * 180) + ".5\n")
    with pytest.raises(ValueError, match="env.yaml: not valid YAML"):
        read_yaml(path, "env config")
