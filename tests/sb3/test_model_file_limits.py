"""What a model file may cost to load: its nested torch archives are held to the config's
network before torch inflates them, an entry inflates no further than its header says, and
a pickle in the parameters is refused in one line. The crafted files are real zips, written
byte by byte so that their headers say what a crafter wants."""

from __future__ import annotations

import io
import os
import re
import shutil
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
from helpers import peak_growth, raw_zip, zeros_deflated

from agents import cli
from agents.sb3.inference import PPOPolicy
from agents.sb3.model_io import build_policy, load_manifest, parameter_budget, record_budget

ROOT = Path(__file__).resolve().parents[2]
PRETRAINED = ROOT / "agents" / "pretrained"
MiB = 1 << 20
GiB = 1 << 30
# Refusing a crafted file, or loading one whose header is honest, costs about a MiB; what the
# files below would unpack to is 1 to 3 GiB.
MAX_GROWTH = 64 * MiB


def deflated(data: bytes) -> bytes:
    """``data`` as a raw deflate stream that has not ended yet (a full flush, no final block)."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    return c.compress(data) + c.flush(zlib.Z_FULL_FLUSH)


def stored(name: str, data: bytes) -> tuple[str, int, bytes, int, int]:
    return name, zipfile.ZIP_STORED, data, len(data), zlib.crc32(data)


def entries_of(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def model_folder(tmp_path: Path, model: bytes) -> Path:
    """The shipped PPO model's folder with ``model`` as its ``model.zip``."""
    folder = tmp_path / "model"
    folder.mkdir()
    for name in ("config.yaml", "command.txt"):
        shutil.copy(PRETRAINED / name, folder / name)
    (folder / "model.zip").write_bytes(model)
    return folder


@pytest.fixture(scope="module")
def shipped() -> dict[str, bytes]:
    """The shipped PPO model's entries, loaded once first: torch and SB3 are imported before
    any peak is measured."""
    PPOPolicy.load(PRETRAINED)
    return entries_of(PRETRAINED / "model.zip")


def nested_records(blob: bytes) -> list[tuple[str, bytes]]:
    with zipfile.ZipFile(io.BytesIO(blob)) as nested:
        return [(info.filename, nested.read(info)) for info in nested.infolist()]


def outer_zip(entries: dict[str, bytes], policy: tuple[str, int, bytes, int, int]) -> bytes:
    """The shipped model's entries, stored, with ``policy`` as its ``policy.pth``."""
    return raw_zip([policy if n == "policy.pth" else stored(n, c) for n, c in entries.items()])


# ---------------------------------------------------------------------------------------
# A torch archive inside an entry: its records' sizes, from their headers


@pytest.mark.parametrize(
    ("record_size", "refusal"),
    [
        (GiB, r"record 'archive/data/6' unpacks to 1,073,741,824 bytes"),  # 1.1 MB file
        (3 * GiB, r"the entry unpacks to 3,\d{3},\d{3} bytes"),  # its nested archive, 3 MB
    ],
    ids=["record-1GiB", "entry-3GiB"],
)
def test_a_nested_record_that_unpacks_to_gigabytes_is_refused_from_its_header(
    tmp_path, shipped, record_size, refusal
):
    # policy.pth's 16 KB weight record as a deflated stream of zeros, its header honest.
    records = [
        (name, zipfile.ZIP_DEFLATED, zeros_deflated(record_size), record_size, 0)
        if name.endswith("/data/6")
        else stored(name, data)
        for name, data in nested_records(shipped["policy.pth"])
    ]
    nested = raw_zip(records)
    policy = ("policy.pth", zipfile.ZIP_DEFLATED, zlib.compress(nested, 9)[2:-4], len(nested),
              zlib.crc32(nested))  # fmt: skip
    folder = model_folder(tmp_path, outer_zip(shipped, policy))
    assert (folder / "model.zip").stat().st_size < 4 * MiB
    growth, result = peak_growth(lambda: PPOPolicy.load(folder))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    message = str(result)
    assert "\n" not in message and str(folder / "model.zip") in message and "policy.pth" in message
    assert re.search(refusal, message), message
    assert "the parameters of the config's network can take" in message


