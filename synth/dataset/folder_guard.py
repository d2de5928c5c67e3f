"""One run per output folder, and a full disk said in one sentence.

``synth generate`` and ``synth sweep`` run under :func:`folder_lock` (a ``filelock`` file
beside the folder, ``.NAME.lock``, as ``detector experiment`` locks its runs): a second run
on the same folder stops at once and says that another run holds it, instead of rendering
every item a second time.

When the disk fills, :func:`synth.dataset.runner.run_tasks` stops at the first item that cannot
be written (:class:`~rawsight_format.diskspace.DiskFullError`); :func:`disk_full_error`
turns that into the sentence a person needs: where, how much is free, and about how much
the rest of the run needs, estimated from the items already written.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from rawsight_format.diskspace import DiskFullError, format_bytes, free_bytes
from rawsight_format.folder import DatasetFolder

from ..errors import InputError


def lock_path(out: str | os.PathLike) -> Path:
    """The lock file of output folder ``out``: ``.NAME.lock`` beside it."""
    out = Path(out).absolute()
    return out.parent / f".{out.name}.lock"


@contextmanager
def folder_lock(out: str | os.PathLike, command: str = "synth generate") -> Iterator[Path]:
    """Hold the lock of ``out`` for the block; :class:`InputError` at once when another
    process holds it."""
    from filelock import FileLock, Timeout

    path = lock_path(out)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    lock = FileLock(str(path), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise InputError(f"{out}: another run holds this folder (lock {path}); wait for it to "
                         f"finish, or give this {command} another --out") from None
    try:
        yield path
    finally:
        lock.release()


def committed_bytes(folder: str | os.PathLike) -> tuple[int, int]:
    """``(items, bytes)``: the committed items of a dataset folder and the size of their
    files (raw, rgb, mask, annotation, meta)."""
    writer = DatasetFolder(folder)
    meta_dir = Path(folder) / "meta"
    count = total = 0
    if not meta_dir.is_dir():
        return 0, 0
    for meta_file in sorted(meta_dir.glob("*.json")):
        item_id = meta_file.stem
        if item_id.startswith(".") or writer.read_meta(item_id) is None:
            continue
        count += 1
        total += sum(p.stat().st_size for p in writer.paths(item_id).values() if p.is_file())
    return count, total


def disk_full_error(folders: list[str | os.PathLike], items_total: int,
                    cause: DiskFullError) -> DiskFullError:
    """One sentence: the disk of ``folders`` (a run's dataset folders) is full, what is free
    and about how much the ``items_total`` items still need."""
    written, used = 0, 0
    for f in folders:
        n, b = committed_bytes(f)
        written, used = written + n, used + b
    where = Path(folders[0]) if len(folders) == 1 else Path(folders[0]).parent
    free = free_bytes(where)
    free_text = f"{format_bytes(free)} free" if free is not None else "free space unknown"
    left = max(items_total - written, 0)
    if written:
        per_item = used / written
        need = (f"the run still needs about {format_bytes(per_item * left)} for its {left} "
                f"remaining items ({format_bytes(per_item)} each, from the {written} written)")
    else:
        need = (f"no item could be written yet, so the {left} items need more than "
                f"{format_bytes(free or 0)}")
    return DiskFullError(f"{where}: the disk is full ({free_text}; {cause}); {need}. Free "
                         "space and rerun the same command: it keeps the finished items")


def guarded_generate(job, out: str | os.PathLike, n: int, **kwargs):
    """:func:`synth.dataset.generate.generate_dataset` under the folder's lock, a full disk said in
    one sentence (what ``synth generate`` runs)."""
    from .generate import generate_dataset

    with folder_lock(out, "synth generate"):
        try:
            return generate_dataset(job, out, n, **kwargs)
        except DiskFullError as exc:
            raise disk_full_error([out], n * job.captures_per_scene, exc) from None


def guarded_sweep(job, spec, out: str | os.PathLike, scenes: int, **kwargs):
    """:func:`synth.sweep.sweep` under the folder's lock, a full disk said in one sentence."""
    from .sweep import sweep, value_dir

    with folder_lock(out, "synth sweep"):
        try:
            return sweep(job, spec, out, scenes, **kwargs)
        except DiskFullError as exc:
            folders = [Path(out) / value_dir(spec.param, v) for v in spec.values]
            raise disk_full_error(folders, scenes * len(spec.values), exc) from None


__all__ = ["committed_bytes", "disk_full_error", "folder_lock", "guarded_generate",
           "guarded_sweep", "lock_path"]
