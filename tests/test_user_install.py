"""The install a user makes, not the one the tests run in: every subcommand, at small sizes.

The test command installs ``.[dev]``, whose pins (tianshou's ``pandas<3``) resolve other
versions than the README's main command does; a user's ``simplecar report`` once crashed on
pandas 3 while every test passed. So this builds a fresh virtual environment the way the main
command does — ``torch==2.13.0`` first, then the package with the main command's extras and
nothing dev-only — from a wheel of this checkout, and runs every subcommand there, from a
folder outside the checkout (a wheel user has no ``configs/``: the shipped configs go by name,
``simplecar configs`` and ``--config ppo_arrive``).

It installs from the package index (pip's cache makes the second time fast), so it needs
what the README's commands need; it is slow (about two minutes of install) and runs in CI.
"""

import os
import re
import shutil
import subprocess
import venv
from pathlib import Path

import pytest
from helpers import extra_distributions

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _main_command_extras() -> str:
    """The extras the README's main command installs, e.g. ``all`` from ``-e ".[all]"``."""
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- main-command -->", 1)[1].split("```", 2)[1]
    found = re.search(r"pip install[^&]*?\"?\.\[([a-z0-9,-]+)\]\"?", block)
    assert found, block
    return found.group(1)


@pytest.fixture(scope="module")
def user_env(tmp_path_factory):
    """(simplecar executable, environment, work folder) of a fresh user install."""
    base = tmp_path_factory.mktemp("user-install")
    src = base / "src"  # a clean copy: no build/, egg-info or numba cache of the checkout
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "*.nbi", "*.nbc")
    for name in ("simplecar_env", "agents"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    venv.EnvBuilder(with_pip=True).create(base / "venv")
    python = base / "venv" / "bin" / "python"
    pip = [str(python), "-m", "pip", "--disable-pip-version-check", "-q"]
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    subprocess.run([*pip, "install", "torch==2.13.0"], check=True, timeout=900, env=clean)
    wheels = base / "wheels"
    subprocess.run([*pip, "wheel", "--no-deps", "-w", wheels, src], check=True, timeout=600,
                   env=clean)  # fmt: skip
    (wheel,) = wheels.glob("simplecar-*.whl")
    extras = _main_command_extras()
    subprocess.run([*pip, "install", f"simplecar[{extras}] @ {wheel.as_uri()}"], check=True,
                   timeout=1200, env=clean)  # fmt: skip
    work = base / "work"
    work.mkdir()
    env = {**clean, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy",
           "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}  # fmt: skip
    return base / "venv" / "bin" / "simplecar", env, work


def _run(user_env, *args, timeout=600):
    simplecar, env, work = user_env
    done = subprocess.run([str(simplecar), *args], cwd=work, env=env, capture_output=True,
                          text=True, timeout=timeout)  # fmt: skip
    assert done.returncode == 0, (args, done.stdout[-2000:], done.stderr[-3000:])
    assert "Traceback" not in done.stderr, done.stderr[-3000:]
    return done


def test_the_install_has_no_dev_packages_and_runs_outside_the_checkout(user_env):
    simplecar, env, work = user_env
    python = simplecar.parent / "python"
    # What the test command's .[dev] adds to the main command's extras (rliable and the
    # pandas 2 that tianshou pins among them): none of it may be in the user's install.
    main = set().union(*(extra_distributions(e) for e in _main_command_extras().split(",")))
    dev_only = sorted(extra_distributions("dev") - main)
    assert {"pytest", "rliable", "tianshou"} <= set(dev_only)
    # Installed, and required by no installed package (its own extras' requirements, such
    # as gymnasium's pytest for "testing", do not count): only .[dev] would have put it there.
    code = (
        "import re, sys, agents, importlib.metadata as m\n"
        "print(agents.__file__)\n"
        "norm = lambda n: re.sub(r'[-_.]+', '-', n).lower()\n"
        "wanted = {norm(re.split(r'[ ;<>=!~\\[(]', r, maxsplit=1)[0])\n"
        "          for d in m.distributions() if norm(d.metadata['Name']) != 'simplecar'\n"
        "          for r in (d.requires or []) if 'extra' not in r.partition(';')[2]}\n"
        "have = {norm(d.metadata['Name']) for d in m.distributions()}\n"
        "print(' '.join(d for d in sys.argv[1:] if d in have and d not in wanted))"
    )
    done = subprocess.run([str(python), "-c", code, *dev_only], cwd=work, env=env,
                          capture_output=True, text=True, check=True)  # fmt: skip
    where, *dev = done.stdout.splitlines()
    assert str(simplecar.parents[1]) in where  # the wheel in the venv, not this checkout
    assert dev == [""], dev  # nothing the test command's .[dev] adds
    assert _run(user_env, "--help").stdout.count("simplecar") >= 1
    import tomllib  # 3.11+, as tests/test_packaging.py reads it

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert _run(user_env, "--version").stdout.strip() == f"simplecar {declared}"
    assert "--policy SPEC" in _run(user_env, "play", "--help").stdout  # play imports from a wheel


def test_compare_response_record(user_env):
    work = user_env[2]
    out = _run(user_env, "compare", "--episodes", "20", "--out", "compare").stdout
    assert "PPO" in out and "tuned" in out
    assert (work / "compare" / "summary.json").is_file()
    _run(user_env, "response", "--out", "step.png")
    assert (work / "step.png").stat().st_size > 10_000
    _run(user_env, "record", "--policy", "controller:tuned", "--episodes", "1",
         "--out", "rollout.mp4")  # fmt: skip
    assert (work / "rollout.mp4").read_bytes()[4:8] == b"ftyp"  # an MP4 container


def test_benchmark_and_robustness(user_env):
    work = user_env[2]
    _run(user_env, "benchmark", "--episodes", "10", "--no-plots", "--out", "bench")
    table = (work / "bench" / "benchmark.md").read_text()
    assert table.count("| PPO |") == 4, table  # every task's shipped model came with the wheel
    _run(user_env, "robustness", "--task", "SimpleCarArrive-v0", "--policy", "controller:tuned",
         "--policy", "ppo:robust", "--grid", "mass=0.5,2", "--episodes", "5",
         "--out", "robust")  # fmt: skip
    assert (work / "robust" / "robustness.json").is_file()
    assert list((work / "robust").glob("heatmap_*.png"))


TINY = ["--set", "ppo.n_steps=64", "--set", "ppo.batch_size=256", "--set", "ppo.n_epochs=1",
        "--set", "eval_freq=1024", "--set", "checkpoint_freq=1024"]  # fmt: skip


def test_the_shipped_configs_go_by_name(user_env):
    """A wheel has no configs/ folder: its configs are listed and printed by name (and
    test_train_tune_sweep_report trains one, --config ppo_arrive)."""
    rows = [line.split()[0] for line in _run(user_env, "configs").stdout.splitlines()[1:]
            if line[:1].strip()]  # fmt: skip
    assert {"ppo_arrive", "ppo_robust", "sac_her", "compare", "env", "rl_zoo/ppo"} <= set(rows)
    text = _run(user_env, "configs", "ppo_arrive").stdout
    assert text == (ROOT / "agents" / "data" / "ppo_arrive.yaml").read_text()


def test_train_tune_sweep_report(user_env):
    work = user_env[2]
    # A shipped model's recipe, by name: the packaged config (the wheel has no configs/).
    out = _run(user_env, "train", "--config", "ppo_arrive", "--total-timesteps", "1024",
               "--n-envs", "8", "--no-progress-bar", "--run-dir", "runs/ppo", *TINY,
               "--set", "n_eval_episodes=8").stdout  # fmt: skip
    assert "SimpleCarArrive-v0" in out
    assert (work / "runs" / "ppo" / "model.zip").is_file()
    assert "task: SimpleCarArrive-v0" in (work / "runs" / "ppo" / "config.yaml").read_text()
    _run(user_env, "tune", "--policy", "controller", "--study", "law", "--n-trials", "3",
         "--episodes", "10", "--storage", "law.journal", "--root", "studies")  # fmt: skip
    _run(user_env, "sweep", "--study", "seeds", "--task", "SimpleCar-v0", "--seeds", "0-1",
         "--episodes", "10", "--storage", "seeds.journal", "--root", "studies",
         "--set", "total_timesteps=1024", "--set", "n_envs=8", *TINY)  # fmt: skip
    out = _run(user_env, "report", "--study", "seeds", "--storage", "seeds.journal",
               "--reps", "200", "--out", "report").stdout  # fmt: skip
    assert "SimpleCar-v0" in out
    for name in ("report.json", "report.md", "report.png"):
        assert (work / "report" / name).stat().st_size > 100, name
