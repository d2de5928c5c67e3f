"""Checkpoints: one self-contained file per model, loaded with ``weights_only=True``.

A checkpoint is a dict of plain data and tensors (nothing a stranger's file could use to
run code)::

    format: "rawsight-checkpoint", version: 1, rawsight: "0.1.0"
    model_config: ModelConfig.to_dict()      # kind, backbone, representation, knobs ...
    camera_stats: CameraStats.to_dict() | None
    state_dict: the model's weights (the camera statistics also sit in its buffers)
    train_config: the resolved training config, or None
    epoch: epochs completed; iteration: optimiser steps taken
    history: per-epoch records (losses, lr, validation mAP), best: the best record
    optimizer, scheduler, rng: for ``--resume`` (absent in weights-only files)

Files are written to a temporary name and renamed (``os.replace``), so a killed run never
leaves a half-written checkpoint, and a full disk keeps the previous file as it was: the
write fails with one sentence (:class:`~rawsight_format.diskspace.DiskFullError`) saying so. A file that is not a readable checkpoint is an
:class:`~detector.errors.InputError` naming it.
"""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

from rawsight_format.atomic import atomic_path
from rawsight_format.version import rawsight_version

from .errors import InputError

FORMAT = "rawsight-checkpoint"
VERSION = 1
REQUIRED = ("format", "version", "model_config", "state_dict")


def rng_state(numpy_rng=None) -> dict[str, Any]:
    """Every random state a training run depends on (torch CPU and CUDA, Python, numpy)."""
    import torch

    state: dict[str, Any] = {"torch": torch.get_rng_state(), "python": random.getstate()}
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    if numpy_rng is not None:
        state["numpy"] = numpy_rng.bit_generator.state
    return state


def restore_rng(state: dict[str, Any], numpy_rng=None) -> None:
    """Inverse of :func:`rng_state`."""
    import torch

    torch.set_rng_state(state["torch"])
    py = state.get("python")
    if py is not None:
        random.setstate((py[0], tuple(py[1]), py[2]))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
    if numpy_rng is not None and "numpy" in state:
        numpy_rng.bit_generator.state = state["numpy"]


