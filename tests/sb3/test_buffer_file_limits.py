"""What a replay buffer file may cost to resume from: its ``.npy`` headers are checked against
the run's buffer before any array is unpacked, and observations the env never gives (outside
its observation space) are refused while the resume is planned. The crafted files are real
``.npz`` zips, written byte by byte so that their headers say what a crafter wants."""

from __future__ import annotations

import io
import re
import shutil
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
from helpers import peak_growth, raw_zip, zeros_deflated

from agents.archives import ENTRY_MARGIN
from agents.sb3.buffer_io import (
    MAX_BUFFER_ENTRIES,
    load_buffer,
    new_buffer,
    restore_buffer,
    save_buffer,
)
from agents.sb3.config import TrainConfig
from agents.sb3.run import checkpoint_at, list_checkpoints

MiB = 1 << 20
GiB = 1 << 30
MAX_GROWTH = 64 * MiB  # a refusal costs the headers, a few KB; the crafted arrays are a GiB

SAC = {
    "algo": "sac",
    "n_envs": 4,
    "total_timesteps": 800,
    "sac.buffer_size": 1000,  # 250 rows of 4 cars
    "sac.learning_starts": 1000,  # no gradient step: the checkpoint is only collected data
    "sac.batch_size": 32,
    "policy.net_arch": [16],
    "policy.mirror": False,
    "progress_bar": False,
}
STEPS = 400  # the checkpoint's: 100 filled rows


# ---------------------------------------------------------------------------------------
# Crafting


def npy_member(name: str, array: np.ndarray) -> tuple[str, int, bytes, int, int]:
    data = io.BytesIO()
    np.save(data, array)
    blob = data.getvalue()
    return f"{name}.npy", zipfile.ZIP_STORED, blob, len(blob), zlib.crc32(blob)


def zeros_member(name: str, dtype: str, shape: tuple[int, ...]) -> tuple[str, int, bytes, int, int]:
    """``name``: an array of zeros of ``shape`` that the file holds in about a KB per MiB."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": dtype, "fortran_order": False, "shape": shape}
    )
    head = header.getvalue()
    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    stream = c.compress(head) + c.flush(zlib.Z_FULL_FLUSH) + zeros_deflated(size)
    return f"{name}.npy", zipfile.ZIP_DEFLATED, stream, len(head) + size, 0


# ---------------------------------------------------------------------------------------
# A SAC run's checkpoint, as training writes it


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory) -> tuple[Path, TrainConfig]:
    """A run folder whose one checkpoint (400 steps) has its model and replay buffer."""
    from agents.sb3.algorithms import algorithm_class, algorithm_kwargs
    from agents.sb3.model_io import save_model
    from agents.sb3.vec_env import SimpleCarVecEnv

    cfg = TrainConfig().override(SAC)
    env = SimpleCarVecEnv(cfg.n_envs, task=cfg.task, config=cfg.env_config())
    env.seed(0)
    model = algorithm_class(cfg.algo)(env=env, seed=0, **algorithm_kwargs(cfg))
    model.learn(STEPS)
    folder = tmp_path_factory.mktemp("sac") / "run"
    checkpoint = checkpoint_at(folder, STEPS)
    checkpoint.model.parent.mkdir(parents=True)
    save_model(model, checkpoint.model, cfg)
    save_buffer(model.replay_buffer, checkpoint.replay_buffer)
    return folder, cfg


@pytest.fixture
def run(sac_run, tmp_path) -> tuple[Path, TrainConfig, Path]:
    """A copy of the run to damage, and its checkpoint's buffer file."""
    folder, cfg = sac_run
    shutil.copytree(folder, tmp_path / "run")
    return tmp_path / "run", cfg, list_checkpoints(tmp_path / "run")[-1].replay_buffer


def members_of(path: Path) -> dict[str, tuple[str, int, bytes, int, int]]:
    with np.load(path, allow_pickle=False) as data:
        return {key: npy_member(key, data[key]) for key in data.files}


def plan(folder: Path, cfg: TrainConfig):
    from agents.sb3.resume import plan_resume

    return plan_resume(folder, cfg)


