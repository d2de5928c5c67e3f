"""The dataset run of ``synth generate``: ``n`` scenes into one canonical dataset folder.

:func:`generate_dataset` checks the folder, works out which items are missing and runs one
:class:`synth.dataset.captures.SceneTask` per scene that still misses captures
(:mod:`synth.dataset.runner`: in-process, in worker processes (``workers``) or as Ray tasks
(``ray_address``), with the same result; each item is a function of its seed,
:mod:`synth.dataset.item`), then writes ``coco.json``, the splits and ``manifest.json``.

Resume. Items are committed by their ``meta/ID.json`` (written last); a rerun after
Ctrl-C or ``kill -9`` removes leftover temporaries and partial items, keeps committed
items untouched, makes the missing ones and then writes ``coco.json``, the splits and
``manifest.json``: the result is byte-identical to an uninterrupted run. A folder made
with a different config (or seed) is refused unless ``force``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.jsonio import json_bytes, read_json, write_json
from rawsight_format.schema import ID_RE

from ..errors import InputError
from ..library.credits import write_dataset_credits
from ..render.backend import RenderBackend
from .captures import SceneTask, dataset_ids, make_scene
from .item import Job, item_id, renderer_for, worker_renderer
from .runner import import_ray, run_tasks
from .subset import subset_splits
from .writer import DatasetWriter

__all__ = ["STATE_FILE", "check_output_folder", "generate_dataset", "prepare_folder"]

STATE_FILE = ".rawsight-generate.json"


def _same(a: Any, b: Any) -> bool:
    return json_bytes(a) == json_bytes(b)


def check_output_folder(out: Path) -> None:
    """The folder exists (created) and is writable; else InputError (nothing written)."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"{out}: the output folder is not writable")


def prepare_folder(out: Path, state: Mapping[str, Any], *, force: bool, n: int,
                   ids: Sequence[str] | None = None) -> DatasetWriter:
    """Check an existing folder against ``state`` (config + seed), clean it, write the state."""
    writer = DatasetWriter(out)
    manifest_path, state_path = out / "manifest.json", out / STATE_FILE
    previous = None
    for path in (state_path, manifest_path):
        if path.is_file():
            try:
                previous = read_json(path, "dataset state")
            except InputError:
                previous = None
            if not isinstance(previous, dict):
                previous = {"config": "unreadable"}
            break
    compatible = (previous is not None and _same(previous.get("config"), state["config"])
                  and previous.get("seed") == state["seed"])
    if not compatible:
        ours = ("raw", "rgb", "annotations", "meta", "splits", "coco.json")
        has_content = previous is not None or any((out / d).exists() for d in ours)
        others = [p.name for p in out.iterdir()
                  if p.name not in (*ours, "manifest.json", STATE_FILE) and not p.name.startswith(".")]
        if (has_content or others) and not force:
            if previous is not None:
                raise InputError(f"{out}: holds a dataset made with a different config or seed; "
                                 "use another folder, the same settings, or --force to replace it")
            raise InputError(f"{out}: the folder is not empty and holds no rawsight dataset; "
                             "choose an empty folder or pass --force")
        if force:
            writer.remove_all()
            state_path.unlink(missing_ok=True)
    # Items outside the requested ids: committed ones are refused (unless --force),
    # uncommitted leftovers removed, so the folder ends up as a fresh run would make it.
    wanted = set(ids) if ids is not None else {item_id(i) for i in range(n)}
    stray = set()
    for sub, ext in (("raw", ".dng"), ("rgb", ".png"), ("annotations", ".xml"), ("meta", ".json")):
        if (out / sub).is_dir():
            stray |= {p.name[: -len(ext)] for p in (out / sub).iterdir()
                      if p.name.endswith(ext) and not p.name.startswith(".")}
    stray = sorted(i for i in stray - wanted if ID_RE.fullmatch(i) and set(i) != {"."})
    committed = [i for i in stray if writer.is_complete(i)]
    if committed and not force:
        raise InputError(f"{out}: holds {len(committed)} item(s) beyond --n {n} (e.g. "
                         f"{committed[-1]}); ask for a larger --n or pass --force")
    for i in stray:
        writer.remove_partial(i)
    writer.clean_temporaries()
    try:
        write_json(state_path, dict(state))
    except OSError as exc:
        raise InputError(f"{out}: cannot write to the output folder ({exc.strerror or exc})") from None
    return writer


