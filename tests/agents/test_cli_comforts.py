"""What a newcomer expects of ``simplecar``: ``--version``, a typo named by its own command
with the nearest flag, no silently abbreviated flags, every policy kind in the help, tables
that fit 80 columns, and a second run that never silently writes over the first."""

from __future__ import annotations

import json
import re
from importlib.metadata import version

import pytest

from agents import cli
from agents.evaluation import specs
from agents.evaluation.compare import CompareConfig

FAST = ["--policy", "controller", "--no-plots", "--no-gif"]


COMMANDS = list(cli.SUBCOMMANDS)


def _usage_error(capsys, argv):
    """Run ``argv``, expect argparse's exit 2; return stderr."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err


def _one_line(capsys, argv):
    """Run ``argv``, expect the one-line error of a refused command; return it."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"simplecar {argv[0]}: error: "), err
    return lines[0]


# -- --version ----------------------------------------------------------------------------


def test_version_prints_the_installed_distributions_version(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"simplecar {version('simplecar')}"
    assert re.fullmatch(r"simplecar \d+\.\d+\.\d+\S*", out)


def test_an_uninstalled_source_tree_reports_the_packages_own_version(monkeypatch):
    import importlib.metadata

    import simplecar_env

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    assert cli.version() == simplecar_env.__version__ == version("simplecar")


# -- typos and abbreviations ----------------------------------------------------------------


def test_a_mistyped_flag_shows_the_commands_usage_and_the_nearest_flag(capsys):
    err = _usage_error(capsys, ["compare", "--episdoes", "5"])
    assert err.startswith("usage: simplecar compare ")  # the command's usage, not simplecar's
    assert "--episodes N" in err and "COMMAND ..." not in err
    last = err.strip().splitlines()[-1]
    assert last == (
        "simplecar compare: error: unrecognized arguments: --episdoes 5; did you mean --episodes?"
    )


def test_an_abbreviated_flag_is_refused_not_taken(capsys):
    err = _usage_error(capsys, ["compare", "--episode", "5"])
    assert "unrecognized arguments: --episode 5; did you mean --episodes?" in err
    with pytest.raises(SystemExit):
        cli.build_parser("compare").parse_args(["compare", "--episode", "5"])
    args = cli.build_parser("compare").parse_args(["compare", "--episodes", "5"])
    assert args.episodes == 5


def test_a_typo_of_a_required_flag_is_named_as_the_typo(capsys):
    err = _usage_error(capsys, ["record", "--polcy", "controller"])
    assert err.startswith("usage: simplecar record ")
    assert "did you mean --policy?" in err and "required" not in err


def test_a_flag_like_no_other_gets_no_guess(capsys):
    err = _usage_error(capsys, ["compare", "--zzzzzz", "1"])
    assert err.strip().endswith("unrecognized arguments: --zzzzzz 1")


def test_an_unknown_command_suggests_the_nearest(capsys):
    err = _usage_error(capsys, ["compar"])
    assert "unknown command 'compar'; did you mean compare?" in err
    err = _usage_error(capsys, ["xyzzy"])
    assert "unknown command 'xyzzy'." in err and "did you mean" not in err


@pytest.mark.parametrize("name", COMMANDS)
def test_no_parser_takes_abbreviations_and_every_help_works(name, capsys):
    parser = cli.build_parser(name)
    assert parser.allow_abbrev is False
    sub = next(a for a in parser._actions if a.dest == "command").choices[name]
    assert sub.allow_abbrev is False and isinstance(sub, cli.CommandParser)
    with pytest.raises(SystemExit) as exc:
        cli.main([name, "--help"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: simplecar {name}")


def test_the_commands_being_written_are_registered_and_never_imported_eagerly():
    assert cli.SUBCOMMANDS["configs"][0] == "agents.configs"
    assert cli.SUBCOMMANDS["play"][0] == "agents.play" and "pygame" in cli.SUBCOMMANDS["play"][2]
    import sys

    before = {m for m in ("agents.configs", "agents.play") if m in sys.modules}
    cli.build_parser("compare")
    assert {m for m in ("agents.configs", "agents.play") if m in sys.modules} == before


# -- every policy kind in the help ----------------------------------------------------------


def _policy_flag(name):
    parser = cli.build_parser(name)
    sub = next(a for a in parser._actions if a.dest == "command").choices[name]
    return next((a for a in sub._actions if "--policy" in a.option_strings), None)


# Every command whose --policy takes a policy spec; tune's chooses what to tune (law or PPO).
SPEC_COMMANDS = ["compare", "record", "robustness", "play"]


def test_the_commands_taking_a_spec_are_all_listed():
    taking = [n for n in cli.SUBCOMMANDS if n != "tune" and _policy_flag(n) is not None]
    assert sorted(taking) == sorted(SPEC_COMMANDS)


@pytest.mark.parametrize("name", SPEC_COMMANDS)
def test_every_policy_help_lists_every_kind(name):
    text = " ".join(_policy_flag(name).help.split())
    assert specs.spec_forms() in text
    for kind in specs.KINDS:
        assert f"{kind}[:" in text, (name, kind)


def test_the_kinds_are_listed_from_the_parsers_own_list(monkeypatch):
    monkeypatch.setattr(specs, "KINDS", (*specs.KINDS, "cem"))
    assert specs.spec_forms().endswith(", mpc[:PRESET], cem[:PATH]")
    assert "cem[:PATH]" in specs.kinds_help()
    with pytest.raises(ValueError, match=r"valid specs: controller\[:PRESET\], .*cem\[:PATH\]"):
        specs.parse_policy_spec("nope")


# -- tables fit 80 columns -----------------------------------------------------------------


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    from agents.evaluation.compare.runner import compare

    out = tmp_path_factory.mktemp("tables") / "out"
    config = CompareConfig(
        episodes=8, out=str(out), plots=False, gif=False,
        policies=("controller:critically_damped", "controller:oscillating", "controller:tuned"),
    )  # fmt: skip
    return compare(config, echo=None, show_table=False).summary


def _render(tables_of, width):
    from rich.console import Console

    console = Console(width=width, record=True, force_terminal=False, color_system=None)
    tables_of(console)
    return console.export_text()


@pytest.mark.parametrize("width", [80, 50])
def test_compares_tables_fit_the_terminal_and_cut_no_cell(summary, width):
    from agents.evaluation.compare.report import bearing_rows, print_tables, table_rows

    text = _render(lambda console: print_tables(summary, console), width)
    assert "…" not in text
    assert max(len(line) for line in text.splitlines()) <= width
    # Every value and interval is there whole, on one line.
    refs = summary["parameters"]["paired_references"]
    for _, rows in [table_rows(summary, paired=False), *(bearing_rows(summary, r) for r in refs)]:
        for row in rows:
            for value, detail in row:
                assert value in text, value
                for part in detail.split("\n"):
                    assert part in text, part
    assert "time to goal [s]" in " ".join(text.split())  # a header's unit is not read as markup


def test_a_column_wider_than_the_terminal_is_folded_never_elided():
    from agents.evaluation.compare.report import rich_tables

    long = "PPO (" + "x" * 60 + ")"
    rows = [[(long, ""), ("12.5 %", "[1.0, 99.0]"), ("3.14", "")]]
    text = _render(
        lambda c: [c.print(t) for t in rich_tables("t", ["policy", "a", "b"], rows, c.width)], 40
    )
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= 40
    tables = text.count("policy")
    assert tables == 2 and text.count("x") == 60 * tables  # the name whole in both, folded
    assert "[1.0, 99.0]" in text and "3.14" in text


# -- a second run never overwrites the first --------------------------------------------------


def test_compare_into_an_earlier_runs_folder_is_refused_before_any_work(tmp_path, capsys, no_work):
    out = tmp_path / "results"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    line = _one_line(capsys, ["compare", *FAST, "--out", str(out)])
    assert f"{out}/ already holds an earlier run's output (summary.json)" in line
    assert "--overwrite" in line and "--out another folder" in line
    assert (out / "summary.json").read_text() == "{}"


def test_compare_twice_needs_overwrite_the_second_time(tmp_path, capsys):
    out = tmp_path / "results"
    argv = ["compare", *FAST, "--episodes", "3", "--out", str(out)]
    assert cli.main(argv) == 0
    first = (out / "summary.json").read_text()
    capsys.readouterr()
    assert "already holds" in _one_line(capsys, argv)
    assert cli.main([*argv, "--overwrite"]) == 0
    assert (
        json.loads((out / "summary.json").read_text())["parameters"]
        == json.loads(first)["parameters"]
    )


def test_overwrite_replaces_the_earlier_run_and_only_its_files(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    for name in ("summary.json", "compare.gif", "trajectories.png", "notes.txt"):
        (out / name).write_text("earlier")
    assert cli.main(["compare", *FAST, "--episodes", "2", "--out", str(out), "--overwrite"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "compare.gif" not in names and "trajectories.png" not in names  # not this run's
    assert (out / "notes.txt").read_text() == "earlier"  # not a file compare writes: kept
    assert (out / "summary.json").read_text() != "earlier"


def test_robustness_overwrite_drops_the_earlier_grids_heatmaps(tmp_path):
    out = tmp_path / "grid"
    out.mkdir()
    (out / "heatmap_gone_policy.png").write_bytes(b"earlier")
    argv = ["robustness", "--policy", "controller:tuned", "--episodes", "2", "--grid",
            "mass=1,2", "--no-plots", "--out", str(out), "--overwrite"]  # fmt: skip
    assert cli.main(argv) == 0
    assert not (out / "heatmap_gone_policy.png").exists()
    assert (out / "robustness.json").is_file()


def test_a_folder_of_other_files_is_no_earlier_run(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert cli.main(["compare", *FAST, "--episodes", "2", "--out", str(out)]) == 0
    assert (out / "notes.txt").read_text() == "mine\n" and (out / "summary.json").is_file()


def test_overwrite_is_a_command_line_setting_only(tmp_path):
    config = tmp_path / "compare.yaml"
    config.write_text("overwrite: true\n")
    with pytest.raises(ValueError, match="can only be set on the command line"):
        CompareConfig.from_yaml(config)
    assert "overwrite" not in CompareConfig(overwrite=True).to_dict()


@pytest.mark.parametrize(
    ("argv", "existing"),
    [
        (["record", "--policy", "controller", "--out", "{tmp}/run.gif"], "run.gif"),
        (["response", "--out", "{tmp}/step.png"], "step.png"),
    ],
    ids=["record", "response"],
)
def test_an_existing_output_file_is_refused_before_any_work(argv, existing, tmp_path, capsys,
                                                            no_work):  # fmt: skip
    (tmp_path / existing).write_bytes(b"earlier")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    line = _one_line(capsys, argv)
    assert f"{tmp_path / existing} already exists" in line
    assert "--overwrite" in line and "--out another file" in line
    assert (tmp_path / existing).read_bytes() == b"earlier"


@pytest.mark.parametrize("earlier", ["robustness.json", "heatmap_tuned.png"])
def test_robustness_refuses_an_earlier_grid_before_any_work(earlier, tmp_path, capsys, no_work):
    out = tmp_path / "grid"
    out.mkdir()
    (out / earlier).write_text("x")
    argv = ["robustness", "--policy", "controller:tuned", "--episodes", "2", "--out", str(out)]
    line = _one_line(capsys, argv)
    assert f"already holds an earlier run's output ({earlier})" in line


def test_report_refuses_an_earlier_report_before_reading_a_study(tmp_path, capsys):
    pytest.importorskip("optuna")
    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("x")
    missing = tmp_path / "nowhere.journal"  # never opened: the refusal comes first
    line = _one_line(capsys, ["report", "--study", "s", "--storage", str(missing),
                              "--out", str(out)])  # fmt: skip
    assert "already holds an earlier run's output (report.md)" in line
    assert not missing.exists()


@pytest.mark.slow
def test_benchmark_prints_its_table_and_refuses_a_second_run(tmp_path, capsys):
    out = tmp_path / "bench"
    argv = ["benchmark", "--task", "SimpleCarArrive-v0", "--episodes", "4", "--no-plots",
            "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "simplecar benchmark: 4 episodes per task and policy, seed 0" in printed
    assert "SimpleCarArrive-v0" in printed and "time vs law" in printed
    assert re.search(r"tuned\s+\d+\.\d %", printed)
    line = _one_line(capsys, argv)
    assert f"{out}/ already holds an earlier run's output (benchmark.json, benchmark.md)" in line
    assert cli.main([*argv, "--overwrite"]) == 0


def test_overwrite_removes_only_files_of_the_commands_own_names(tmp_path):
    from agents.outputs import remove_stale

    (tmp_path / "heatmap_old.png").write_bytes(b"old")
    (tmp_path / "heatmap_dir.png").mkdir()  # a folder matching the pattern is left alone
    (tmp_path / "notes.txt").write_text("mine")
    removed = remove_stale(tmp_path, ["robustness.json"], keep=[], patterns=["heatmap_*.png"])
    assert removed == ["heatmap_old.png"]
    assert (tmp_path / "heatmap_dir.png").is_dir() and (tmp_path / "notes.txt").exists()
