"""Model files as data: nothing read from a file ever runs.

An SB3 model archive pickles (cloudpickle) its spaces, policy class, schedules and kwargs into
its ``data`` entry, so ``PPO.load`` of a crafted file runs the crafter's code, and
``VecNormalize`` statistics are a plain pickle. This module never unpickles either:

- a model we save is SB3's own archive (so SB3 and rl-zoo tools still read it) plus a
  ``simplecar.json`` manifest: the format, the policy class by name and the run's whole
  :class:`~agents.sb3.config.TrainConfig`;
- loading reads that manifest as JSON, validates the config, takes the policy class from an
  allowlist of the project's own classes (:data:`POLICY_CLASSES`), rebuilds the spaces from
  the env config and the network from the config, and reads the parameters with
  ``torch.load(weights_only=True)`` entry by entry, never touching ``data`` (torch >= 2.10:
  older weights-only unpicklers had code-execution and memory-corruption flaws,
  CVE-2025-32434 and CVE-2026-24747);
- what the file says of its own sizes is checked before anything is unpacked: the zip
  entries, the records of the torch archive each ``.pth`` entry is (torch inflates those
  itself, so a small file could otherwise unpack to gigabytes) against what the config's
  network can hold, in bytes (:func:`parameter_budget`) and in records
  (:func:`record_budget`), each through the one bounded zip reader
  (:func:`agents.archives.open_zip`);
- normalisation statistics are an ``.npz`` of plain arrays (:mod:`agents.sb3.stats_io`).

A file without a manifest (an SB3 or rl-zoo model, or one saved before simplecar 0.2) or a
pickled ``vecnormalize.pkl`` is refused with :class:`UntrustedFileError`, unless the caller
passes ``trust_pickle=True`` (the CLI's ``--trust-pickle``) for files it made itself.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import warnings
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.archives import open_zip, read_entry
from agents.atomic import atomic_open
from agents.compat import current_path
from agents.sb3.algorithms import POLICY_CLASSES, policy_class_name
from agents.sb3.config import MAX_MODEL_BYTES, TrainConfig
from simplecar_env.validate import echo

__all__ = [
    "MANIFEST",
    "MODEL_FORMAT",
    "Manifest",
    "UntrustedFileError",
    "archive_timesteps",
    "build_policy",
    "fit_parameters",
    "load_manifest",
    "load_parameters",
    "load_policy",
    "parameter_budget",
    "record_budget",
    "save_model",
    "untrusted",
]

MANIFEST = "simplecar.json"  # the archive entry that makes a model file data
MODEL_FORMAT = "simplecar-model/1"
MAX_MANIFEST_BYTES = 1 << 20  # a manifest is a config, a few KB: refuse anything huge
# Unpacked; a config whose model would be larger is refused (TrainConfig.model_bytes).
MAX_ARCHIVE_BYTES = MAX_MODEL_BYTES
MAX_ENTRIES = 64
# What each algorithm saves and set_parameters takes (SAC/TQC also save their entropy
# coefficient as the tensor dict "pytorch_variables"; SB3's loader restores it by hand).
PARAMETER_ENTRIES = {
    "ppo": ("policy", "policy.optimizer"),
    "sac": ("policy", "actor.optimizer", "critic.optimizer", "ent_coef_optimizer"),
    "tqc": ("policy", "actor.optimizer", "critic.optimizer", "ent_coef_optimizer"),
}
VARIABLES_ENTRY = "pytorch_variables"
# The records of one torch archive of a file without a manifest (an old one, under
# trust_pickle): the largest network a config allows has a few hundred (record_budget).
MAX_RECORDS = 4096
TRUST_FLAG = "--trust-pickle"


class UntrustedFileError(ValueError):
    """A file that only pickle can read: loading it would run code stored in it."""


def untrusted(path: Path, what: str) -> UntrustedFileError:
    return UntrustedFileError(
        f"{path}: {what}; loading it would unpickle it, which runs any code stored in the "
        f"file. If you made this file yourself, pass {TRUST_FLAG} to load it anyway "
        "(see the docs' Security page, docs/security.md)"
    )


# ---------------------------------------------------------------------------------------
# Models


def save_model(model: Any, path: str | os.PathLike[str], config: TrainConfig) -> None:
    """``model.save`` to ``path`` with the manifest that lets it load as data, atomically."""
    buffer = io.BytesIO()
    model.save(buffer)
    manifest = {
        "format": MODEL_FORMAT,
        "algo": config.algo.upper(),
        "policy": policy_class_name(config),
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(getattr(model, "_n_updates", 0)),  # SAC/TQC resume it
        "config": config.resolved().to_dict(),
    }
    with zipfile.ZipFile(buffer, "a") as archive:
        archive.writestr(MANIFEST, json.dumps(manifest, indent=1))
    with atomic_open(path) as fh:
        fh.write(buffer.getvalue())


@dataclass(frozen=True)
class Manifest:
    """What a model file says about itself, checked."""

    path: Path
    policy: str  # one of POLICY_CLASSES
    num_timesteps: int
    config: TrainConfig
    n_updates: int = 0  # gradient steps so far (0 in files written before it was recorded)


@contextmanager
def _open_archive(path: Path) -> Iterator[zipfile.ZipFile]:
    """``path`` as a zip archive whose entries are few and small enough to read in full."""
    if not path.is_file():
        raise FileNotFoundError(f"PPO model not found: {path}")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"PPO model file is corrupt (not a zip archive): {path}")

    def refuse(why: str) -> ValueError:
        return ValueError(f"{path}: {why}")

    with open_zip(path, MAX_ENTRIES, refuse, kind="a model of this project") as archive:
        entries = archive.infolist()
        total = sum(info.file_size for info in entries)
        if total > MAX_ARCHIVE_BYTES:
            raise ValueError(
                f"{path}: {len(entries)} entries, {total:,} bytes unpacked: not a model of "
                f"this project (at most {MAX_ENTRIES} entries and {MAX_ARCHIVE_BYTES:,} bytes)"
            )
        yield archive


def _read_entry(archive: zipfile.ZipFile, name: str) -> bytes:
    """Entry ``name``, inflating no more than the size its header gives (:func:`read_entry`)."""
    return read_entry(archive, archive.getinfo(name))


def _corrupt(path: Path, exc: BaseException) -> ValueError:
    return ValueError(f"PPO model file is corrupt: {path}: {type(exc).__name__}: {echo(exc)}")


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """The checked manifest of the model archive ``path``.

    ``FileNotFoundError`` if it is missing, ``ValueError`` naming the file if it is not a
    model archive or its manifest is damaged or incomplete, :class:`UntrustedFileError` if it
    has none.
    """
    from agents.sb3.run import missing_keys

    path = Path(path)
    with _open_archive(path) as archive:
        if MANIFEST not in archive.namelist():
            raise untrusted(path, f"this model archive has no {MANIFEST} manifest")
        if archive.getinfo(MANIFEST).file_size > MAX_MANIFEST_BYTES:
            raise ValueError(f"{path}: {MANIFEST} is too large to be a manifest")
        try:
            data = json.loads(_read_entry(archive, MANIFEST).decode("utf-8"))
        except Exception as exc:  # zlib, encryption, deep nesting, bad UTF-8 or JSON alike
            raise _corrupt(path, exc) from None
    if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
        raise ValueError(f"{path}: {MANIFEST} is not a {MODEL_FORMAT} manifest")
    policy, steps, algo = data.get("policy"), data.get("num_timesteps"), data.get("algo", "PPO")
    if isinstance(policy, str):  # a file of 0.3 names agents.ppo.networks.*: the same classes
        policy = current_path(policy)
    if policy not in POLICY_CLASSES:
        raise ValueError(f"{path}: policy {echo(policy)} is not one of {list(POLICY_CLASSES)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ValueError(f"{path}: num_timesteps must be an int >= 0, got {echo(steps)}")
    updates = data.get("n_updates", 0)
    if isinstance(updates, bool) or not isinstance(updates, int) or updates < 0:
        raise ValueError(f"{path}: n_updates must be an int >= 0, got {echo(updates)}")
    # As strict as a run folder's config.yaml: every key, the env spelled out (never a path).
    missing = missing_keys(TrainConfig, data.get("config"))
    if missing:
        raise ValueError(f"{path}: the manifest's config is incomplete, missing {missing[:8]}")
    try:
        config = TrainConfig.from_dict(data["config"])
    except (ValueError, FileNotFoundError) as exc:
        raise ValueError(f"{path}: the manifest's config: {exc}") from None
    if policy_class_name(config) != policy:
        raise ValueError(f"{path}: policy {policy} does not match its config")
    if algo != config.algo.upper():
        raise ValueError(f"{path}: algo {echo(algo)} does not match its config's {config.algo}")
    return Manifest(path, policy, steps, config, updates)


def archive_timesteps(path: str | os.PathLike[str]) -> int:
    """The timestep count an SB3 archive records in the plain JSON of its ``data`` entry.

    For old-format files: the number is read as JSON, none of the entry's pickles are.
    """
    path = Path(path)
    with _open_archive(path) as archive:
        try:
            steps = json.loads(_read_entry(archive, "data").decode("utf-8")).get("num_timesteps")
        except Exception as exc:
            raise _corrupt(path, exc) from None
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ValueError(f"{path}: no timestep count in its data")
    return steps


def parameter_budget(policy: Any) -> int:
    """What the ``.pth`` entries of a model of ``policy``'s network unpack to at most, all
    together [bytes].

    They hold its weights once (``policy.pth``) and Adam's two moments of the trained ones (the
    optimisers'): three times the weights, plus pickles, step counts and torch's small records
    of a few hundred bytes per tensor. Twice that, 4 KiB per tensor and 1 MiB leave room for
    any file this project writes, far below what a crafted record could inflate to.
    """
    state = policy.state_dict()
    weights = sum(t.numel() * t.element_size() for t in state.values())
    return 2 * 3 * weights + 4096 * len(state) + (1 << 20)


def record_budget(policy: Any) -> int:
    """How many records each torch archive (``.pth`` entry) of a model of ``policy``'s
    network holds at most.

    One per tensor of ``policy.pth``, and of an optimiser's at most three per trained tensor
    (Adam's step and two moments), plus torch's five or so fixed records (``data.pkl``,
    ``version``, ``byteorder``...): four per tensor of the network and 16 leave room for any
    file this project writes, and refuse a crafted archive of thousands of empty records
    before one of them is read.
    """
    return 4 * len(policy.state_dict()) + 16


def load_parameters(
    path: str | os.PathLike[str],
    device: str = "cpu",
    algo: str = "ppo",
    *,
    budget: int | None = None,
    records: int | None = None,
) -> dict[str, Any]:
    """The state dicts of the archive (``policy`` and the optimisers'), as weights only.

    For ``algo`` sac/tqc also ``pytorch_variables``, the entropy coefficient's tensor. Each
    ``.pth`` entry goes through ``torch.load(weights_only=True)``, whose unpickler builds
    tensors and plain containers and refuses everything else; the pickled ``data`` entry is
    never read. ``budget``: what those entries may unpack to, together [bytes]
    (:func:`parameter_budget` of the network they are for); ``records``: how many records each
    may hold (:func:`record_budget`). By default those of the network its manifest describes,
    or for a file without one the archive's caps.
    """
    import torch

    path = Path(path)
    if budget is None or records is None:
        try:
            network = build_policy(load_manifest(path).config)
        except UntrustedFileError:  # an old-format file, loaded under trust_pickle
            budget = MAX_ARCHIVE_BYTES if budget is None else budget
            records = MAX_RECORDS if records is None else records
        else:
            budget = parameter_budget(network) if budget is None else budget
            records = record_budget(network) if records is None else records
    params: dict[str, Any] = {}
    wanted = PARAMETER_ENTRIES[algo] + ((VARIABLES_ENTRY,) if algo != "ppo" else ())
    left = budget
    with _open_archive(path) as archive:
        for name in archive.namelist():
            stem, suffix = os.path.splitext(name)
            if suffix != ".pth" or stem not in wanted:
                continue
            blob = _torch_archive(path, archive, name, left, records)
            left -= blob.unpacked
            params[stem] = _load_weights(path, name, blob.data, device)
    if not isinstance(params.get("policy"), dict):
        raise ValueError(f"PPO model file has no policy parameters: {path}")
    variables = params.get(VARIABLES_ENTRY, {})
    if not isinstance(variables, dict) or not all(
        isinstance(v, torch.Tensor) and v.is_floating_point() and bool(torch.isfinite(v).all())
        for v in variables.values()
    ):
        raise ValueError(f"{path}: {VARIABLES_ENTRY} must hold finite tensors")
    return params


@dataclass(frozen=True)
class _TorchArchive:
    data: io.BytesIO  # the records, stored: nothing left for torch to inflate
    unpacked: int  # their size [bytes]


def _torch_archive(
    path: Path, archive: zipfile.ZipFile, name: str, budget: int, records: int
) -> _TorchArchive:
    """Entry ``name``, a torch archive, with every record checked and unpacked here.

    A ``.pth`` is itself a zip whose records torch inflates, each to the size its header gives,
    so the outer archive's sizes say nothing of them. Its records are held to ``records``
    (:func:`open_zip`, before a header is read), and the headers' sizes are summed and held to
    ``budget`` before a byte is inflated; then each record is inflated by a read bounded by
    its header (a stream longer than its header is cut there) and written into a new archive,
    stored: torch reads only what was checked here, never its own reading of the headers.
    """

    def refuse(why: str) -> ValueError:
        return ValueError(f"PPO model file could not be read: {path}: {name}: {why}")

    def over(what: str, size: int) -> ValueError:
        return refuse(
            f"{what} to {size:,} bytes, more than the {budget:,} bytes left of what "
            "the parameters of the config's network can take"
        )

    def broken(exc: Exception) -> ValueError:
        if isinstance(exc, zipfile.BadZipFile):
            return refuse("not a torch archive (torch.save writes a zip)")
        return refuse(f"{type(exc).__name__}: {echo(exc)}")

    size = archive.getinfo(name).file_size
    if size > budget:
        raise over("the entry unpacks", size)
    try:
        blob = _read_entry(archive, name)
    except Exception as exc:  # zlib, CRC, encryption, truncation of the outer entry: it, as
        raise refuse(f"{type(exc).__name__}: {echo(exc)}") from None  # zipfile words it
    kind = "a torch archive of the config's network"
    with open_zip(io.BytesIO(blob), records, refuse, entry="record", entries="records",
                  kind=kind, broken=broken) as nested:  # fmt: skip
        infos = nested.infolist()
        names = [info.filename for info in infos]
        if len(set(names)) != len(names):  # torch would read one, this check maybe another
            raise refuse("a record name appears twice")
        for info in infos:
            if info.file_size > budget:
                raise over(f"record {echo(info.filename)} unpacks", info.file_size)
        unpacked = sum(info.file_size for info in infos)
        if unpacked > budget:
            raise over(f"its {len(infos)} records unpack", unpacked)
        out = io.BytesIO()
        try:
            with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED) as clean:
                for info in infos:
                    data = read_entry(nested, info)
                    if len(data) != info.file_size:
                        raise EOFError(f"record {info.filename} is cut short")
                    clean.writestr(info.filename, data)
        except Exception as exc:  # zlib, CRC, encryption, a record cut short
            raise refuse(f"{type(exc).__name__}: {echo(exc)}") from None
    out.seek(0)
    return _TorchArchive(out, unpacked)


def _load_weights(path: Path, name: str, data: io.BytesIO, device: str) -> Any:
    """``torch.load(weights_only=True)`` of entry ``name``; a one-line ``ValueError`` if torch
    refuses it.

    Torch warns before it refuses some pickles (a protocol it does not expect): the refusal
    is the message, so its warnings are not shown, and of its long refusal only the lines
    that say what it found are kept.
    """
    import torch

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return torch.load(data, map_location=device, weights_only=True)
    except pickle.UnpicklingError as exc:  # a pickle that is not plain weights
        said = [line.strip() for line in str(exc).splitlines()]
        said = [
            line.split("WeightsUnpickler error:")[-1].strip()
            for line in said
            if not line.startswith(("Weights only load failed", "Check the documentation"))
        ]
        detail = " ".join(line for line in said if line) or str(exc)
        raise ValueError(
            f"PPO model file could not be read: {path}: {name}: it holds more than weights, "
            f"torch's weights-only loader refused it: {echo(detail)}"
        ) from None
    except Exception as exc:  # records that do not match their tensors, a damaged pickle
        raise ValueError(f"PPO model file could not be read: {path}: {name}: {echo(exc)}") from None


def build_policy(config: TrainConfig, device: str = "cpu") -> Any:
    """A fresh SB3 policy for ``config``: spaces from its env, network from its policy.

    PPO's actor-critic, or SAC's/TQC's actor and critics (with their target critic).
    """
    from agents.sb3.algorithms import algorithm_kwargs
    from agents.sb3.networks import policy_class

    observation_space, action_space = config.task_spec.spaces(config.env_config())
    kwargs = algorithm_kwargs(config)
    policy = policy_class(policy_class_name(config))(
        observation_space, action_space, lambda _: 0.0, **kwargs["policy_kwargs"]
    )
    return policy.to(device)


def fit_parameters(policy: Any, params: dict[str, Any], path: Path) -> None:
    """Load ``params["policy"]`` into ``policy``; ``ValueError`` if they do not fit or are bad."""
    import torch

    state = params["policy"]
    bad = [k for k, v in state.items() if not isinstance(v, torch.Tensor)]
    bad += [k for k, v in state.items() if isinstance(v, torch.Tensor) and v.is_floating_point()
            and not bool(torch.isfinite(v).all())]  # fmt: skip
    if bad:
        raise ValueError(f"{path}: parameters {bad[:5]} are not finite tensors")
    try:
        policy.load_state_dict(state)
    except Exception as exc:  # names or shapes that do not fit the config's network
        raise ValueError(
            f"{path}: parameters do not fit the config's network: {echo(exc)}"
        ) from None


def load_policy(path: str | os.PathLike[str], device: str = "cpu") -> tuple[Any, Manifest]:
    """The trained policy network of model file ``path`` and its manifest, as data only."""
    manifest = load_manifest(path)
    policy = build_policy(manifest.config, device)
    budget, records = parameter_budget(policy), record_budget(policy)
    params = load_parameters(path, device, manifest.config.algo, budget=budget, records=records)
    fit_parameters(policy, params, Path(path))
    policy.set_training_mode(False)
    return policy, manifest