def generate_dataset(job: Job, out_dir: str | os.PathLike, n: int, *, workers: int = 1,
                     ray_address: str | None = None, force: bool = False,
                     renderer: RenderBackend | None = None, progress: bool = True,
                     scenes: Sequence[int] | None = None) -> dict[str, Any]:
    """Generate (or finish) a canonical dataset of ``n`` scenes in ``out_dir``.

    Each scene is rendered once and gives ``job.captures_per_scene`` items
    (:mod:`synth.dataset.captures`: ids, seeds, exposure per capture, splits by scene).
    ``scenes``: only these scene indices of the ``n`` (``--scenes``,
    :func:`synth.dataset.subset.scene_subset`), each with the seed and the split it has in
    the full dataset; recorded in the manifest's config as ``scene_subset``.

    Returns a report: ``made``, ``kept`` (already complete), ``failed`` ({id: reason}),
    ``manifest`` (None when items failed: rerun to retry them).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"--n must be a positive integer, got {n!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be a positive integer, got {workers!r}")
    if ray_address is not None:
        import_ray()
    out = Path(out_dir)
    check_output_folder(out)
    config = job.config()
    k = job.captures_per_scene
    all_entries = dataset_ids(n, k)
    entries = all_entries
    if scenes is not None:
        wanted = {int(i) for i in scenes}
        bad = sorted(i for i in wanted if not 0 <= i < n)
        if not wanted or bad:
            raise InputError(f"scenes must be scene indices in 0..{n - 1}; got "
                             f"{bad[0] if bad else 'none'}")
        entries = [e for e in all_entries if e[1] in wanted]
        config["scene_subset"] = [item_id(i) for i in sorted(wanted)]
    ids = [e[0] for e in entries]
    writer = prepare_folder(out, {"config": config, "seed": job.seed, "n": n}, force=force, n=n,
                            ids=ids)
    missing: dict[int, list[int]] = {}
    kept = []
    for cid, i, j in entries:
        if writer.is_complete(cid):
            kept.append(cid)
        else:
            writer.remove_partial(cid)
            missing.setdefault(i, []).append(j)
    threads = None
    if workers > 1 or ray_address is not None:
        threads = max(1, (os.cpu_count() or 1) // max(workers, 1))
    tasks = [SceneTask(job=job, out_dir=str(out), index=i, captures=tuple(js), threads=threads)
             for i, js in sorted(missing.items())]
    if renderer is None and tasks and workers <= 1 and ray_address is None:
        renderer = renderer_for(None, job.scene_config)  # one renderer for all in-process items
    report = run_tasks(make_scene, tasks, [item_id(t.index) for t in tasks], workers=workers,
                       ray_address=ray_address, renderer=renderer, progress=progress,
                       desc="generate", renderer_factory=worker_renderer)
    made = sorted(c for r in report.results for c in r["ids"])
    result = {"out": str(out), "made": made, "kept": kept,
              "failed": dict(sorted(report.failed.items())), "manifest": None,
              "timings": report.results}
    if report.failed:
        return result
    if job.library is not None:  # a library config: credit every model its images show
        write_dataset_credits(out, (writer.read_meta(i) or {} for i in ids),
                              job.library.manifest)
    splits = None
    if scenes is not None:  # the full dataset's splits, restricted to the subset
        splits = subset_splits(ids, [e[0] for e in all_entries],
                               [item_id(e[1]) for e in all_entries], job.seed)
    result["manifest"] = writer.finalize(ids, config=config, seed=job.seed, splits=splits,
                                         groups=[item_id(e[1]) for e in entries])
    (out / STATE_FILE).unlink(missing_ok=True)
    return result