def test_records_that_together_exceed_the_network_are_refused(tmp_path, shipped):
    # Each record alone within what the network may take, all of them not.
    budget = parameter_budget(build_policy(load_manifest(PRETRAINED / "model.zip").config))
    each = (budget // 3 // MiB + 1) * MiB
    records = [stored(n, d) for n, d in nested_records(shipped["policy.pth"])]
    records += [(f"archive/extra/{i}", zipfile.ZIP_DEFLATED, zeros_deflated(each), each, 0)
                for i in range(3)]  # fmt: skip
    folder = model_folder(tmp_path, outer_zip(shipped, stored("policy.pth", raw_zip(records))))
    with pytest.raises(ValueError, match=r"policy\.pth: its 25 records unpack to [\d,]+ bytes"):
        PPOPolicy.load(folder)


# ---------------------------------------------------------------------------------------
# A torch archive inside an entry: its record count, from the network the manifest describes


def with_records(tmp_path: Path, shipped, extra: list, declared: int | None = None) -> Path:
    """The shipped model's folder with ``extra`` records added to its ``policy.pth``, whose
    end record declares ``declared`` records (by default the true count)."""
    records = [stored(n, d) for n, d in nested_records(shipped["policy.pth"])] + extra
    tmp_path.mkdir()
    return model_folder(
        tmp_path, outer_zip(shipped, stored("policy.pth", raw_zip(records, declared)))
    )


def test_a_torch_archive_holds_no_more_records_than_its_network_has_tensors_for(tmp_path, shipped):
    cap = record_budget(build_policy(load_manifest(PRETRAINED / "model.zip").config))
    base = len(nested_records(shipped["policy.pth"]))
    assert cap == 4 * 18 + 16 and base < cap // 2  # 18 tensors; torch wrote 22 records
    # At the cap it loads, the same weights: torch reads only the records its pickle names.
    empty = [stored(f"archive/extra/{i}", b"") for i in range(cap - base)]
    ours = PPOPolicy.load(with_records(tmp_path / "at-cap", shipped, empty)).policy.state_dict()
    theirs = PPOPolicy.load(PRETRAINED).policy.state_dict()
    assert all(np.array_equal(v.numpy(), theirs[k].numpy()) for k, v in ours.items())
    # Past it, refused before a record is read: these would fail to inflate.
    junk = [(f"archive/extra/{i}", zipfile.ZIP_DEFLATED, b"\xff", 1, 0) for i in range(5000)]
    kind = rf"more than the {cap} a torch archive of the config's network may hold"
    for name, extra, declared, refusal in [
        ("one-over", junk[: cap - base + 1], None,
         rf"its central directory declares {cap + 1} records in [\d,]+ bytes, {kind}"),
        # zipfile reads the directory whatever its end record says: counted after parsing
        ("understated", junk[:200], base, rf"{base + 200} records, {kind}"),
        # and a directory too large for the count it declares is refused before parsing
        ("thousands", junk, base,
         rf"its central directory declares {base} records in 320,\d{{3}} bytes, {kind}"),
    ]:  # fmt: skip
        folder = with_records(tmp_path / name, shipped, extra, declared)
        with pytest.raises(ValueError) as refused:
            PPOPolicy.load(folder)
        message = str(refused.value)
        assert "\n" not in message, message
        assert message.startswith(f"PPO model file could not be read: {folder / 'model.zip'}: ")
        assert re.search(rf"model\.zip: policy\.pth: {refusal}$", message), (name, message)


def test_an_entry_inflates_no_further_than_its_header_says(tmp_path, shipped):
    # policy.pth's header gives its true size and CRC, its stream goes on for a GiB of zeros:
    # what the header describes is the file, and reading it costs no more than that.
    nested = shipped["policy.pth"]
    stream = deflated(nested) + zeros_deflated(GiB)
    policy = ("policy.pth", zipfile.ZIP_DEFLATED, stream, len(nested), zlib.crc32(nested))
    folder = model_folder(tmp_path, outer_zip(shipped, policy))
    growth, result = peak_growth(lambda: PPOPolicy.load(folder))
    assert isinstance(result, PPOPolicy), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB to read a {len(nested):,}-byte entry"
    obs = np.random.default_rng(0).normal(0, 50, (64, 8)).astype(np.float32)
    assert np.array_equal(result.predict(obs)[0], PPOPolicy.load(PRETRAINED).predict(obs)[0])


def test_honestly_deflated_records_still_load_the_same_weights(tmp_path, shipped):
    entries = dict(shipped)
    for name in ("policy.pth", "policy.optimizer.pth"):
        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as nested:
            for record, data in nested_records(shipped[name]):
                nested.writestr(record, data)
        entries[name] = out.getvalue()
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    folder = model_folder(tmp_path, out.getvalue())
    ours, theirs = PPOPolicy.load(folder).policy.state_dict(), PPOPolicy.load(PRETRAINED).policy
    assert all(np.array_equal(v.numpy(), theirs.state_dict()[k].numpy()) for k, v in ours.items())


def test_every_shipped_model_fits_well_inside_its_networks_budget():
    for path in sorted(PRETRAINED.rglob("model.zip")):
        network = build_policy(load_manifest(path).config)
        unpacked, records = 0, 0
        with zipfile.ZipFile(path) as archive:
            for name in archive.namelist():
                if name.endswith(".pth"):
                    with zipfile.ZipFile(io.BytesIO(archive.read(name))) as nested:
                        unpacked += sum(info.file_size for info in nested.infolist())
                        records = max(records, len(nested.infolist()))
        assert 1.5 * unpacked < parameter_budget(network), path
        assert 1.5 * records < record_budget(network), (path, records)
        PPOPolicy.load(path.parent)


# ---------------------------------------------------------------------------------------
# A pickle in the parameters: one line, no torch warning first


class Payload:
    """Pickled, it creates ``marker`` when unpickled: proof that loading ran code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def test_a_pickle_in_the_parameters_is_refused_in_one_line_without_torchs_warning(
    tmp_path, shipped, capsys
):
    import torch

    marker = tmp_path / "pwned"
    blob = io.BytesIO()
    # Protocol 4: torch warns that it did not expect it, then refuses the payload.
    torch.save({"weight": Payload(marker)}, blob, pickle_protocol=4)
    entries = {**shipped, "policy.pth": blob.getvalue()}
    folder = model_folder(tmp_path, raw_zip([stored(n, c) for n, c in entries.items()]))
    out = tmp_path / "out"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = cli.main(["compare", "--policy", f"ppo:{folder}", "--episodes", "1", "--out",
                         str(out), "--no-plots", "--no-gif"])  # fmt: skip
    assert code == 2
    assert [str(w.message) for w in caught] == []
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("simplecar compare: error: PPO model file could not be read: ")
    assert "model.zip: policy.pth: it holds more than weights" in err[0]
    assert "posix.mkdir" in err[0] or "Unsupported" in err[0]
    assert not marker.exists()


# ---------------------------------------------------------------------------------------
# Normalisation statistics: the .npy headers first


def npy_bytes(array: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


def test_statistics_declaring_a_gigabyte_are_refused_from_their_headers(tmp_path, shipped):
    from agents.sb3.stats_io import STATS_FORMAT, load_stats

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (GiB // 8,)}
    )
    head = header.getvalue()
    path = tmp_path / "vecnormalize.npz"
    path.write_bytes(raw_zip([
        stored("format.npy", npy_bytes(np.array(STATS_FORMAT))),
        ("obs_mean.npy", zipfile.ZIP_DEFLATED, deflated(head) + zeros_deflated(GiB),
         len(head) + GiB, 0),
    ]))  # fmt: skip
    assert path.stat().st_size < 2 * MiB  # far under the file's cap
    growth, result = peak_growth(lambda: load_stats(path))
    assert isinstance(result, ValueError), result
    assert growth < MAX_GROWTH, f"{growth / MiB:.0f} MiB before the refusal"
    too_large = rf"normalisation statistics file is too large: {re.escape(str(path))} "
    assert re.fullmatch(too_large + r"\(1,073,7\d\d,\d{3} bytes unpacked\)", str(result)), result


def test_statistics_of_more_entries_than_their_format_has_are_refused_before_a_header(tmp_path):
    from agents.sb3.stats_io import STATS_FORMAT, load_stats

    path = tmp_path / "vecnormalize.npz"
    junk = [(f"junk{i}.npy", zipfile.ZIP_STORED, b"not an array", 12, 0) for i in range(30)]
    members = [stored("format.npy", npy_bytes(np.array(STATS_FORMAT))), *junk]
    corrupt = rf"normalisation statistics are corrupt: {re.escape(str(path))}: "
    kind = rf"more than the 22 a {STATS_FORMAT} file may hold"
    for declared, refusal in [
        (None, rf"its central directory declares 31 entries in [\d,]+ bytes, {kind}"),
        (14, rf"31 entries, {kind}"),  # the end record understates them: counted after parsing
    ]:
        path.write_bytes(raw_zip(members, declared))
        with pytest.raises(ValueError) as refused:
            load_stats(path)
        assert re.fullmatch(corrupt + refusal, str(refused.value)), str(refused.value)


def test_a_damaged_policy_entry_is_named_as_zipfile_words_it(tmp_path):
    """A flipped byte in the outer entry is that entry's damage (a CRC or zlib error), not
    a claim about the torch archive inside it."""
    import zipfile

    from agents.sb3.inference import PPOPolicy

    folder = tmp_path / "m"
    folder.mkdir()
    source = Path(__file__).resolve().parents[2] / "agents" / "pretrained" / "arrive"
    for item in source.iterdir():
        if item.is_file():
            (folder / item.name).write_bytes(item.read_bytes())
    path = folder / "model.zip"
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo("policy.pth")
    data = bytearray(path.read_bytes())
    # the local header: 30 bytes, then the name and the extra field, then the data
    name_len = int.from_bytes(data[info.header_offset + 26 : info.header_offset + 28], "little")
    extra_len = int.from_bytes(data[info.header_offset + 28 : info.header_offset + 30], "little")
    start = info.header_offset + 30 + name_len + extra_len
    data[start + info.compress_size // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError) as refused:
        PPOPolicy.load(folder)
    message = str(refused.value)
    assert "policy.pth" in message and "not a torch archive" not in message, message
    assert "CRC" in message or "decompress" in message, message