def test_the_runs_own_buffer_resumes(run):
    folder, cfg, _ = run
    resumed = plan(folder, cfg)
    assert resumed.timesteps == STEPS and resumed.notes == ()
    assert (resumed.buffer.pos, resumed.buffer.full) == (STEPS // cfg.n_envs, False)


# ---------------------------------------------------------------------------------------
# Headers first


@pytest.mark.parametrize(
    ("member", "refusal"),
    [
        (("observations", "<f4", (GiB // 128, 4, 8)),
         r"observations is float32 \(8388608, 4, 8\), expected float32 \(100, 4, 8\)"),
        (("junk", "|u1", (GiB,)), r"it holds \['actions', 'dones', 'junk', "),
    ],
    ids=["observations-1GiB", "extra-key-1GiB"],
)  # fmt: skip
def test_a_buffer_declaring_gigabytes_is_refused_from_its_headers(run, member, refusal):
    folder, cfg, path = run
    members = members_of(path)
    members[member[0]] = zeros_member(*member)
    path.write_bytes(raw_zip(list(members.values())))
    assert path.stat().st_size < 2 * MiB
    growth, result = peak_growth(lambda: plan(folder, cfg))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    message = str(result)
    assert "\n" not in message and f"replay buffer {path} does not fit this run" in message
    assert re.search(refusal, message), message


def test_load_buffer_checks_the_headers_against_the_buffer_before_reading(run):
    folder, cfg, path = run
    original = members_of(path)
    members = {**original, "rewards": zeros_member("rewards", "<f4", (GiB // 16, 4))}
    path.write_bytes(raw_zip(list(members.values())))
    growth, result = peak_growth(lambda: load_buffer(path, new_buffer(cfg)))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    assert "rewards is float32 (67108864, 4), expected float32 (100, 4)" in str(result)
    # Data of another size than its header declares, and a label that is not a short one.
    members = {**original, "class": zeros_member("class", "<U262144", ())}
    path.write_bytes(raw_zip(list(members.values())))
    with pytest.raises(ValueError, match=r"it is a None, the run uses ReplayBuffer"):
        load_buffer(path, new_buffer(cfg))
    name, method, data, size, crc = npy_member("pos", np.array(100))
    members = {**original, "pos": (name, method, data + bytes(8), size + 8,
                                   zlib.crc32(data + bytes(8)))}  # fmt: skip
    path.write_bytes(raw_zip(list(members.values())))
    with pytest.raises(ValueError, match=r"corrupt: .*'pos' holds 16 bytes of data, its header "):
        load_buffer(path)


# ---------------------------------------------------------------------------------------
# Entries: as many as the run's buffer has arrays, counted before a header is read


def junk_members(n: int) -> list[tuple[str, int, bytes, int, int]]:
    """``n`` entries named as arrays that are none: reading one header refuses the file."""
    return [(f"junk{i}.npy", zipfile.ZIP_STORED, b"not an array", 12, 0) for i in range(n)]


def test_a_buffer_of_more_entries_than_the_runs_buffer_has_is_refused_first(run):
    folder, cfg, path = run
    members = list(members_of(path).values())
    cap = len(members) + ENTRY_MARGIN  # ReplayBuffer: 6 arrays, format, class, pos, full
    assert len(members) == 10
    corrupt = rf"replay buffer is corrupt: {re.escape(str(path))}: "
    kind = rf"more than the {cap} a file of this run's ReplayBuffer may hold"
    for extra, declared, refusal in [
        (ENTRY_MARGIN + 1, None, rf"its central directory declares {cap + 1} entries in "
                                 rf"[\d,]+ bytes, {kind}"),
        (100, len(members), rf"{len(members) + 100} entries, {kind}"),  # an understated count
    ]:  # fmt: skip
        path.write_bytes(raw_zip(members + junk_members(extra), declared))
        with pytest.raises(ValueError) as refused:
            load_buffer(path, new_buffer(cfg))
        assert re.fullmatch(corrupt + refusal, str(refused.value)), str(refused.value)
        with pytest.raises(ValueError) as refused:
            plan(folder, cfg)  # a damaged buffer: nothing to fall back on
        assert "\n" not in str(refused.value)
        assert re.search(corrupt + refusal, str(refused.value)), str(refused.value)
    # Within the margin the extra keys are named, from their headers.
    members.append(npy_member("junk", np.zeros(3)))
    path.write_bytes(raw_zip(members))
    with pytest.raises(ValueError, match=r"does not fit this run: it holds \['actions', 'dones'"):
        load_buffer(path, new_buffer(cfg))
    # Without the buffer it is for, the cap is that of any buffer a config makes.
    path.write_bytes(raw_zip(members[:1] + junk_members(MAX_BUFFER_ENTRIES)))
    with pytest.raises(ValueError, match=rf"more than the {MAX_BUFFER_ENTRIES} a simplecar-"):
        load_buffer(path)


def test_a_central_directory_larger_than_its_count_is_refused_before_zipfile_parses_it(run):
    # 300,000 empty entries in a 29 MB file whose end record declares 10: zipfile would build
    # some 125 MB of records from it before anything could count them.
    folder, cfg, path = run
    members = list(members_of(path).values())
    path.write_bytes(raw_zip(members + junk_members(300_000), declared=len(members)))
    growth, result = peak_growth(lambda: load_buffer(path, new_buffer(cfg)))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    assert re.fullmatch(
        rf"replay buffer is corrupt: {re.escape(str(path))}: its central directory declares "
        r"10 entries in [\d,]+ bytes, more than the 18 a file of this run's ReplayBuffer may "
        r"hold",
        str(result),
    ), result


# ---------------------------------------------------------------------------------------
# Values the env never gives


@pytest.mark.parametrize(
    ("key", "value", "refusal"),
    [
        ("observations", 3e38, r"observations holds 3e\+38 \(row 5, entry \[3\]\), outside the "
                               r"observation space's \[-[\d.]+, [\d.]+\]"),
        ("next_observations", -3e38, r"next_observations holds -3e\+38 \(row 5, entry \[3\]\)"),
        ("observations", np.inf, r"observations holds non-finite values"),
        ("next_observations", np.nan, r"next_observations holds non-finite values"),
    ],
)  # fmt: skip
def test_observations_outside_the_space_are_refused_while_planning(run, key, value, refusal):
    folder, cfg, path = run
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays[key][5, 2, 3] = value
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ValueError) as refused:
        plan(folder, cfg)
    message = str(refused.value)
    assert "\n" not in message and "no usable checkpoint to resume from" in message
    assert f"replay buffer {path} does not fit this run" in message
    assert re.search(refusal, message), message


def test_a_dict_buffers_goals_outside_the_space_are_refused_naming_the_key(tmp_path):
    cfg = TrainConfig().override(
        {**SAC, "task": "SimpleCarGoal-v0", "her.enabled": False, "sac.buffer_size": 40}
    )
    buffer = new_buffer(cfg)
    space = buffer.observation_space
    space.seed(0)
    for _ in range(5):
        obs = {k: np.stack([s.sample() for _ in range(cfg.n_envs)]) for k, s in space.items()}
        actions = np.zeros((cfg.n_envs, 2), np.float32)
        zeros = np.zeros(cfg.n_envs)
        buffer.add(obs, obs, actions, zeros, zeros, [{}] * cfg.n_envs)
    path = tmp_path / "buffer.npz"
    save_buffer(buffer, path)
    restore_buffer(new_buffer(cfg), load_buffer(path, new_buffer(cfg)), path)  # its own: fits
    arrays = load_buffer(path)
    arrays["observations/desired_goal"][4, 1, 0] = 1e30
    with pytest.raises(ValueError) as refused:
        restore_buffer(new_buffer(cfg), arrays, path)
    message = str(refused.value)
    assert message.startswith(f"replay buffer {path} does not fit this run: ")
    assert "observations/desired_goal holds 1e+30 (row 4, entry [0]), outside" in message


def test_an_evaluations_file_declaring_gigabytes_is_refused_from_its_headers(tmp_path):
    """evaluations.npz goes through the bounded reader too (a resume reads it)."""
    from agents.sb3.run import EvalHistory

    path = tmp_path / "evaluations.npz"
    history = EvalHistory([1024, 2048], [[1.0, 2.0], [3.0, 4.0]], [[5, 6], [7, 8]],
                          [[True, False], [True, True]])  # fmt: skip
    history.save(path)
    assert EvalHistory.load(path) == history  # its own file reads back
    members = members_of(path)
    members["results"] = zeros_member("results", "<f8", (GiB // 8, 1))  # 1 GiB declared
    path.write_bytes(raw_zip(list(members.values())))
    assert path.stat().st_size < 2 * MiB
    growth, result = peak_growth(lambda: EvalHistory.load(path))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    assert str(result).startswith(f"evaluations file is too large: {path} ("), str(result)
