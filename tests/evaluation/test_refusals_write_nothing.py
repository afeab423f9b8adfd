"""A refused command writes nothing and names the model kind the user gave.

compare, record, robustness and benchmark load policies through :mod:`agents.evaluation.specs`. Each
checks every policy (from the model's manifest, without torch) before it creates its output
folder or loads any model, and a file that is no model of the spec's kind is named as such:
``tqc:/etc/passwd`` is "not a TQC model file", not "a corrupt PPO file".
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from helpers import ship

from agents import cli
from agents.evaluation.specs import parse_policy_spec
from agents.sb3.model_io import MANIFEST

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "agents" / "pretrained"  # SimpleCar-v0's PPO model


@pytest.fixture
def not_a_model(tmp_path):
    path = tmp_path / "passwd"
    path.write_text("root:x:0:0:root:/root:/bin/bash\n")
    return path


def _refused(argv, capsys):
    """The one-line error of a command that must exit 2."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("kind", ["tqc", "sac"])
def test_robustness_refusing_a_file_leaves_no_folder_and_names_its_kind(
    tmp_path, monkeypatch, capsys, not_a_model, kind
):
    monkeypatch.chdir(tmp_path)  # the default --out, results/robustness, is relative
    err = _refused(["robustness", "--policy", f"{kind}:{not_a_model}", "--episodes", "2"], capsys)
    assert f"{not_a_model} is not a {kind.upper()} model file" in err and "PPO" not in err
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    ("command", "out"),
    [
        (["compare", "--policy", "controller"], ["--out", "{tmp}/out"]),
        (["robustness", "--policy", "controller:tuned"], ["--out", "{tmp}/out"]),
        (["record", "--policy", "controller"], ["--out", "{tmp}/out/run.gif"]),
    ],
    ids=["compare", "robustness", "record"],
)
def test_a_model_of_another_kind_or_task_or_no_model_is_refused_before_any_folder(
    tmp_path, capsys, not_a_model, command, out
):
    out = [a.format(tmp=tmp_path) for a in out]
    second = "--side-by-side" if command[0] == "record" else "--policy"
    cases = [
        (f"tqc:{not_a_model}", f"{not_a_model} is not a TQC model file"),
        (f"sac:{tmp_path / 'none.zip'}", f"SAC model not found: {tmp_path / 'none.zip'}"),
        (f"tqc:{SHIPPED}", "this is a PPO model, not TQC; pass it as ppo:"),
        (f"ppo:{SHIPPED / 'goal'}", "this is a SAC model, not PPO"),
    ]
    for spec, words in cases:
        err = _refused([*command, second, spec, *out], capsys)
        assert words in err, (spec, err)
    err = _refused(
        [*command, "--task", "SimpleCarArrive-v0", second, f"ppo:{SHIPPED}", *out], capsys
    )
    assert "trained on SimpleCar-v0, not SimpleCarArrive-v0" in err
    assert not (tmp_path / "out").exists()


def test_a_damaged_archive_is_named_with_the_kind_given(tmp_path):
    model = tmp_path / "model.zip"
    with zipfile.ZipFile(model, "w") as archive:
        archive.writestr(MANIFEST, "{not json")
    with pytest.raises(ValueError, match=r"^TQC model file is corrupt: .*model\.zip"):
        parse_policy_spec(f"tqc:{model}").check()
    with pytest.raises(ValueError, match=r"^SAC model file is corrupt: "):
        parse_policy_spec(f"sac:{tmp_path}", "SimpleCarGoal-v0").load()
    with pytest.raises(ValueError, match=r"^PPO model file is corrupt: "):
        parse_policy_spec(f"ppo:{model}").load()


def test_benchmark_refuses_a_damaged_shipped_model_before_any_task_runs(
    tmp_path, monkeypatch, capsys
):
    tour = tmp_path / "tour"
    tour.mkdir()
    (tour / "model.zip").write_bytes(b"PK\x03\x04 cut short")
    ship(monkeypatch, "SimpleCarTour-v0", tour)
    out = tmp_path / "bench"
    argv = ["benchmark", "--task", "SimpleCar-v0", "--task", "SimpleCarTour-v0"]
    err = _refused([*argv, "--episodes", "2", "--no-plots", "--out", str(out)], capsys)
    assert f"{tour / 'model.zip'} is not a PPO model file" in err
    assert not out.exists()  # not even SimpleCar-v0's comparison was written


# Run in a fresh interpreter: whether torch was imported is what shows the refusal was cheap.
_PROBE = """
import json, sys
from agents.cli import main
codes = [main(argv) for argv in json.loads(sys.argv[1])]
print(json.dumps({"codes": codes, "torch": "torch" in sys.modules}))
"""


def test_a_model_of_another_task_is_refused_without_importing_torch(tmp_path):
    """`compare --policy ppo:<a SimpleCar-v0 run> --task SimpleCarArrive-v0` took 17 s to
    refuse: it built the network (torch, SB3) before reading which task the model is of."""
    out = str(tmp_path / "out")
    runs = [
        ["compare", "--task", "SimpleCarArrive-v0", "--policy", f"ppo:{SHIPPED}", "--out", out],
        ["compare", "--policy", f"tqc:{SHIPPED}", "--out", out],
        ["robustness", "--task", "SimpleCarArrive-v0", "--policy", f"ppo:{SHIPPED}",
         "--out", out],
        ["record", "--task", "SimpleCarTour-v0", "--policy", f"ppo:{SHIPPED}",
         "--out", f"{out}/run.mp4"],
    ]  # fmt: skip
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps(runs)],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result == {"codes": [2, 2, 2, 2], "torch": False}, done.stderr
    assert done.stderr.count("trained on SimpleCar-v0, not") == 3
    assert not Path(out).exists()
