"""What a replay buffer file may cost to resume from: its ``.npy`` headers are checked against
the run's buffer before any array is unpacked, and observations the env never gives (outside
its observation space) are refused while the resume is planned. The crafted files are real
``.npz`` zips, written byte by byte so that their headers say what a crafter wants."""

from __future__ import annotations

import io
import re
import resource
import shutil
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

from agents.ppo.buffer_io import load_buffer, new_buffer, restore_buffer, save_buffer
from agents.ppo.config import TrainConfig
from agents.ppo.run import checkpoint_at, list_checkpoints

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


def zeros_deflated(size: int) -> bytes:
    """A raw deflate stream of ``size`` zero bytes (whole MiB), built in a few KB of work: a
    full flush resets the compressor, so one MiB's block may be repeated."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = c.compress(bytes(MiB)) + c.flush(zlib.Z_FULL_FLUSH)
    return block * (size // MiB) + zlib.compressobj(9, zlib.DEFLATED, -15).flush()


def raw_zip(entries: list[tuple[str, int, bytes, int, int]]) -> bytes:
    """A zip of ``(name, method, data as written, size given, crc given)``."""
    local, central, end = (struct.Struct(f) for f in ("<4s5H3L2H", "<4s6H3L5H2L", "<4s4H2LH"))
    out, directory = bytearray(), bytearray()
    for name, method, data, size, crc in entries:
        encoded, offset = name.encode(), len(out)
        sizes = (crc, len(data), size, len(encoded))
        out += local.pack(b"PK\x03\x04", 20, 0, method, 0, 0x21, *sizes, 0) + encoded + data
        directory += central.pack(b"PK\x01\x02", 20, 20, 0, method, 0, 0x21, *sizes,
                                  0, 0, 0, 0, 0, offset) + encoded  # fmt: skip
    n = len(entries)
    return bytes(out + directory + end.pack(b"PK\x05\x06", 0, 0, n, n, len(directory), len(out), 0))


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


def peak_growth(action) -> tuple[int, object]:
    """How far the resident memory's peak rises while ``action()`` runs [bytes], and what it
    returned or raised. Linux resets the peak (VmHWM) on request; elsewhere the process's
    peak so far is the baseline, which only hides growth below it."""

    def status(field: str) -> int | None:
        try:
            found = re.search(rf"{field}:\s+(\d+) kB", Path("/proc/self/status").read_text())
        except OSError:
            return None
        return int(found[1]) * 1024 if found else None

    def peak() -> int:
        return status("VmHWM") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    try:
        Path("/proc/self/clear_refs").write_text("5")  # the peak is now what is resident
    except OSError:
        pass
    before = status("VmRSS") or peak()
    try:
        result: object = action()
    except Exception as exc:  # noqa: BLE001 - the caller asserts what it was
        result = exc
    return peak() - before, result


# ---------------------------------------------------------------------------------------
# A SAC run's checkpoint, as training writes it


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory) -> tuple[Path, TrainConfig]:
    """A run folder whose one checkpoint (400 steps) has its model and replay buffer."""
    from agents.ppo.model_io import save_model
    from agents.ppo.train import algorithm_class, algorithm_kwargs
    from agents.ppo.vec_env import SimpleCarVecEnv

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
    from agents.ppo.resume import plan_resume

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