def save_checkpoint(path: str | os.PathLike, model, *, optimizer=None, scheduler=None,
                    epoch: int = 0, iteration: int = 0, train_config: dict | None = None,
                    history: list | None = None, best: dict | None = None,
                    rng: dict | None = None, extra: dict | None = None) -> Path:
    """Write a checkpoint of ``model`` (a :class:`~detector.model.detector.Detector`)
    atomically. Without ``optimizer`` it is a weights-only file (enough for evaluate and
    predict, not for resume)."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stats = model.camera_stats.to_dict() if model.camera_stats is not None else None
    ckpt: dict[str, Any] = {
        "format": FORMAT, "version": VERSION, "rawsight": rawsight_version(),
        "model_config": dict(model.config), "camera_stats": stats,
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "train_config": train_config, "epoch": int(epoch), "iteration": int(iteration),
        "history": list(history or []), "best": best,
    }
    if optimizer is not None:
        ckpt["optimizer"] = optimizer.state_dict()
    if scheduler is not None:
        ckpt["scheduler"] = scheduler.state_dict()
    if rng is not None:
        ckpt["rng"] = rng
    if extra:
        ckpt.update(extra)
    try:
        with atomic_path(path) as tmp:
            torch.save(ckpt, tmp)
    except Exception as exc:  # torch reports a full disk as a RuntimeError without errno
        if disk_full_while_saving(path, ckpt, exc):
            raise checkpoint_disk_full(path, ckpt) from None
        raise
    return path


def _tensor_bytes(obj: Any) -> int:
    """Bytes of the tensors in a nested dict / list (about a checkpoint's size on disk)."""
    import torch

    if isinstance(obj, torch.Tensor):
        return obj.element_size() * obj.nelement()
    if isinstance(obj, dict):
        return sum(_tensor_bytes(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return sum(_tensor_bytes(v) for v in obj)
    return 0


def disk_full_while_saving(path: Path, ckpt: dict, exc: BaseException) -> bool:
    """Whether a failed ``torch.save`` of ``ckpt`` to ``path`` ran out of disk: an
    ``ENOSPC`` error, or less free space left than the checkpoint's tensors take."""
    from rawsight_format.diskspace import free_bytes, is_disk_full

    if is_disk_full(exc):
        return True
    free = free_bytes(path.parent)
    return free is not None and free < _tensor_bytes(ckpt)


def checkpoint_disk_full(path: Path, ckpt: dict):
    """The one sentence for a checkpoint that did not fit on the disk."""
    from rawsight_format.diskspace import DiskFullError, format_bytes, free_bytes

    free = free_bytes(path.parent)
    kept = (f"the previous {path.name} is kept as it was" if path.exists()
            else f"no {path.name} was written")
    return DiskFullError(
        f"{path}: the disk is full ({format_bytes(free or 0)} free, the checkpoint needs about "
        f"{format_bytes(_tensor_bytes(ckpt))}); {kept}. Free space and run again (detector train: "
        "--resume continues from the kept last.pt)")


def _unreadable(path: Path, exc: BaseException) -> str:
    """Why ``torch.load(path, weights_only=True)`` failed, in our words: torch's own
    message advises loading with ``weights_only=False``, which would run a stranger's
    pickle, so it is never shown."""
    import pickle
    import zipfile

    if path.stat().st_size == 0:
        return "the file is empty"
    if not zipfile.is_zipfile(path):
        return ("not a readable checkpoint (not a PyTorch archive: truncated, corrupt, or "
                "another kind of file)")
    if isinstance(exc, pickle.UnpicklingError):
        return ("not a readable checkpoint: it holds Python objects other than tensors and "
                "plain data, which rawsight never loads")
    return f"not a readable checkpoint (a truncated or corrupt archive: {type(exc).__name__})"


def load_checkpoint(path: str | os.PathLike, map_location: str = "cpu") -> dict[str, Any]:
    """Read and check a checkpoint (``torch.load(..., weights_only=True)``); any problem is
    an :class:`InputError` naming the file."""
    import warnings

    import torch

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such checkpoint file")
    try:
        with warnings.catch_warnings():  # e.g. "Detected pickle protocol 4"
            warnings.simplefilter("ignore")
            ckpt = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # noqa: BLE001 - truncated zip, bad pickle, foreign objects
        raise InputError(f"{path}: {_unreadable(path, exc)}") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise InputError(f"{path}: not a rawsight checkpoint (no 'format: {FORMAT}' entry)")
    missing = [k for k in REQUIRED if k not in ckpt]
    if missing:
        raise InputError(f"{path}: checkpoint lacks {', '.join(missing)}")
    version = ckpt["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise InputError(f"{path}: checkpoint version {version!r} is not a positive integer")
    if version > VERSION:
        raise InputError(f"{path}: checkpoint version {version} is newer than this "
                         f"rawsight reads ({VERSION})")
    ckpt["_path"] = str(path)
    return ckpt


def model_from_checkpoint(ckpt: dict[str, Any] | str | os.PathLike, device=None):
    """Rebuild the model a checkpoint describes and load its weights (strictly)."""
    from .data.camera import CameraStats
    from .model import ModelConfig, build_from_config

    if not isinstance(ckpt, dict):
        ckpt = load_checkpoint(ckpt)
    where = ckpt.get("_path", "checkpoint")
    try:
        cfg = ModelConfig.from_dict(ckpt["model_config"])
        stats = CameraStats.from_dict(ckpt["camera_stats"]) if ckpt.get("camera_stats") else None
        model = build_from_config(cfg, camera_stats=stats)
    except Exception as exc:  # noqa: BLE001 - a stranger's settings can fail in many ways
        raise InputError(f"{where}: model settings are invalid: "
                         f"{str(exc).strip()[:300] or type(exc).__name__}") from None
    try:
        model.load_state_dict(ckpt["state_dict"], strict=True)
    except Exception as exc:  # noqa: BLE001 - wrong shapes, missing keys, not a dict
        first = str(exc).strip().splitlines()
        raise InputError(f"{where}: weights do not fit a {cfg.kind} {cfg.backbone} model: "
                         f"{' '.join(first[:3])[:300]}") from None
    if device is not None:
        model.to(device)
    model.eval()
    return model
