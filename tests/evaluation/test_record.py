import numpy as np
import pytest

from agents import cli
from agents.evaluate import evaluate
from agents.evaluation.record import BAND_HEIGHT, RecordConfig, Recorder, record
from agents.policies.law import ProportionalDampingController
from simplecar_env import make_env
from simplecar_env.config import EnvConfig

SMALL = EnvConfig(screen_size=128)  # same physics, small frames: fast to render and encode


def law(name="critically_damped"):
    return ProportionalDampingController.from_preset(name)


def read_video(path):
    import imageio.v2 as imageio

    reader = imageio.get_reader(path, format="FFMPEG")
    try:
        frames = [frame for frame in reader]
        fps = reader.get_meta_data()["fps"]
    finally:
        reader.close()
    return frames, fps


def test_episode_frames_match_the_evaluator_and_start_clean():
    recorder = Recorder([("law", law())], SMALL)
    seeds = [3, 4]
    episodes = [list(recorder.episode(s)) for s in seeds]
    recorder.close()
    ref = evaluate(law(), episodes=2, seed=3, config=SMALL)
    for frames, outcome, steps, success in zip(
        episodes, recorder.outcomes, ref.steps, ref.success, strict=True
    ):
        # The reset frame, then one per step, the last included; same episode as compare's.
        assert len(frames) == steps + 1
        assert outcome[0].steps == steps and outcome[0].success == success
        assert all(f.shape == (128 + BAND_HEIGHT, 128, 3) and f.dtype == np.uint8 for f in frames)
    # Each episode starts from a clean reset frame: a fresh env's, no trail carried over.
    env = make_env(SMALL, render_mode="rgb_array")
    env.reset(seed=4)
    fresh = env.render()
    env.close()
    assert np.array_equal(episodes[1][0][:128], fresh)
    assert not np.array_equal(episodes[1][0][:128], episodes[0][-1][:128])


def test_side_by_side_holds_the_finished_half():
    recorder = Recorder([("fast", law()), ("slow", law("oscillating"))], SMALL)
    frames = list(recorder.episode(0))
    fast, slow = recorder.outcomes[0]
    recorder.close()
    assert fast.steps < slow.steps and len(frames) == slow.steps + 1
    assert frames[0].shape == (128 + BAND_HEIGHT, 256, 3)
    tail = [f[:128, :127] for f in frames[fast.steps :]]  # the left view, seam excluded
    assert all(np.array_equal(t, tail[0]) for t in tail)
    assert not np.array_equal(frames[-1][:128, 129:], frames[fast.steps][:128, 129:])


@pytest.mark.slow
def test_record_writes_an_mp4_with_every_frame(tmp_path):
    out = tmp_path / "run.mp4"
    outcomes = record(
        RecordConfig(policy="controller", episodes=2, seed=5, out=str(out)), verbose=False
    )
    steps = [o[0].steps for o in outcomes]
    assert steps == list(evaluate(law(), 2, seed=5).steps)
    frames, fps = read_video(out)
    assert len(frames) == sum(s + 1 for s in steps)
    assert frames[0].shape == (512 + BAND_HEIGHT, 512, 3)
    assert fps == make_env().metadata["render_fps"] == 20
    assert not list(tmp_path.glob(".*tmp*"))


@pytest.mark.slow
def test_record_side_by_side_mp4(tmp_path):
    env_yaml = tmp_path / "env.yaml"
    env_yaml.write_text("screen_size: 128\n")
    out = tmp_path / "duel.mp4"
    code = cli.main(
        ["record", "--policy", "controller", "--side-by-side", "controller:oscillating",
         "--episodes", "2", "--env", str(env_yaml), "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    frames, _ = read_video(out)
    per_episode = [
        max(a, b) + 1
        for a, b in zip(
            evaluate(law(), 2, 0, SMALL).steps,
            evaluate(law("oscillating"), 2, 0, SMALL).steps,
            strict=True,
        )
    ]
    assert len(frames) == sum(per_episode)
    assert frames[0].shape == (128 + BAND_HEIGHT, 256, 3)


def test_record_gif(tmp_path):
    from PIL import Image

    out = tmp_path / "one.gif"
    env_yaml = tmp_path / "env.yaml"
    env_yaml.write_text("screen_size: 128\n")
    [[outcome]] = record(
        RecordConfig(policy="controller:tuned", episodes=1, out=str(out), env=str(env_yaml)),
        verbose=False,
    )
    with Image.open(out) as gif:
        assert gif.n_frames == outcome.steps + 1
        assert gif.size == (128, 128 + BAND_HEIGHT)


def test_record_config_errors(tmp_path):
    with pytest.raises(ValueError, match="out must end in .mp4 or .gif"):
        RecordConfig(policy="controller", out="run.avi")
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        RecordConfig(policy="controller", episodes=0)
    with pytest.raises(ValueError, match="unknown policy kind"):
        RecordConfig(policy="random")
    with pytest.raises(ValueError, match="unknown controller preset"):
        RecordConfig(policy="controller", side_by_side="controller:nope")


def test_record_missing_model_is_an_error(tmp_path, capsys):
    missing = tmp_path / "nothing-here"
    out = tmp_path / "x.mp4"
    code = cli.main(["record", "--policy", f"ppo:{missing}", "--out", str(out)])
    assert code == 2
    assert str(missing) in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_writers_never_follow_a_link_planted_in_the_output_folder(tmp_path, suffix):
    """The temp file is made exclusively under an unpredictable name: a planted link at the
    name the MP4 writer used to pick (.<stem>.<pid>.tmp<suffix>), or at names of the
    .<name>.* pattern the temp files have now, is neither written through nor moved."""
    import os

    from agents.evaluation.record import write_gif, write_mp4

    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / f"run{suffix}"
    planted = [
        tmp_path / f".run.{os.getpid()}.tmp{suffix}",
        tmp_path / f".{out.name}.tmp{suffix}",
        tmp_path / f".{out.name}.tmp",
        tmp_path / f".{out.name}.AAAAAAAA.tmp{suffix}",
    ]
    for link in planted:
        link.symlink_to(victim)
    frames = [np.full((32, 48, 3), 40 * k, dtype=np.uint8) for k in range(4)]
    if suffix == ".mp4":
        assert write_mp4(out, iter(frames), fps=20) == 4
        assert len(read_video(out)[0]) == 4
    else:
        assert write_gif(out, frames, fps=20) == 4
    assert out.is_file() and not out.is_symlink()
    assert victim.read_text() == "precious"
    assert all(link.is_symlink() and link.resolve() == victim for link in planted)
    leftovers = set(tmp_path.iterdir()) - {victim, out, *planted}
    assert not leftovers


def test_the_planner_is_recorded_driving_the_evaluators_episode():
    """record attaches the privileged planner to its env after each reset, as the evaluator
    does to its vector env: the same episodes, step for step."""
    from agents.suite import make_planner

    planner = make_planner("default")
    recorder = Recorder([("MPC", planner), ("law", law())], SMALL)
    for seed in (5, 6):
        for _ in recorder.episode(seed):
            pass
    recorder.close()
    ref = evaluate(make_planner("default"), episodes=2, seed=5, config=SMALL)
    assert [o[0].steps for o in recorder.outcomes] == ref.steps.tolist()
    assert all(o[0].success for o in recorder.outcomes)
